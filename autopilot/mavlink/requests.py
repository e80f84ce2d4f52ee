"""COMMAND_LONG and COMMAND_INT decoded once into typed requests.

Positions come out resolved: latitude and longitude in degrees whichever message carried them
(COMMAND_INT's x, y are degrees * 1e7), the altitude in metres with its reference (AMSL, or above
home for the relative and terrain frames). A request that is malformed on its own decodes to
:class:`Refused` with the reason; what needs the vehicle's state (home, the mission) is checked there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.mavlink import telemetry as tm
from autopilot.mavlink.camera import CAMERA_MESSAGES
from autopilot.modes import Identity, Mode, decode_custom_mode, decode_do_set_mode
from mavwire.dialect import mav
from mavwire.mission import FRAME_RELATIVE, FRAME_TERRAIN

#: the older camera commands that each name one camera message
_CAMERA_REQUESTS = {
    mav.MAV_CMD_REQUEST_CAMERA_INFORMATION: mav.MAVLINK_MSG_ID_CAMERA_INFORMATION,
    mav.MAV_CMD_REQUEST_CAMERA_SETTINGS: mav.MAVLINK_MSG_ID_CAMERA_SETTINGS,
    mav.MAV_CMD_REQUEST_CAMERA_CAPTURE_STATUS: mav.MAVLINK_MSG_ID_CAMERA_CAPTURE_STATUS,
}
ARM_FORCE_MAGIC = 21196  # param2 of ARM_DISARM that skips the pre-arm checks (as ArduPilot)
#: param6 of PREFLIGHT_REBOOT_SHUTDOWN that lets an armed vehicle reboot (ArduPilot's
#: GCS_MAVLINK::handle_preflight_reboot)
REBOOT_FORCE_MAGIC = 20190226


@dataclass(frozen=True, slots=True)
class Refused:
    """A request refused as decoded: MAV_RESULT ``result`` and the reason (empty: no STATUSTEXT)."""

    result: int
    reason: str = ""


@dataclass(frozen=True, slots=True)
class ArmRequest:
    arm: bool
    force: bool


@dataclass(frozen=True, slots=True)
class SetModeRequest:
    mode: Mode


@dataclass(frozen=True, slots=True)
class MissionStartRequest:
    first: int | None  # the item to start from, None: where the mission stands


@dataclass(frozen=True, slots=True)
class RtlRequest:
    pass


@dataclass(frozen=True, slots=True)
class TakeoffRequest:
    alt_m: float | None  # altitude above home to climb to (TKOFF_ALT), None: the parameter's


@dataclass(frozen=True, slots=True)
class LandRequest:
    pass


@dataclass(frozen=True, slots=True)
class ChangeSpeedRequest:
    speed_mps: float | None  # None: unchanged


@dataclass(frozen=True, slots=True)
class CamTriggDistRequest:
    distance_m: float
    trigger_now: bool


@dataclass(frozen=True, slots=True)
class RepositionRequest:
    """Fly to ``lat_deg``, ``lon_deg`` at ``alt_m`` (None: the altitude now); ``alt_above_home``: the
    altitude is above home (relative and terrain frames), else AMSL."""

    lat_deg: float
    lon_deg: float
    alt_m: float | None
    alt_above_home: bool


@dataclass(frozen=True, slots=True)
class MessageIntervalRequest:
    msg_id: int
    interval_us: float


@dataclass(frozen=True, slots=True)
class RequestMessageRequest:
    msg_id: int | None  # None: not a message id


@dataclass(frozen=True, slots=True)
class SetHomeRequest:
    """``here``: home where the aircraft is; else at lat, lon (deg), alt (m AMSL)."""

    here: bool
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0


@dataclass(frozen=True, slots=True)
class SetMissionCurrentRequest:
    seq: float


@dataclass(frozen=True, slots=True)
class LoiterUnlimRequest:
    """NAV_LOITER_UNLIM as a command: LOITER where the aircraft is (as ArduPlane)."""


@dataclass(frozen=True, slots=True)
class PauseContinueRequest:
    pause: bool  # True: hold the mission (param1 0), False: continue it (param1 1)


@dataclass(frozen=True, slots=True)
class LandStartRequest:
    """DO_LAND_START as a command: fly the mission from its nearest DO_LAND_START marker."""


@dataclass(frozen=True, slots=True)
class SetServoRequest:
    servo: float
    pwm_us: float


@dataclass(frozen=True, slots=True)
class DigicamRequest:
    shoot: bool  # param5 (shoot) is 1: one shot now


@dataclass(frozen=True, slots=True)
class FlightTerminationRequest:
    """DO_FLIGHTTERMINATION with param1 > 0.5."""


@dataclass(frozen=True, slots=True)
class FenceEnableRequest:
    enable: bool  # DO_FENCE_ENABLE param1: 1 enable, 0 disable (autopilot/fence_guard.py)


@dataclass(frozen=True, slots=True)
class RebootRequest:
    """PREFLIGHT_REBOOT_SHUTDOWN: ``action`` is param1 (1 reboot, 3 reboot to the bootloader, others
    not a reboot); ``force``: param6 is :data:`REBOOT_FORCE_MAGIC` (reboot even while armed)."""

    action: float
    force: bool


@dataclass(frozen=True, slots=True)
class CameraMessageRequest:
    msg_id: int  # one of autopilot.mavlink.camera.CAMERA_MESSAGES


@dataclass(frozen=True, slots=True)
class ImageCaptureRequest:
    total: float  # images to take (1: one), param3
    interval_s: float  # param2


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def decode_command(msg, identity: Identity):
    """The request a COMMAND_LONG or COMMAND_INT message makes, or :class:`Refused`."""
    c = msg.command
    p = (msg.param1, msg.param2, msg.param3, msg.param4)
    if msg.get_type() == "COMMAND_INT":
        lat, lon, z, frame = msg.x * 1e-7, msg.y * 1e-7, msg.z, msg.frame
    else:
        lat, lon, z, frame = msg.param5, msg.param6, msg.param7, mav.MAV_FRAME_GLOBAL
    if c == mav.MAV_CMD_COMPONENT_ARM_DISARM:
        if p[0] not in (0, 1):
            return Refused(mav.MAV_RESULT_DENIED, f"ARM_DISARM: param1 {p[0]!r} is not 0 or 1")
        return ArmRequest(p[0] == 1, p[1] == ARM_FORCE_MAGIC)
    if c == mav.MAV_CMD_DO_SET_MODE:
        mode = decode_do_set_mode(p[0], p[1], p[2], identity)
        if mode is None:
            return Refused(
                mav.MAV_RESULT_DENIED, f"DO_SET_MODE: mode {p[1]!r}/{p[2]!r} is not a mode of this vehicle"
            )
        return SetModeRequest(mode)
    if c == mav.MAV_CMD_MISSION_START:
        return MissionStartRequest(int(p[0]) if math.isfinite(p[0]) and p[0] > 0 else None)
    if c == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return RtlRequest()
    if c == mav.MAV_CMD_NAV_TAKEOFF:
        return TakeoffRequest(z if math.isfinite(z) and z > 0 else None)
    if c == mav.MAV_CMD_NAV_LAND:
        return LandRequest()
    if c == mav.MAV_CMD_DO_CHANGE_SPEED:
        return ChangeSpeedRequest(None if not math.isfinite(p[1]) or p[1] == -1 else p[1])
    if c == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
        if not math.isfinite(p[0]) or p[0] < 0:
            return Refused(mav.MAV_RESULT_DENIED, f"DO_SET_CAM_TRIGG_DIST: distance {p[0]!r} invalid")
        return CamTriggDistRequest(p[0], p[2] == 1)
    if c == mav.MAV_CMD_DO_REPOSITION:
        relative = frame in FRAME_RELATIVE or frame in FRAME_TERRAIN
        return RepositionRequest(lat, lon, z if math.isfinite(z) else None, relative)
    if c == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
        if not _finite(p[0], p[1]):
            return Refused(mav.MAV_RESULT_DENIED)
        return MessageIntervalRequest(int(p[0]), p[1])
    if c == mav.MAV_CMD_REQUEST_MESSAGE:
        if p[0] in CAMERA_MESSAGES:
            return CameraMessageRequest(int(p[0]))
        return RequestMessageRequest(int(p[0]) if math.isfinite(p[0]) else None)
    if c in _CAMERA_REQUESTS:
        return CameraMessageRequest(_CAMERA_REQUESTS[c])
    if c == mav.MAV_CMD_IMAGE_START_CAPTURE:
        return ImageCaptureRequest(p[2], p[1])
    if c == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        return RequestMessageRequest(tm.AUTOPILOT_VERSION)
    if c == mav.MAV_CMD_GET_HOME_POSITION:
        return RequestMessageRequest(tm.HOME_POSITION)
    if c == mav.MAV_CMD_DO_SET_HOME:
        if p[0] == 1:
            return SetHomeRequest(True, lat, lon, z)
        if not (_finite(lat, lon, z) and -90 <= lat <= 90 and -180 <= lon <= 180):
            return Refused(mav.MAV_RESULT_DENIED, f"DO_SET_HOME: position {lat!r},{lon!r},{z!r} invalid")
        return SetHomeRequest(False, lat, lon, z)
    if c == mav.MAV_CMD_DO_SET_MISSION_CURRENT:
        return SetMissionCurrentRequest(p[0])
    if c == mav.MAV_CMD_NAV_LOITER_UNLIM:
        return LoiterUnlimRequest()
    if c == mav.MAV_CMD_DO_PAUSE_CONTINUE:
        if p[0] not in (0, 1):
            return Refused(mav.MAV_RESULT_DENIED, f"DO_PAUSE_CONTINUE: param1 {p[0]!r} is not 0 or 1")
        return PauseContinueRequest(p[0] == 0)
    if c == mav.MAV_CMD_DO_LAND_START:
        return LandStartRequest()
    if c == mav.MAV_CMD_DO_SET_SERVO:
        return SetServoRequest(p[0], p[1])
    if c == mav.MAV_CMD_DO_DIGICAM_CONTROL:
        shoot = msg.x if msg.get_type() == "COMMAND_INT" else msg.param5  # param5, not a position
        return DigicamRequest(shoot == 1)
    if c == mav.MAV_CMD_DO_FLIGHTTERMINATION:
        if not math.isfinite(p[0]):
            return Refused(mav.MAV_RESULT_DENIED, f"DO_FLIGHTTERMINATION: param1 {p[0]!r} invalid")
        if p[0] <= 0.5:
            return Refused(mav.MAV_RESULT_ACCEPTED)  # 0: do not terminate, nothing to do
        return FlightTerminationRequest()
    if c == mav.MAV_CMD_DO_FENCE_ENABLE:
        if p[0] not in (0, 1):
            return Refused(mav.MAV_RESULT_DENIED, f"DO_FENCE_ENABLE: param1 {p[0]!r} is not 0 or 1")
        return FenceEnableRequest(p[0] == 1)
    if c == mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:
        magic = msg.y if msg.get_type() == "COMMAND_INT" else msg.param6  # param6, not a position
        return RebootRequest(p[0], magic == REBOOT_FORCE_MAGIC)
    if c in (mav.MAV_CMD_DO_SET_ROI_LOCATION, mav.MAV_CMD_DO_SET_ROI):
        return Refused(mav.MAV_RESULT_UNSUPPORTED, f"command {c} (region of interest): no gimbal to point")
    return Refused(mav.MAV_RESULT_UNSUPPORTED)


def decode_set_mode(msg, identity: Identity, flown=()) -> SetModeRequest | Refused:
    """The request a SET_MODE message makes (``flown``: the mode numbers the navigator has), or
    :class:`Refused` (SET_MODE has no ack: the result is not sent)."""
    mode = (
        decode_custom_mode(msg.custom_mode, identity, flown)
        if msg.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        else None
    )
    if mode is None:
        return Refused(mav.MAV_RESULT_DENIED, f"SET_MODE: custom_mode {msg.custom_mode} is not a mode")
    return SetModeRequest(mode)

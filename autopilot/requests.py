"""Command requests routed to the stage that owns each decision.

:func:`autopilot.mavlink.requests.decode_command` turns COMMAND_LONG / COMMAND_INT (and SET_MODE) into
typed requests; :data:`ROUTES` names, per request type, the handler that answers it: modes, arming,
take-off and mission start in the commander (autopilot/commander.py), where and how fast to fly in
the navigator (autopilot/navigator/requests.py), what to stream in telemetry
(autopilot/mavlink/telemetry.py), a reboot in autopilot/restart.py. A new MAVLink command is one
request type, one handler in the stage that owns it and one line here.

A handler is ``handler(vehicle, link, request) -> MAV_RESULT``; ``vehicle`` is the
:class:`RequestContext` (the vehicle composing the stages), ``link`` the id of the link it came on.
"""

from __future__ import annotations

from typing import Protocol

from autopilot import commander as cmdr
from autopilot import fence_guard
from autopilot.mavlink import camera as cam
from autopilot.mavlink import requests as rq
from autopilot.mavlink import telemetry as tm
from autopilot.navigator import requests as nav
from autopilot.restart import reboot
from autopilot.termination import terminate


class RequestContext(Protocol):
    """What a request handler may read and ask of the vehicle."""

    params: object
    store: object
    commander: cmdr.Commander
    navigator: object
    camera: object
    outputs: object
    streams: dict
    frame: object | None
    estimate: object | None
    time_s: float
    #: PREFLIGHT_REBOOT_SHUTDOWN accepted: the I/O shell rebuilds the core after the ack
    reboot_requested: bool

    def health(self) -> cmdr.Health: ...
    def snapshot(self) -> tm.Snapshot: ...
    def statustext(self, text: str, severity: int = ...) -> None:
        """STATUSTEXT to every link."""

    def send(self, msg) -> None:
        """``msg`` to every link."""

    def after_ack(self, msg) -> None:
        """``msg`` to the request's sender, after its COMMAND_ACK."""

    def switch(self, mode: int) -> None:
        """The commander switches to ``mode``, the navigator anchors its path at the estimate now."""

    def set_current(self, seq: int) -> int:
        """Make mission item ``seq`` current; returns the seq now current."""

    def send_mission_current(self) -> None: ...
    def heartbeat_now(self) -> None: ...
    def terminate_flight(self) -> None:
        """Throttle off and surfaces neutral for the rest of the flight (autopilot/termination.py)."""

    def move_home(self, frame) -> None:
        """Home is now ``frame`` (a LocalFrame): the mission is placed again and HOME_POSITION sent."""


ROUTES = {
    rq.ArmRequest: cmdr.arm,
    rq.SetModeRequest: cmdr.set_mode,
    rq.MissionStartRequest: cmdr.mission_start,
    rq.RtlRequest: cmdr.rtl,
    rq.TakeoffRequest: cmdr.takeoff,
    rq.LandRequest: cmdr.land,
    rq.ChangeSpeedRequest: nav.change_speed,
    rq.CamTriggDistRequest: nav.cam_trigg_dist,
    rq.RepositionRequest: nav.reposition,
    rq.SetHomeRequest: nav.set_home,
    rq.SetMissionCurrentRequest: nav.set_mission_current,
    rq.LoiterUnlimRequest: nav.loiter_unlim,
    rq.PauseContinueRequest: nav.pause_continue,
    rq.LandStartRequest: nav.land_start,
    rq.SetServoRequest: nav.set_servo,
    rq.DigicamRequest: nav.digicam_control,
    rq.FlightTerminationRequest: terminate,
    rq.FenceEnableRequest: fence_guard.fence_enable,
    rq.RebootRequest: reboot,
    rq.CameraMessageRequest: cam.request_camera_message,
    rq.ImageCaptureRequest: cam.image_capture,
    rq.MessageIntervalRequest: tm.message_interval,
    rq.RequestMessageRequest: tm.request_message,
}


def route(vehicle: RequestContext, link: int, request) -> int:
    """Answer ``request`` (a decoded request type) from ``link`` with its handler; the MAV_RESULT."""
    return ROUTES[type(request)](vehicle, link, request)

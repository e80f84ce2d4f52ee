"""The survey camera on the wire: the messages of one shot (CAMERA_TRIGGER, CAMERA_FEEDBACK,
CAMERA_IMAGE_CAPTURED), and the camera protocol's answers for a camera attached to the autopilot
(compid 1, camera_device_id 1): CAMERA_INFORMATION, CAMERA_SETTINGS and CAMERA_CAPTURE_STATUS, which
MAVSDK's camera plugin asks the autopilot for before ``take_photo`` (IMAGE_START_CAPTURE, one image)."""

from __future__ import annotations

import math

from autopilot.estimator import Estimate
from mavwire.dialect import mav


def shot_messages(est: Estimate, index: int) -> list:
    """The three messages of shot ``index`` (0-based) taken at the estimate ``est``."""
    s = est.state
    t_us = int(s.time_s * 1e6)
    rel = s.altitude_m
    q = euler_to_quat(s.roll_rad, s.pitch_rad, s.yaw_rad)
    lat, lon = int(round(est.lat_deg * 1e7)), int(round(est.lon_deg * 1e7))
    return [
        mav.MAVLink_camera_trigger_message(t_us, index),
        mav.MAVLink_camera_feedback_message(
            t_us, 0, 0, index, lat, lon, est.alt_amsl_m, rel,
            math.degrees(s.roll_rad), math.degrees(s.pitch_rad), math.degrees(s.yaw_rad) % 360.0,
            0.0, 0, index + 1,
        ),
        mav.MAVLink_camera_image_captured_message(
            int(s.time_s * 1000), 0, 0, lat, lon, int(round(est.alt_amsl_m * 1000)),
            int(round(rel * 1000)), q, index, 1, b"",
        ),
    ]  # fmt: skip


def euler_to_quat(roll: float, pitch: float, yaw: float) -> list[float]:
    """Attitude quaternion (w, x, y, z) of ZYX Euler angles (rad)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


#: the camera of an autopilot-attached camera (MAVLink: camera_device_id 1..6 under the autopilot)
CAMERA_DEVICE_ID = 1
CAMERA_MESSAGES = frozenset(
    {
        mav.MAVLINK_MSG_ID_CAMERA_INFORMATION,
        mav.MAVLINK_MSG_ID_CAMERA_SETTINGS,
        mav.MAVLINK_MSG_ID_CAMERA_CAPTURE_STATUS,
    }
)


def camera_message(msg_id: int, time_s: float, shots: int):
    """One of :data:`CAMERA_MESSAGES` at HIL time ``time_s`` (s) after ``shots`` shots."""
    boot_ms = int(time_s * 1000) & 0xFFFFFFFF
    if msg_id == mav.MAVLINK_MSG_ID_CAMERA_INFORMATION:
        return mav.MAVLink_camera_information_message(
            boot_ms, list(b"cropwing".ljust(32, b"\0")), list(b"survey camera".ljust(32, b"\0")),
            0, 0.0, 0.0, 0.0, 0, 0, 0, mav.CAMERA_CAP_FLAGS_CAPTURE_IMAGE, 0, b"", 0, CAMERA_DEVICE_ID,
        )  # fmt: skip
    if msg_id == mav.MAVLINK_MSG_ID_CAMERA_SETTINGS:
        return mav.MAVLink_camera_settings_message(boot_ms, mav.CAMERA_MODE_IMAGE, 0, 0, CAMERA_DEVICE_ID)
    return mav.MAVLink_camera_capture_status_message(boot_ms, 0, 0, 0.0, 0, 0.0, shots, CAMERA_DEVICE_ID)


def request_camera_message(vehicle, link: int, r) -> int:
    """A camera message asked by REQUEST_MESSAGE or its older commands: sent after the ack."""
    vehicle.after_ack(camera_message(r.msg_id, vehicle.time_s, vehicle.camera.shots))
    return mav.MAV_RESULT_ACCEPTED


def image_capture(vehicle, link: int, r) -> int:
    """IMAGE_START_CAPTURE: one image (total 1) is a shot at the next board tick; an interval or
    a series is not offered (the survey's shots are by distance, DO_SET_CAM_TRIGG_DIST)."""
    if r.total != 1:
        vehicle.statustext("IMAGE_START_CAPTURE: only single images (total 1); use CAM_TRIGG_DIST")
        return mav.MAV_RESULT_UNSUPPORTED
    vehicle.camera.trigger_once()
    return mav.MAV_RESULT_ACCEPTED

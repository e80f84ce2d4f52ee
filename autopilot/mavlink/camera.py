"""The messages of one camera shot: CAMERA_TRIGGER, CAMERA_FEEDBACK and CAMERA_IMAGE_CAPTURED."""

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

"""Requests the navigator side answers (routed by autopilot/requests.py): where to fly (reposition,
home, the current mission item, loiter, pause/continue, the landing sequence), how fast, the camera
(trigger distance, one shot) and the auxiliary servos.

Each takes the vehicle (autopilot.requests.RequestContext), the link id and the typed request
(autopilot/mavlink/requests.py) and returns the MAV_RESULT. Positions arrive in degrees and metres
(AMSL, or above home where the request says so) and reach the navigator in the home NED frame.
"""

from __future__ import annotations

import math

from autopilot.commander import ACCEPTED, DENIED, FAILED, TEMPORARILY_REJECTED, request_mode
from autopilot.geo import LocalFrame
from autopilot.modes import Mode
from mavwire.dialect import mav

INFO = mav.MAV_SEVERITY_INFO


def change_speed(vehicle, link: int, r) -> int:
    if r.speed_mps is None:
        return ACCEPTED
    lo, hi = vehicle.params["AIRSPEED_MIN"], vehicle.params["AIRSPEED_MAX"]
    if not lo <= r.speed_mps <= hi:
        vehicle.statustext(f"DO_CHANGE_SPEED: {r.speed_mps:g} m/s outside [{lo:g}, {hi:g}]")
        return DENIED
    vehicle.navigator.speed_mps = r.speed_mps
    return ACCEPTED


def cam_trigg_dist(vehicle, link: int, r) -> int:
    vehicle.camera.set_distance(r.distance_m)
    if r.trigger_now:
        vehicle.camera.trigger_once()
    return ACCEPTED


def reposition(vehicle, link: int, r) -> int:
    frame = vehicle.frame
    if frame is None:
        return TEMPORARILY_REJECTED
    lat, lon = r.lat_deg, r.lon_deg
    if not (math.isfinite(lat) and math.isfinite(lon)) or (lat == 0 and lon == 0):
        vehicle.statustext(f"DO_REPOSITION: position {lat!r},{lon!r} invalid")
        return DENIED
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        vehicle.statustext(f"DO_REPOSITION: position {lat:g},{lon:g} out of range")
        return DENIED
    if r.alt_m is None:
        estimate = vehicle.estimate
        alt = estimate.state.altitude_m if estimate else vehicle.params["RTL_ALT"]
    else:
        alt = r.alt_m if r.alt_above_home else r.alt_m - frame.alt_m
    n, e, _ = frame.to_ned(lat, lon, frame.alt_m)
    vehicle.navigator.set_guided_target(n, e, alt)
    if vehicle.commander.mode == Mode.GUIDED:
        vehicle.switch(Mode.GUIDED)  # fly to the new target at once
        return ACCEPTED
    return request_mode(vehicle, Mode.GUIDED)


def set_home(vehicle, link: int, r) -> int:
    lat, lon, alt = r.lat_deg, r.lon_deg, r.alt_m
    if r.here:
        estimate = vehicle.estimate
        if estimate is None:
            return TEMPORARILY_REJECTED
        lat, lon = estimate.lat_deg, estimate.lon_deg
        if vehicle.frame:
            alt = estimate.alt_amsl_m - estimate.state.altitude_m
    vehicle.move_home(LocalFrame(lat, lon, alt))
    return ACCEPTED


def set_mission_current(vehicle, link: int, r) -> int:
    seq = r.seq
    if not math.isfinite(seq) or not 0 <= seq < max(len(vehicle.store.items), 1):
        vehicle.statustext(f"DO_SET_MISSION_CURRENT: seq {seq!r} is not an item")
        return DENIED
    vehicle.set_current(int(seq))
    vehicle.send_mission_current()
    return ACCEPTED


def loiter_unlim(vehicle, link: int, r) -> int:
    """NAV_LOITER_UNLIM as a command: LOITER here, as ArduPlane does."""
    return request_mode(vehicle, Mode.LOITER)


def pause_continue(vehicle, link: int, r) -> int:
    """DO_PAUSE_CONTINUE: hold the mission circling here (AUTO only), or resume its current item.
    Repeats are accepted (MAVSDK re-sends a command with the same bytes)."""
    nav = vehicle.navigator
    in_auto = vehicle.commander.mode == Mode.AUTO
    if r.pause:
        if not in_auto or vehicle.estimate is None:
            vehicle.statustext("DO_PAUSE_CONTINUE: no mission flown to pause")
            return FAILED
        if not nav.paused:
            nav.pause(vehicle.estimate)
            vehicle.statustext("mission paused", INFO)
            vehicle.send_mission_current()
        return ACCEPTED
    if in_auto and nav.paused:
        vehicle.switch(Mode.AUTO)  # AUTO's entry resumes the current item from here
        vehicle.statustext("mission continued", INFO)
        return ACCEPTED
    if not in_auto:
        vehicle.statustext("DO_PAUSE_CONTINUE: not in AUTO, nothing to continue")
        return FAILED
    return ACCEPTED


def land_start(vehicle, link: int, r) -> int:
    """DO_LAND_START as a command: make the nearest DO_LAND_START marker current and fly AUTO."""
    items = vehicle.store.items
    markers = [it for it in items if it.command == mav.MAV_CMD_DO_LAND_START]
    if not markers or vehicle.frame is None or vehicle.estimate is None:
        vehicle.statustext("DO_LAND_START: no landing sequence in the mission")
        return FAILED
    s, frame = vehicle.estimate.state, vehicle.frame

    def distance(it) -> float:
        if it.x == 0 and it.y == 0:
            return math.inf
        n, e, _ = frame.to_ned(it.lat_deg, it.lon_deg, frame.alt_m)
        return math.hypot(n - s.north_m, e - s.east_m)

    nearest = min(markers, key=distance)  # the first of them when none has a position
    if vehicle.commander.mode == Mode.AUTO:
        vehicle.set_current(nearest.seq)
        vehicle.send_mission_current()
        return ACCEPTED
    vehicle.set_current(nearest.seq)
    return request_mode(vehicle, Mode.AUTO)


def set_servo(vehicle, link: int, r) -> int:
    problem = vehicle.outputs.set(r.servo, r.pwm_us)
    if problem:
        vehicle.statustext(f"DO_SET_SERVO: {problem}")
        return DENIED
    return ACCEPTED


def digicam_control(vehicle, link: int, r) -> int:
    if r.shoot:
        vehicle.camera.trigger_once()
    return ACCEPTED

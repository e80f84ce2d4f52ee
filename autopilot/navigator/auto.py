"""AUTO: fly the mission (autopilot/navigator/mission.py runs its items through their commands)."""

from __future__ import annotations

from autopilot.modes import Identity, Mode
from autopilot.navigator.base import CurrentChanged, ItemReached, NavMode, NavStep, Text
from mavwire.dialect import mav


class AutoMode(NavMode):
    number = Mode.AUTO

    def enter(self, nav, here):
        start = None
        if not nav.mission_started or nav.mission.complete:
            start = first_seq(nav)
        done = nav.mission.start(start, here.position, here.alt_m)
        nav.mission_started = True
        return outcome(nav, None, done)

    def step(self, nav, step):
        target, done = nav.mission.step(step)
        return outcome(nav, target, done)


def first_seq(nav) -> int:
    """Where a fresh mission starts: seq 1 under the ArduPilot identity with MIS_SKIP_HOME when
    item 0 is a frame-0 waypoint (ArduPilot's home slot), else 0."""
    items = [n.item for n in nav.mission.items]
    if (
        nav.identity is Identity.ARDUPILOT
        and nav.params["MIS_SKIP_HOME"] == 1
        and len(items) > 1
        and items[0].command == mav.MAV_CMD_NAV_WAYPOINT
        and items[0].frame == mav.MAV_FRAME_GLOBAL
    ):
        return 1
    return 0


def outcome(nav, target, done) -> NavStep:
    """The mission step ``done`` as the navigator's answer: DO effects applied (speed, camera),
    reports listed, and the mode to switch to once the mission is complete."""
    fx = done.effects
    if fx.speed_mps is not None:
        nav.speed_mps = min(max(fx.speed_mps, nav.params["AIRSPEED_MIN"]), nav.params["AIRSPEED_MAX"])
    if fx.camera_distance_m is not None:
        nav.camera.set_distance(fx.camera_distance_m)
    if fx.trigger_now:
        nav.camera.trigger_once()
    reports: list = [ItemReached(seq) for seq in done.reached]
    reports += [Text(mav.MAV_SEVERITY_WARNING, text) for text in done.warnings]
    if done.current_changed or done.complete:
        reports.append(CurrentChanged())
    next_mode = None
    if done.complete:
        reports.append(Text(mav.MAV_SEVERITY_INFO, "mission complete"))
        next_mode = Mode.RTL if done.rtl else Mode.LOITER
    return NavStep(target, next_mode, reports)

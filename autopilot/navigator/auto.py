"""AUTO: fly the mission (autopilot/navigator/mission.py runs its items through their commands)."""

from __future__ import annotations

from autopilot.guidance import Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import CurrentChanged, ItemReached, Landed, NavMode, NavStep, Terminate, Text
from mavwire.dialect import mav


class AutoMode(NavMode):
    """``paused``: DO_PAUSE_CONTINUE(0) holds the mission, circling where it paused, until a
    continue (or any entry into AUTO) resumes the current item from where the aircraft is."""

    number = Mode.AUTO

    def __init__(self) -> None:
        self.paused = False

    def pause(self, nav, here) -> NavStep:
        self.paused = True
        orbit = Orbit(here.position, nav.params["WP_LOITER_RAD"])
        return NavStep(PathTarget(orbit, here.alt_m), None, [CurrentChanged()])

    def enter(self, nav, here):
        self.paused = False
        start = None
        if not nav.mission_started or nav.mission.complete:
            start = 0  # under the ArduPilot identity seq 0 is home: the run goes on at 1
        done = nav.mission.start(start, here.position, here.alt_m)
        nav.mission_started = True
        return outcome(nav, None, done)

    def step(self, nav, step):
        if self.paused:
            return NavStep()
        target, done = nav.mission.step(step)
        return outcome(nav, target, done)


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
    for servo, pwm in fx.servos:
        nav.outputs.set(servo, pwm)
    reports: list = [ItemReached(seq) for seq in done.reached]
    if fx.terminate:
        reports.append(Terminate())
    reports += [Text(mav.MAV_SEVERITY_WARNING, text) for text in done.warnings]
    if done.current_changed or done.complete:
        reports.append(CurrentChanged())
    next_mode = None
    if done.complete:
        reports.append(Text(mav.MAV_SEVERITY_INFO, "mission complete"))
        if done.landed:
            reports.append(Landed())  # on the ground: AUTO stays, the vehicle disarms
        else:
            next_mode = Mode.RTL if done.rtl else Mode.LOITER
    return NavStep(target, next_mode, reports)

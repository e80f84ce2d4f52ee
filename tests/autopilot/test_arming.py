"""Arming rules of the commander (pure): pre-arm checks name what failed; a disarm in flight needs
the force magic."""

from __future__ import annotations

from autopilot.commander import ACCEPTED, FAILED, Commander, Health, prearm_failures

GOOD = Health(plant_ok=True, position_ok=True, home_ok=True)


def test_each_failed_check_is_named():
    assert prearm_failures(GOOD) == []
    bad = Health(False, True, False, estimate_ok=False, mission_ok=False)
    assert prearm_failures(bad) == [
        "plant link not connected",
        "estimator not valid",
        "home not set",
        "AUTO with no mission",
    ]
    # without any estimate, "no position estimate" says it all
    assert prearm_failures(Health(True, False, True, estimate_ok=False)) == ["no position estimate"]


def test_refused_arming_says_why_and_force_arms_anyway():
    c = Commander()
    result, text = c.arm(Health(True, True, True, mission_ok=False), force=False)
    assert result != ACCEPTED and text == "PreArm: AUTO with no mission" and not c.armed
    assert c.arm(Health(True, True, True, mission_ok=False), force=True)[0] == ACCEPTED and c.armed


def test_disarm_in_flight_only_when_forced():
    c = Commander()
    c.arm(GOOD, force=False)
    result, text = c.disarm(flying=True, force=False)
    assert result == FAILED and "21196" in text and c.armed
    assert c.disarm(flying=True, force=True) == (ACCEPTED, "disarmed in flight (forced)") and not c.armed
    c.arm(GOOD, force=False)
    assert c.disarm(flying=False) == (ACCEPTED, "disarmed") and not c.armed
    assert c.disarm(flying=True) == (ACCEPTED, "")  # already disarmed

"""The camera's distance trigger."""

from __future__ import annotations

from autopilot.camera import DistanceTrigger


def test_camera_distance_trigger():
    cam = DistanceTrigger()
    cam.set_distance(20.0)
    shots = [cam.step(0.0, float(x)) for x in range(0, 101)]
    assert sum(shots) == 6 and shots[0]  # at once, then every 20 m
    cam.set_distance(0.0)
    assert not any(cam.step(0.0, float(x)) for x in range(100, 200))

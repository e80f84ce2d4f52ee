"""Camera triggering by distance flown (DO_SET_CAM_TRIGG_DIST), pure.

A shot is taken when the trigger is switched on and then every ``distance`` metres of horizontal
ground track, like ArduPilot's AP_Camera distance trigger.
"""

from __future__ import annotations

import math


class DistanceTrigger:
    def __init__(self) -> None:
        self.distance_m = 0.0
        self.shots = 0
        self._since = 0.0
        self._last: tuple[float, float] | None = None
        self._pending = False

    def set_distance(self, distance_m: float) -> None:
        """0 stops triggering; a positive distance starts it with a shot at once."""
        was_on = self.distance_m > 0.0
        self.distance_m = max(0.0, distance_m)
        if self.distance_m > 0.0 and not was_on:
            self._since = 0.0
            self._pending = True

    def trigger_once(self) -> None:
        self._pending = True

    def step(self, north: float, east: float) -> bool:
        """Advance to position (m, home NED); True if a shot is taken now."""
        if self._last is not None and self.distance_m > 0.0:
            self._since += math.hypot(north - self._last[0], east - self._last[1])
        self._last = (north, east)
        shot = self._pending
        if self.distance_m > 0.0 and self._since >= self.distance_m:
            self._since -= self.distance_m * math.floor(self._since / self.distance_m)
            shot = True
        self._pending = False
        if shot:
            self.shots += 1
        return shot

"""Commander: flight mode, arming with pre-arm checks, and the failsafes.

Pure: the vehicle reports what it knows (plant link, position, home, GCS heartbeats with their
wall-clock time) and asks for transitions; the commander answers with results and reasons. The
GCS-loss timer runs on the wall clock because the GCS's heartbeats do (at 100x lockstep a 5 s
timeout on HIL time would fire between two 1 Hz heartbeats).
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.modes import Mode

# MAV_RESULT
ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4


@dataclass(frozen=True, slots=True)
class Health:
    plant_ok: bool
    position_ok: bool
    home_ok: bool


def prearm_failures(health: Health) -> list[str]:
    """Reasons arming is refused (empty when it may arm)."""
    out = []
    if not health.plant_ok:
        out.append("plant link not connected")
    if not health.position_ok:
        out.append("no position estimate")
    if not health.home_ok:
        out.append("home not set")
    return out


class Commander:
    """Mode and arming state plus the failsafe timers."""

    def __init__(self, initial_mode: Mode = Mode.MANUAL) -> None:
        self.mode = initial_mode
        self.armed = False
        self._gcs_last_s: float | None = None
        self._gcs_failsafe = False
        self.plant_lost = False

    def arm(self, health: Health, force: bool) -> tuple[int, str]:
        if self.armed:
            return ACCEPTED, ""
        failures = prearm_failures(health)
        if failures and not force:
            return DENIED, "PreArm: " + ", ".join(failures)
        self.armed = True
        return ACCEPTED, "armed"

    def disarm(self) -> tuple[int, str]:
        if not self.armed:
            return ACCEPTED, ""
        self.armed = False
        return ACCEPTED, "disarmed"

    def set_mode(self, mode: Mode) -> bool:
        """Switch mode; True if it changed."""
        changed = mode is not self.mode
        self.mode = mode
        return changed

    # -- failsafes -----------------------------------------------------------------------------
    def gcs_heartbeat(self, wall_s: float) -> None:
        self._gcs_last_s = wall_s
        self._gcs_failsafe = False

    def check_gcs(self, wall_s: float, enabled: bool, timeout_s: float, action: int) -> Mode | None:
        """The mode the GCS-loss failsafe switches to now, or None. Fires once per loss, only while
        armed and only after a GCS has been heard at all (a pymavlink script without heartbeats
        never trips it)."""
        if not enabled or not self.armed or self._gcs_last_s is None or self._gcs_failsafe:
            return None
        if wall_s - self._gcs_last_s < timeout_s:
            return None
        self._gcs_failsafe = True
        return {1: Mode.RTL, 2: Mode.LOITER}.get(action)

    @property
    def gcs_failsafe_active(self) -> bool:
        return self._gcs_failsafe

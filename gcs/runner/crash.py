"""A crash as the ground sees it: the vehicle's landed state turns ON_GROUND (EXTENDED_SYS_STATE)
straight from the air (not after LANDING: that is a landing; nor at the start: it began on the ground)
or it says CRASH (STATUSTEXT); where and when come from the last position it reported before that.

:func:`find_crash` reads a flight's messages after the fact; :class:`CrashWatch` follows a live link
with the same rule (feed it every message)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass, replace

from mavwire.dialect import mav

#: the start of the STATUSTEXT the autopilot sends when it detects a crash
CRASH_TEXT = "CRASH"


@dataclass(frozen=True)
class Crash:
    """Time (s since boot, sim time), position (deg; m above home) at the last report before the
    crash, and what the vehicle said."""

    time_s: float
    lat_deg: float
    lon_deg: float
    height_m: float
    text: str

    def describe(self) -> str:
        return (
            f"crashed at t={self.time_s:.1f} s near {self.lat_deg:.6f}, {self.lon_deg:.6f} "
            f"({self.height_m:.1f} m above home): {self.text}"
        )

    def as_dict(self) -> dict:
        return asdict(self)


class CrashWatch:
    """Follows a vehicle's messages; ``crash`` is set from the first sign of a crash on."""

    def __init__(self) -> None:
        self.crash: Crash | None = None
        self._position = None
        self._text = ""
        self._landed_state = mav.MAV_LANDED_STATE_UNDEFINED

    def see(self, msg) -> None:
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            self._position = msg
            return
        said = kind == "STATUSTEXT" and _text(msg).startswith(CRASH_TEXT)
        down = False
        if kind == "EXTENDED_SYS_STATE":
            before, self._landed_state = self._landed_state, msg.landed_state
            flying = (mav.MAV_LANDED_STATE_IN_AIR, mav.MAV_LANDED_STATE_TAKEOFF)
            down = msg.landed_state == mav.MAV_LANDED_STATE_ON_GROUND and before in flying
        if said and not self._text:
            self._text = _text(msg)
        if self.crash is None and (said or down):
            p = self._position
            self.crash = Crash(
                p.time_boot_ms / 1000 if p else 0.0,
                p.lat * 1e-7 if p else 0.0,
                p.lon * 1e-7 if p else 0.0,
                p.relative_alt / 1000 if p else 0.0,
                self._text or "landed state ON_GROUND",
            )
        elif self.crash is not None and said and self.crash.text != self._text:
            self.crash = replace(self.crash, text=self._text)


def _text(msg) -> str:
    text = msg.text
    return text.decode("ascii", "replace") if isinstance(text, bytes) else str(text)


def find_crash(messages: Iterable) -> Crash | None:
    """The crash in a flight's messages (in order), or None."""
    watch = CrashWatch()
    for msg in messages:
        watch.see(msg)
    return watch.crash

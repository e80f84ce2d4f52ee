"""Reference shaping for the tube MPC: airspeed, altitude and roll references rate-limited from the
measured state (pure: time enters as the period dt).

The tube holds only where the linear model plus the design's W describe the plant. A reference step
makes the MPC jump its inputs: a roll step of 20 deg asks for the whole aileron budget at once, the
elevons then slew for several physics steps (the plant's surface rate limit, which the linear model
lacks) and the aircraft rolls at rates where the level-flight model is far off; the one-step model
error of such a tick was up to 4e5 x the paper's W on p (benchmarks/tube_residual.py, phase
``start``). Each reference here starts at the measured value on the first tick after a reset and then
moves toward the commanded one at no more than its rate, so a manoeuvre is flown as a ramp the linear
model follows (a reference governor in its simplest, rate-limit form: Gilbert, Kolmanovsky & Tan 1995
choose the largest admissible step; here the admissible rate is fixed offline from the measured
residual and the flights). A reference that moves slower than its rate is passed through unchanged.
Only a design whose W was measured with this shaping uses it (trmpc.TrmpcController).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class RampRates:
    """Largest rates of the shaped references: airspeed m/s per s, altitude m/s, roll rad/s."""

    airspeed_mps2: float
    altitude_mps: float
    roll_radps: float


#: the TRMPC's rates: a 20 deg roll in 1/3 s, a climb of 1.5 m/s (6.4 deg of flight-path angle at
#: 13.5 m/s), 0.5 m/s per s of airspeed. A 20 deg/s roll rate keeps a roll-in's one-step model error
#: inside the design W, but the course loop (base.py) then lags the survey's 30 deg turns and the
#: default flight's lane cross-track RMS was 15 m (0.20 m at 60 deg/s); at 60 deg/s a roll-in of a
#: spread plant exceeds W on p and phi (benchmarks/tube_residual.py, docs/architecture.md)
TRMPC_RATES = RampRates(airspeed_mps2=0.5, altitude_mps=1.5, roll_radps=math.radians(60.0))


def _toward(value: float, target: float, step: float) -> float:
    return target if abs(target - value) <= step else value + math.copysign(step, target - value)


class ReferenceRamp:
    """Rate-limited (airspeed, altitude, roll) references, started from the measured values."""

    def __init__(self, rates: RampRates = TRMPC_RATES):
        self.rates = rates
        self._refs: tuple[float, float, float] | None = None

    def reset(self) -> None:
        self._refs = None

    def step(
        self,
        measured: tuple[float, float, float],
        commanded: tuple[float, float, float],
        dt: float,
    ) -> tuple[float, float, float]:
        """The shaped (airspeed m/s, altitude m, roll rad) for this tick: ``measured`` the aircraft's
        own values (used on the first tick), ``commanded`` the references asked for, dt the period (s)."""
        r = self.rates
        prev = measured if self._refs is None else self._refs
        limits = (r.airspeed_mps2 * dt, r.altitude_mps * dt, r.roll_radps * dt)
        refs = tuple(_toward(p, c, lim) for p, c, lim in zip(prev, commanded, limits, strict=True))
        self._refs = refs
        return refs

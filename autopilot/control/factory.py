"""Pick a controller by name: ``make_controller("trmpc" | "pid" | "lqr", ...)``.

The flight loop calls this at start-up; the controller's models, gains and sets come from a stored
design artifact (see artifact.py), never from `sim`.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

from autopilot.control.api import Controller
from autopilot.control.artifact import Artifact, PidGains, load

KINDS = ("trmpc", "pid", "lqr")
VARIANTS = ("mayne", "chisci", "paper")
BACKENDS = ("daqp", "osqp", "clarabel")
WEIGHTS = ("default", "paper")


def _gains(base: PidGains, gains: PidGains | dict | None) -> PidGains | None:
    if gains is None or isinstance(gains, PidGains):
        return gains
    known = {f.name for f in fields(PidGains)}
    bad = sorted(set(gains) - known)
    if bad:
        raise ValueError(f"unknown PID gain {bad[0]!r} (known: {', '.join(sorted(known))})")
    return replace(base, **{k: float(v) for k, v in gains.items()})


def make_controller(
    kind: str = "trmpc",
    *,
    variant: str = "mayne",
    backend: str = "daqp",
    weights: str = "default",
    artifact: Artifact | str | Path | None = None,
    gains: PidGains | dict | None = None,
    airframe: str = "mh850",
) -> Controller:
    """Build a controller core.

    kind: "trmpc", "pid" or "lqr". variant (TRMPC): "mayne", "chisci" or "paper". backend (TRMPC QP):
    "daqp" (condensed), "osqp" (sparse, warm-started) or "clarabel". weights: which shipped artifact,
    "default" or "paper" (Table I). artifact: an Artifact or a path overriding the shipped one. gains:
    PID gain overrides (PidGains or a dict of field -> value). Raises ValueError naming a bad value.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown controller kind {kind!r} (choose from {', '.join(KINDS)})")
    if variant not in VARIANTS:
        raise ValueError(f"unknown TRMPC variant {variant!r} (choose from {', '.join(VARIANTS)})")
    if backend not in BACKENDS:
        raise ValueError(f"unknown QP backend {backend!r} (choose from {', '.join(BACKENDS)})")
    if weights not in WEIGHTS:
        raise ValueError(f"unknown weights {weights!r} (choose from {', '.join(WEIGHTS)})")
    art = artifact if isinstance(artifact, Artifact) else load(artifact, airframe=airframe, weights=weights)
    pid_gains = _gains(art.pid, gains)
    if kind == "pid":
        from autopilot.control.pid import PidController

        return PidController(art, pid_gains)
    if art.lon is None or art.lat is None:
        raise ValueError(f"design artifact for {art.airframe!r} has no MPC/LQR design; run `cropwing design`")
    if pid_gains is not None:
        art = replace(art, pid=pid_gains)
    if kind == "lqr":
        from autopilot.control.lqr import LqrController

        return LqrController(art)
    from autopilot.control.trmpc import TrmpcController

    return TrmpcController(art, variant=variant, backend=backend)

"""Pick a controller by name: ``make_controller("trmpc" | "pid" | "lqr", ...)``.

The flight loop calls this at start-up; the controller's models, gains and sets come from a stored
design artifact (see artifact.py), never from `sim`. Every name is checked against the registries
in registry.py, so a registered controller, variant, backend or weight set is accepted here as is.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

from autopilot.control.api import Controller
from autopilot.control.artifact import Artifact, PidGains, load
from autopilot.control.registry import BACKENDS, CONTROLLERS, VARIANTS, WEIGHTS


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

    kind: a CONTROLLERS name ("trmpc", "pid", "lqr"). variant (TRMPC): a VARIANTS name ("mayne",
    "chisci", "paper"). backend (TRMPC QP): a BACKENDS name ("daqp" condensed, "osqp" sparse and
    warm-started, "clarabel"). weights: a WEIGHTS name choosing the shipped artifact ("default" or
    "paper", Table I). artifact: an Artifact or a path overriding the shipped one. gains: PID gain
    overrides (PidGains or a dict of field -> value). Raises ValueError naming a bad value (an unknown
    name, an unknown gain, an unreadable artifact, an artifact without the MPC design a kind needs).
    """
    build = CONTROLLERS[kind]
    VARIANTS[variant]
    BACKENDS[backend]
    WEIGHTS[weights]
    art = artifact if isinstance(artifact, Artifact) else load(artifact, airframe=airframe, weights=weights)
    pid_gains = _gains(art.pid, gains)
    if pid_gains is not None:
        art = replace(art, pid=pid_gains)
    return build(art, variant=variant, backend=backend)

"""The controllers, TRMPC variants, QP backends and design weight sets, each named once.

Parameters (CTRL_TYPE, CTRL_VARIANT, CTRL_BACKEND, CTRL_WEIGHTS), command lines and benchmarks read
their choices and numbers from these registries; the number of an entry is its registration order,
and stored parameter files use those numbers, so new entries go at the end of their table.

- CONTROLLERS: name -> builder ``(artifact, *, variant: str, backend: str) -> Controller``
  (the options name entries of VARIANTS and BACKENDS; a controller without them ignores them).
- VARIANTS: name -> :class:`~autopilot.control.trmpc.TubeVariant`.
- BACKENDS: name -> QP back end class (:class:`~autopilot.control.qp.problem.QpBackend`).
- WEIGHTS: name -> :class:`~autopilot.control.design.weights.WeightSet`; the shipped artifact of a
  set is ``artifacts/<airframe>[-<name>].json`` (artifact.artifact_path).
"""

from __future__ import annotations

from collections.abc import Callable

from autopilot.control.api import Controller
from autopilot.registry import Registry

ControllerBuilder = Callable[..., Controller]

CONTROLLERS: Registry[ControllerBuilder] = Registry("controller")
VARIANTS: Registry = Registry("TRMPC variant")
BACKENDS: Registry = Registry("QP backend")
WEIGHTS: Registry = Registry("design weight set")


def build_trmpc(artifact, *, variant: str, backend: str) -> Controller:
    """The TRMPC with the registered ``variant`` and QP ``backend``, labelled "trmpc-<variant>"."""
    from autopilot.control.trmpc import TrmpcController

    return TrmpcController(artifact, VARIANTS[variant], BACKENDS[backend], name=f"trmpc-{variant}")


def build_pid(artifact, **_options: str) -> Controller:
    """The PID baseline with the artifact's gains (variant and backend do not apply)."""
    from autopilot.control.pid import PidController

    return PidController(artifact)


def build_lqr(artifact, **_options: str) -> Controller:
    """The LQR baseline on the artifact's DARE gains (variant and backend do not apply)."""
    from autopilot.control.lqr import LqrController

    return LqrController(artifact)


# The order of each block is the parameter code: CTRL_TYPE, CTRL_VARIANT, CTRL_BACKEND, CTRL_WEIGHTS.
# Entries are imported when first looked up, so reading the names (a command line's choices, the
# parameter table) loads no solver.
CONTROLLERS.register("trmpc", build_trmpc)
CONTROLLERS.register("pid", build_pid)
CONTROLLERS.register("lqr", build_lqr)

VARIANTS.register_lazy("mayne", "autopilot.control.trmpc:MAYNE")
VARIANTS.register_lazy("chisci", "autopilot.control.trmpc:CHISCI")
VARIANTS.register_lazy("paper", "autopilot.control.trmpc:PAPER")

BACKENDS.register_lazy("daqp", "autopilot.control.qp.daqp:DaqpBackend")
BACKENDS.register_lazy("osqp", "autopilot.control.qp.osqp:OsqpBackend")
BACKENDS.register_lazy("clarabel", "autopilot.control.qp.clarabel:ClarabelBackend")

WEIGHTS.register_lazy("default", "autopilot.control.design.weights:DEFAULT")
WEIGHTS.register_lazy("paper", "autopilot.control.design.weights:PAPER")

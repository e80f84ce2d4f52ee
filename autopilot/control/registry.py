"""The controllers, TRMPC variants, QP backends and design weight sets, each named once.

Parameters (CTRL_TYPE, CTRL_VARIANT, CTRL_BACKEND, CTRL_WEIGHTS), command lines and benchmarks read
their choices and numbers from these registries.
"""

from __future__ import annotations

from autopilot.registry import Registry

CONTROLLERS: Registry = Registry("controller")
VARIANTS: Registry = Registry("TRMPC variant")
BACKENDS: Registry = Registry("QP backend")
WEIGHTS: Registry = Registry("design weight set")

# transitional: names only, until the control owner registers the builders themselves
for _registry, _names in (
    (CONTROLLERS, ("trmpc", "pid", "lqr")),
    (VARIANTS, ("mayne", "chisci", "paper")),
    (BACKENDS, ("daqp", "osqp", "clarabel")),
    (WEIGHTS, ("default", "paper")),
):
    for _name in _names:
        _registry.register(_name, None)

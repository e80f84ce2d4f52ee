"""Command-line values of the ground tools, checked once (pure).

Every check raises :class:`BadInput` with a one-line message naming the option and the value, which
the commands print before exiting with status 2.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


class BadInput(ValueError):
    """A command-line value that cannot be used; the message names it."""


def number(text: str, name: str) -> float:
    """``text`` as a finite float; BadInput naming option ``name`` otherwise."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise BadInput(f"{name} must be a number, got {text!r}")
    return value


def choice(value: str | None, choices: Iterable[str], name: str) -> str | None:
    """``value`` if it is one of ``choices`` (or None: the default applies); BadInput otherwise."""
    choices = tuple(choices)
    if value is not None and value not in choices:
        raise BadInput(f"{name} {value!r} is not one of {', '.join(choices)}")
    return value


def parameter_settings(items: Iterable[str]) -> dict[str, float]:
    """``--set NAME=VALUE`` options as {NAME: VALUE} in order given (a later NAME wins); BadInput for
    an item without a name or with a value that is not a finite number."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise BadInput(f"--set {item!r} must be NAME=VALUE")
        out[name] = number(value, f"--set {name}")
    return out

"""The planner's one error type: bad input, reported as one line naming the offending value."""

from pathlib import Path


class PlanningError(ValueError):
    """Input the planner refuses; the CLI prints it and exits with status 2."""


def read_input(path: Path, what: str) -> str:
    """The UTF-8 text of an input file; a missing one is a PlanningError naming it (``what``: e.g.
    "mission file")."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PlanningError(f"{what} {str(path)!r} does not exist") from None

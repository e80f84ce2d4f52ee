"""The planner's one error type: bad input, reported as one line naming the offending value."""

from pathlib import Path


class PlanningError(ValueError):
    """Input the planner refuses; the CLI prints it and exits with status 2."""


def read_input(path: Path, what: str) -> str:
    """The UTF-8 text of an input file; a missing, unreadable or non-UTF-8 one is a PlanningError
    naming it (``what``: e.g. "mission file")."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PlanningError(f"{what} {str(path)!r} does not exist") from None
    except UnicodeDecodeError as exc:
        raise PlanningError(f"{what} {str(path)!r} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise PlanningError(f"{what} {str(path)!r} cannot be read: {exc.strerror}") from None

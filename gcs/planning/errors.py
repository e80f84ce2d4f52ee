"""The planner's one error type: bad input, reported as one line naming the offending value."""


class PlanningError(ValueError):
    """Input the planner refuses; the CLI prints it and exits with status 2."""

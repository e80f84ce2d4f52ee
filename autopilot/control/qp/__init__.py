"""The nominal MPC problem of one axis (problem.py) and its QP back ends, one module each.

A back end is a class built from an :class:`~autopilot.control.qp.problem.MpcProblem` whose
``solve(QpData) -> QpResult`` never raises; adding one is a new module here plus one line in
``autopilot/control/registry.py`` (``BACKENDS``).
"""

"""DAQP (dual active set) on the condensed QP; the Model keeps its working set between solves."""

from __future__ import annotations

import numpy as np

from autopilot.control.qp.problem import MpcProblem, QpData, QpResult


class DaqpBackend:
    """DAQP on the condensed QP, warm-started from the previous working set."""

    def __init__(self, prob: MpcProblem):
        import daqp

        self._daqp = daqp
        self.prob = prob
        self.model = None
        self.sense = np.zeros(prob.n_vars + prob.n_general, dtype=np.int32)

    def solve(self, data: QpData) -> QpResult:
        f, lo, hi = self.prob.condensed(data)
        try:
            if self.model is None:
                self.model = self._daqp.Model()
                flag, _ = self.model.setup(self.prob.h, f, self.prob.a_general, hi, lo, self.sense)
                if flag < 0:
                    self.model = None
                    return QpResult(None, 0.0)
            else:
                self.model.update(f=f, bupper=hi, blower=lo)
            x, _, flag, info = self.model.solve()
        except Exception:  # noqa: BLE001 - a solver failure must never reach the flight loop
            self.model = None
            return QpResult(None, 0.0)
        solve_s = float(info.get("solve_time", 0.0)) if isinstance(info, dict) else 0.0
        if flag <= 0:
            self.model = None  # a failed working set is not a good warm start
            return QpResult(None, solve_s)
        # Model.solve returns a fresh array: dv0 may be a view of it
        x = np.asarray(x)
        return QpResult(x[: self.prob.m], solve_s, x)

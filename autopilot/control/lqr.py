"""LQR baseline: u = u_s + K_lqr (x - x_s) per axis at the design sample time ts_s, clipped to the input box.

K_lqr is the DARE gain of the stored design (same weights as the TRMPC), so the two differ only by
the constraint handling.
"""

from __future__ import annotations

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.artifact import Artifact, mpc_axes
from autopilot.control.base import BaseController, RateGate
from autopilot.control.bounds import BoxCounter
from autopilot.control.tracking import Tracking


class LqrController(BaseController):
    """The LQR baseline on the Controller protocol (api.py)."""

    name = "lqr"

    def __init__(self, artifact: Artifact):
        """ArtifactError if ``artifact`` has no MPC/LQR design."""
        mpc_axes(artifact)
        super().__init__(artifact)
        self.tracking = Tracking(artifact)
        self.gate = RateGate(artifact.lon.ts_s)
        #: X and U violations at every LQR tick, the figures the TRMPC reports (bounds.py)
        self.bounds = BoxCounter(artifact)
        self._reset_inner()

    def _reset_inner(self) -> None:
        self.tracking.reset()
        self.gate.reset()
        self.bounds.reset()
        self.status.axes = self.bounds.figures
        self._held = (self.artifact.trim.throttle, self.artifact.trim.elevator_rad, 0.0)

    def _inner(
        self, state: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> tuple[float, float, float]:
        lon, lat, trim = self.artifact.lon, self.artifact.lat, self.artifact.trim
        period = self.gate.due(state.time_s)
        if period is None:
            return self._held
        tg = self.tracking.targets(state, airspeed_ref, altitude_ref, roll_ref, period, applied=self._held)
        demand_lon = tg.us_lon + lon.k_lqr @ (tg.x_lon - tg.xs_lon)
        demand_lat = tg.us_lat + lat.k_lqr @ (tg.x_lat - tg.xs_lat)
        self.bounds.observe(
            state,
            trim.throttle + demand_lon[0],
            trim.elevator_rad + demand_lon[1],
            trim.aileron_rad + demand_lat[0],
        )
        u_lon = np.clip(demand_lon, lon.u_min, lon.u_max)
        u_lat = np.clip(demand_lat, lat.u_min, lat.u_max)
        self._held = (trim.throttle + u_lon[0], trim.elevator_rad + u_lon[1], trim.aileron_rad + u_lat[0])
        return self._held

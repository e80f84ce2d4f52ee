"""X and U violations of a controller without a tube (PID, LQR), counted the way the TRMPC counts
its own (api.AxisFigures), so every controller's figures compare on the same seeds.

At every MPC tick (the design's ts_s, scheduled from ``state.time_s``) the measured deviation from
the design trim -- longitudinal (u, alpha, theta, q), lateral (v, p, r, phi); SI, rad -- is checked
against the box X of the design and the demanded input deviation (before the controller's own clip)
against U. The altitude error is not checked: the TRMPC measures h~ from a moving anchor clipped
inside X, so it never counts there either. No tube is claimed: ``tube_ticks`` stays 0 and the
containment reads "not measured" (None), never 100 %.
"""

from __future__ import annotations

from autopilot.control.api import AxisFigures, VehicleState
from autopilot.control.artifact import Artifact
from autopilot.control.base import RateGate

#: the longitudinal states checked against X (h~, index 4, is not; see the module docstring)
LON_CHECKED = 4


class BoxCounter:
    """Counts X and U violations per axis (pure: time from ``state.time_s``)."""

    def __init__(self, artifact: Artifact):
        """ArtifactError-free for a PID-only artifact: without an MPC design there are no boxes and
        :meth:`observe` counts nothing (``figures`` stays empty)."""
        self.art = artifact
        self.gate = RateGate(artifact.lon.ts_s if artifact.lon is not None else 0.1)
        self.figures: dict[str, AxisFigures] = {}
        self.reset()

    def reset(self) -> None:
        self.gate.reset()
        has_boxes = self.art.lon is not None and self.art.lat is not None
        self.figures = {"lon": AxisFigures(), "lat": AxisFigures()} if has_boxes else {}

    def observe(self, s: VehicleState, throttle: float, elevator_rad: float, aileron_rad: float) -> None:
        """One board tick: the state and the demanded absolute (throttle, elevator, aileron) before
        any clip; counted only at MPC ticks."""
        if not self.figures or self.gate.due(s.time_s) is None:
            return
        t, lon, lat = self.art.trim, self.art.lon, self.art.lat
        x_lon = (s.u_mps - t.u_mps, s.alpha_rad - t.alpha_rad, s.pitch_rad - t.theta_rad, s.q_radps)
        x_lat = (s.v_mps, s.p_radps, s.r_radps, s.roll_rad)
        u_lon = (throttle - t.throttle, elevator_rad - t.elevator_rad)
        u_lat = (aileron_rad - t.aileron_rad,)
        for name, axis, x, u in (("lon", lon, x_lon, u_lon), ("lat", lat, x_lat, u_lat)):
            fig = self.figures[name]
            fig.ticks += 1
            x_max = axis.x_max.tolist()[: len(x)]
            fig.x_violations += any(abs(a) > b for a, b in zip(x, x_max, strict=True))
            fig.u_violations += any(
                a > hi or a < lo
                for a, lo, hi in zip(u, axis.u_min.tolist(), axis.u_max.tolist(), strict=True)
            )

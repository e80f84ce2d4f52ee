"""Flight metrics from a :class:`~gcs.report.telemetry.Flight` (pure): the paper's err_V, err_h and
cross-track error (Fig. 6), per-lane tracking, camera triggers and coverage (Fig. 5).

Definitions (SI units; time in s of vehicle time):
- the mission window runs from the first MISSION_CURRENT in state ACTIVE to the first in state
  COMPLETE (the whole log when those are missing);
- CTE: signed distance from the active leg (cross-product form, :func:`gcs.report.geometry.cross_track`);
  lane figures use only samples on lanes (camera legs);
- err_h = altitude above home - the active leg's altitude; err_V = airspeed - the mission's airspeed
  (DO_CHANGE_SPEED) or ``v_ref`` (the paper: V_ref = V_0, h_ref = h_0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gcs.planning.camera import Camera
from gcs.report import mission_geometry as mg
from gcs.report import tube
from gcs.report.coverage import CoverageResult, FieldOfView, coverage, footprint, required_multiplicity
from gcs.report.geometry import cross_track, to_en
from gcs.report.telemetry import Flight


@dataclass(frozen=True)
class Survey:
    """What the plan knows beyond its items: the field (lat, lon deg pairs), the sensor's field of
    view, overlaps (fractions), the cruise airspeed (m/s) used when the mission has no airspeed
    item, and the imaging camera when the sensor is one (for the GSD; None for a footprint sensor)."""

    field_latlon: list[tuple[float, float]] | None = None
    fov: FieldOfView | None = None
    frontal_overlap: float = 0.0
    side_overlap: float = 0.0
    cruise_speed_mps: float | None = None
    camera: Camera | None = None


@dataclass
class Analysis:
    """Series for the plots and the summary figures (a flat JSON-ready dict)."""

    origin: tuple[float, float, float]
    legs: list[mg.Leg]
    t: np.ndarray
    east: np.ndarray
    north: np.ndarray
    cte: np.ndarray
    on_lane: np.ndarray
    err_h: np.ndarray
    hud_t: np.ndarray
    err_v: np.ndarray
    footprints: list[np.ndarray]
    trigger_en: np.ndarray
    coverage: CoverageResult | None
    field_en: np.ndarray | None
    summary: dict = field(default_factory=dict)


def _stats(x: np.ndarray) -> tuple[float | None, float | None]:
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return None, None
    return float(np.sqrt(np.mean(x**2))), float(np.max(np.abs(x)))


def _r(x: float | None, digits: int = 4) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def analyse(
    flight: Flight, survey: Survey | None = None, v_ref: float | None = None, skip_home_item: bool = False
) -> Analysis:
    """All metrics of one flight; ``v_ref`` (m/s) applies where neither mission nor survey give one."""
    survey = survey or Survey()
    pos = flight.position
    if len(pos["t"]) == 0:
        raise ValueError("the log has no GLOBAL_POSITION_INT from the vehicle: nothing to analyse")
    origin = flight.home or (float(pos["lat"][0]), float(pos["lon"][0]), 0.0)
    east, north = to_en(pos["lat"], pos["lon"], origin)
    t = pos["t"]
    t0 = flight.start_t if flight.start_t is not None else float(t[0])
    t1 = flight.end_t if flight.end_t is not None else float(t[-1])
    window = (t >= t0) & (t <= t1)

    legs = mg.legs(flight.mission, origin, skip_home_item)
    seq = pos["seq"].astype(int)
    leg_idx = mg.active_leg_index(legs, seq) if legs else np.full(len(t), -1)
    cte = np.full(len(t), np.nan)
    err_h = np.full(len(t), np.nan)
    on_lane = np.zeros(len(t), dtype=bool)
    for i, leg in enumerate(legs):
        sel = (leg_idx == i) & window
        cte[sel] = cross_track(east[sel], north[sel], leg.a, leg.b)
        err_h[sel] = pos["alt"][sel] - leg.alt_m
        on_lane[sel] = leg.is_lane
    if not legs and len(flight.nav["t"]):
        # no mission known: fall back to the vehicle's own cross-track error
        cte = np.interp(t, flight.nav["t"], flight.nav["xtrack"])
        cte[~window] = np.nan

    hud = flight.hud
    hud_t = hud.get("t", np.zeros(0))
    default_v = survey.cruise_speed_mps if survey.cruise_speed_mps else v_ref
    speeds = np.array([leg.airspeed_mps if leg.airspeed_mps else (default_v or np.nan) for leg in legs])
    if len(hud_t):
        hud_seq = hud["seq"].astype(int)
        hud_leg = mg.active_leg_index(legs, hud_seq) if legs else np.full(len(hud_t), -1)
        vref = np.where(
            hud_leg >= 0,
            speeds[np.clip(hud_leg, 0, None)] if legs else np.nan,
            default_v if default_v else np.nan,
        )
        err_v = hud["airspeed"] - vref
        err_v[(hud_t < t0) | (hud_t > t1)] = np.nan
    else:
        err_v = np.zeros(0)

    field_en = None
    cov = None
    footprints: list[np.ndarray] = []
    shots = [s for s in flight.triggers if t0 <= s.t <= t1]
    trig_e, trig_n = to_en([s.lat for s in shots], [s.lon for s in shots], origin) if shots else ([], [])
    if survey.fov is not None:
        for s, e, n in zip(shots, np.atleast_1d(trig_e), np.atleast_1d(trig_n), strict=True):
            quad = footprint(float(e), float(n), s.alt, s.roll, s.pitch, s.yaw, survey.fov)
            if quad is not None:
                footprints.append(quad)
    if survey.field_latlon:
        fe, fn = to_en([p[0] for p in survey.field_latlon], [p[1] for p in survey.field_latlon], origin)
        field_en = np.column_stack([fe, fn])
        if survey.fov is not None:
            cov = coverage(
                field_en, footprints, required_multiplicity(survey.frontal_overlap, survey.side_overlap)
            )

    lane_rms, lane_max = _stats(cte[on_lane])
    all_rms, all_max = _stats(cte[window])
    h_rms, h_max = _stats(err_h[window])
    v_rms, v_max = _stats(err_v)
    per_lane = []
    for i, leg in enumerate(legs):
        if leg.is_lane:
            rms, mx = _stats(cte[(leg_idx == i) & window])
            per_lane.append(
                {
                    "lane": len(per_lane) + 1,
                    "to_item": leg.end_seq,
                    "length_m": _r(leg.length, 1),
                    "cte_rms_m": _r(rms),
                    "cte_max_m": _r(mx),
                    "flown": rms is not None,
                }
            )
    act = flight.actuators
    surf = None
    if len(act.get("t", [])):
        in_window = (act["t"] >= t0) & (act["t"] <= t1)
        if in_window.any():
            surf = math.degrees(
                float(np.max(np.abs(np.concatenate([act["right"][in_window], act["left"][in_window]]))))
            )
    step = np.hypot(np.diff(east[window]), np.diff(north[window]))
    summary = {
        "mission_complete": flight.end_t is not None,
        "flight_time_s": _r(t1 - t0, 2),
        "distance_m": _r(float(step.sum()), 1),
        "lanes": len(per_lane),
        "lanes_flown": sum(1 for lane in per_lane if lane["flown"]),
        "cte_lane_rms_m": _r(lane_rms),
        "cte_lane_max_m": _r(lane_max),
        "cte_rms_m": _r(all_rms),
        "cte_max_m": _r(all_max),
        "err_v_rms_mps": _r(v_rms),
        "err_v_max_mps": _r(v_max),
        "err_h_rms_m": _r(h_rms),
        "err_h_max_m": _r(h_max),
        "triggers": len(shots),
        "coverage_pct": _r(100 * cov.fraction, 2) if cov else None,
        "coverage_any_pct": _r(100 * cov.fraction_any, 2) if cov else None,
        "coverage_k": cov.k if cov else None,
        "max_surface_deg": _r(surf, 2),
        **tube.figures(flight.named_values),
        "per_lane": per_lane,
    }
    return Analysis(
        origin,
        legs,
        t,
        east,
        north,
        cte,
        on_lane,
        err_h,
        hud_t,
        err_v,
        footprints,
        np.column_stack([np.atleast_1d(trig_e), np.atleast_1d(trig_n)]) if shots else np.zeros((0, 2)),
        cov,
        field_en,
        summary,
    )

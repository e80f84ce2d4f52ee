"""SIL against HIL (pure): the distance between the two flights' ground truth tick by tick and against
the SIL path, and the true roll on the lanes, where a delayed roll loop rings.

Positions are east/north metres from an origin (lat deg, lon deg, alt m); times are sim seconds;
angles radians unless a name says degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs.report.geometry import to_en


@dataclass
class Discrepancy:
    """Per common tick: time (s), SIL and HIL east/north (m from home), their distance (m)."""

    t: np.ndarray
    sil_en: np.ndarray
    hil_en: np.ndarray
    distance: np.ndarray

    def summary(self, on_lane: np.ndarray) -> dict:
        """Largest and RMS distance (m), where and when the largest is, RMS on lanes and in turns
        (``on_lane`` per tick), and the distance to the SIL path; ``{"ticks": 0}`` without ticks."""
        if not len(self.t):
            return {"ticks": 0}
        i = int(np.argmax(self.distance))
        lanes, turns = self.distance[on_lane], self.distance[~on_lane]

        def rms(x):
            return round(float(np.sqrt(np.mean(x**2))), 4) if len(x) else None

        return {
            "ticks": int(len(self.t)),
            "max_m": round(float(self.distance[i]), 4),
            "rms_m": rms(self.distance),
            "at_time_s": round(float(self.t[i]), 2),
            "at_east_m": round(float(self.sil_en[i, 0]), 1),
            "at_north_m": round(float(self.sil_en[i, 1]), 1),
            "at_lane": bool(on_lane[i]),
            "lane_rms_m": rms(lanes),
            "turn_rms_m": rms(turns),
            "path_max_m": round(float(self.path_distance.max()), 4),
            "path_rms_m": rms(self.path_distance),
        }

    @property
    def path_distance(self) -> np.ndarray:
        """Per HIL tick: distance (m) to the nearest SIL tick's position, whatever its time."""
        from scipy.spatial import cKDTree

        return cKDTree(self.sil_en).query(self.hil_en)[0]


def roll_of(q) -> float:
    """Roll (rad, 3-2-1 Euler) of a unit quaternion (w, x, y, z), as HIL_STATE_QUATERNION carries it."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def plant_truth(messages) -> dict[int, tuple[float, float, float]]:
    """time_usec -> (lat deg, lon deg, roll rad) of each tick's HIL_STATE_QUATERNION in a plant-link
    recording (the first copy of a re-sent tick)."""
    out: dict[int, tuple[float, float, float]] = {}
    for msg in messages:
        if msg.get_type() == "HIL_STATE_QUATERNION" and msg.time_usec not in out:
            out[msg.time_usec] = (msg.lat * 1e-7, msg.lon * 1e-7, roll_of(tuple(msg.attitude_quaternion)))
    return out


def discrepancy(sil, hil: dict[int, tuple], origin) -> Discrepancy:
    """Tick-by-tick distance between the SIL record (a :class:`gcs.sil.SilResult`) and the HIL truth
    (:func:`plant_truth`), on the ticks both have."""
    rows = [
        (u, la, lo, *hil[u][:2]) for u, la, lo in zip(sil.t_usec, sil.lat, sil.lon, strict=True) if u in hil
    ]
    if not rows:
        empty = np.zeros((0, 2))
        return Discrepancy(np.zeros(0), empty, empty, np.zeros(0))
    a = np.array(rows, dtype=float)
    se, sn = to_en(a[:, 1], a[:, 2], origin)
    he, hn = to_en(a[:, 3], a[:, 4], origin)
    sil_en, hil_en = np.column_stack([se, sn]), np.column_stack([he, hn])
    return Discrepancy(a[:, 0] * 1e-6, sil_en, hil_en, np.hypot(se - he, sn - hn))


def on_lane_at(d: Discrepancy, sil_an) -> np.ndarray:
    """Per discrepancy tick: whether SIL (its analysis ``sil_an``) is on a lane then."""
    if not len(d.t):
        return np.zeros(0, dtype=bool)
    return np.interp(d.t, sil_an.t, sil_an.on_lane.astype(float), left=0, right=0) > 0.5


def lane_roll_rms_deg(t_s, roll_rad, an) -> float | None:
    """RMS of the true roll angle (deg) over the ticks (time s, roll rad) that fall in the lane phases
    of the analysis ``an``, where the aircraft should hold its wings level; None without such ticks."""
    t, roll = np.asarray(t_s, dtype=float), np.asarray(roll_rad, dtype=float)
    if not len(t) or not len(an.t):
        return None
    on = np.interp(t, an.t, an.on_lane.astype(float), left=0, right=0) > 0.5
    return round(float(np.degrees(np.sqrt(np.mean(roll[on] ** 2)))), 3) if on.any() else None


@dataclass
class ComparedRun:
    """One HIL flight compared with SIL: its key and label, analysis summary (with lane roll RMS and
    wall time), lane roll RMS (deg), its discrepancy to SIL (per tick and summarised), and its true
    roll (rad) per tick (time s)."""

    key: str
    label: str
    summary: dict
    roll_deg: float | None
    d: Discrepancy
    d_summary: dict
    t_s: np.ndarray
    roll_rad: np.ndarray


def compare_run(key: str, label: str, truth: dict, an, sil, sil_an, wall_s: float) -> ComparedRun:
    """Compare one HIL flight (its :func:`plant_truth` and analysis ``an``) with SIL (``sil`` and its
    analysis ``sil_an``); lane phases are SIL's for every run, so each is judged on the same ticks."""
    d = discrepancy(sil, truth, sil_an.origin)
    usec = sorted(truth)
    t_s, roll = np.array(usec, dtype=float) * 1e-6, np.array([truth[u][2] for u in usec])
    lane_roll = lane_roll_rms_deg(t_s, roll, sil_an)
    summary = {**an.summary, "lane_roll_rms_deg": lane_roll, "wall_time_s": round(wall_s, 2)}
    return ComparedRun(key, label, summary, lane_roll, d, d.summary(on_lane_at(d, sil_an)), t_s, roll)

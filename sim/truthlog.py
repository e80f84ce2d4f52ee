"""Ground-truth log of a sim run: CSV (written as it goes) or NPZ (written on close).

One row per board tick: the :class:`sim.plant.Truth` fields below. The header (CSV ``#`` comment lines,
NPZ ``meta`` JSON string) records the airframe, the scenario and the drawn parameter spread, so a run
can be reproduced and its uncertainty known.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

COLUMNS = (
    "time_s",
    "north_m",
    "east_m",
    "altitude_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "p_radps",
    "q_radps",
    "r_radps",
    "airspeed_mps",
    "u_mps",
    "v_mps",
    "w_mps",
    "alpha_rad",
    "beta_rad",
    "course_rad",
    "lat_deg",
    "lon_deg",
    "alt_amsl_m",
    "elevon_right_rad",
    "elevon_left_rad",
    "throttle",
    "crashed",
)


def truth_row(t) -> tuple[float, ...]:
    return (
        t.time_s,
        t.north_m,
        t.east_m,
        t.altitude_m,
        *t.velocity_ned_mps,
        t.roll_rad,
        t.pitch_rad,
        t.yaw_rad,
        t.p_radps,
        t.q_radps,
        t.r_radps,
        t.airspeed_mps,
        t.u_mps,
        t.v_mps,
        t.w_mps,
        t.alpha_rad,
        t.beta_rad,
        t.course_rad,
        t.lat_deg,
        t.lon_deg,
        t.alt_amsl_m,
        t.elevon_right_rad,
        t.elevon_left_rad,
        t.throttle,
        float(t.crashed),
    )


class TruthLog:
    """``TruthLog(path, meta)``: ``.csv`` or ``.npz`` by suffix; ``meta`` a JSON-serialisable dict."""

    def __init__(self, path: str | Path, meta: dict):
        self.path = Path(path)
        self.kind = self.path.suffix.lower()
        if self.kind not in (".csv", ".npz"):
            raise ValueError(f"log file must end in .csv or .npz, got {str(path)!r}")
        self.meta = meta
        self._rows: list[tuple[float, ...]] = []
        self._fh = None
        if self.kind == ".csv":
            self._fh = self.path.open("w", encoding="utf-8")
            for key, value in meta.items():
                self._fh.write(f"# {key}: {json.dumps(value)}\n")
            self._fh.write(",".join(COLUMNS) + "\n")

    def write(self, truth) -> None:
        row = truth_row(truth)
        if self._fh is not None:
            self._fh.write(",".join(repr(float(v)) for v in row) + "\n")
        else:
            self._rows.append(row)

    def close(self, extra_meta: dict | None = None) -> None:
        meta = dict(self.meta, **(extra_meta or {}))
        if self._fh is not None:
            for key, value in (extra_meta or {}).items():
                self._fh.write(f"# {key}: {json.dumps(value)}\n")
            self._fh.close()
            self._fh = None
        elif self.kind == ".npz":
            data = np.array(self._rows, dtype=float).reshape(-1, len(COLUMNS))
            with self.path.open("wb") as fh:
                np.savez(fh, columns=np.array(COLUMNS), data=data, meta=json.dumps(meta))
            self.kind = "closed"

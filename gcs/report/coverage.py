"""Camera footprints on flat ground and the field's coverage (pure).

The sensor is fixed to the airframe looking down the body z axis (a nadir camera without gimbal), its
footprint's side across track (along the wing), so each shot's footprint moves with the roll, pitch
and yaw at the shot. Each image corner ray is rotated body -> NED and cut with the
ground plane at home height.

Coverage: the fraction of the field's area imaged at least k times, where k is the fewest images
that cover every point of the planned grid of shots, k = floor(1 / (1 - f)) * floor(1 / (1 - s)) for
frontal overlap f and sidelap s (k = 1 for the paper's 10 % / 10 %, k = 9 for 70 % / 70 %). So a
flight reaches 100 % exactly when every point is seen as often as the plan with its overlaps
promised. The field is rasterised in cells of ``cell_m`` (default 0.5 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as PolyPath


@dataclass(frozen=True)
class FieldOfView:
    """A body-fixed, down-looking sensor's field of view as tangents of its half angles: along track
    (body x) and across track (body y). Build it from any footprint: ``from_footprint``."""

    tan_half_along: float
    tan_half_across: float

    @classmethod
    def from_footprint(cls, side_m: float, front_m: float, altitude_m: float) -> FieldOfView:
        """From a footprint of ``side_m`` across and ``front_m`` along track at ``altitude_m``."""
        return cls(front_m / 2 / altitude_m, side_m / 2 / altitude_m)


def body_to_ned(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix body FRD -> NED for 3-2-1 Euler angles (rad)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy],
            [cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy],
            [-sp, sr * cp, cr * cp],
        ]
    )


def footprint(
    east: float, north: float, height: float, roll: float, pitch: float, yaw: float, fov: FieldOfView
) -> np.ndarray | None:
    """The four ground corners (east, north; m) of a shot taken ``height`` m above flat ground, or
    None when a corner ray does not reach the ground (the aircraft banked or pitched too far)."""
    tx, ty = fov.tan_half_along, fov.tan_half_across
    corners_body = np.array([[tx, ty, 1.0], [tx, -ty, 1.0], [-tx, -ty, 1.0], [-tx, ty, 1.0]])
    rays = corners_body @ body_to_ned(roll, pitch, yaw).T
    if height <= 0 or np.any(rays[:, 2] <= 1e-6):
        return None
    scale = height / rays[:, 2]
    return np.column_stack([east + rays[:, 1] * scale, north + rays[:, 0] * scale])


def required_multiplicity(frontal_overlap: float, side_overlap: float) -> int:
    """k: the fewest images covering any point of the planned shot grid (overlaps as fractions)."""

    def per_axis(f: float) -> int:
        return max(1, math.floor(1.0 / (1.0 - f) + 1e-9))

    return per_axis(frontal_overlap) * per_axis(side_overlap)


@dataclass
class CoverageResult:
    """fraction: share of the field seen >= k times; fraction_any: seen at least once;
    counts: images per cell (NaN outside the field), grid origin (east, north) and cell size (m)."""

    fraction: float
    fraction_any: float
    k: int
    counts: np.ndarray
    origin: tuple[float, float]
    cell_m: float


def coverage(
    field_en: np.ndarray, footprints: list[np.ndarray], k: int, cell_m: float = 0.5
) -> CoverageResult:
    """Rasterise the field polygon (N x 2 east/north metres) and count the footprints on each cell."""
    lo, hi = field_en.min(axis=0), field_en.max(axis=0)
    ne = max(1, int(math.ceil((hi[0] - lo[0]) / cell_m)))
    nn = max(1, int(math.ceil((hi[1] - lo[1]) / cell_m)))
    ce = lo[0] + (np.arange(ne) + 0.5) * cell_m
    cn = lo[1] + (np.arange(nn) + 0.5) * cell_m
    grid_e, grid_n = np.meshgrid(ce, cn)
    points = np.column_stack([grid_e.ravel(), grid_n.ravel()])
    inside = PolyPath(field_en).contains_points(points).reshape(grid_e.shape)
    counts = np.zeros(grid_e.shape, dtype=int)
    for quad in footprints:
        qlo, qhi = quad.min(axis=0), quad.max(axis=0)
        i0, i1 = np.searchsorted(cn, [qlo[1], qhi[1]])
        j0, j1 = np.searchsorted(ce, [qlo[0], qhi[0]])
        if i0 >= i1 or j0 >= j1:
            continue
        sub = np.column_stack([grid_e[i0:i1, j0:j1].ravel(), grid_n[i0:i1, j0:j1].ravel()])
        counts[i0:i1, j0:j1] += PolyPath(quad).contains_points(sub).reshape(i1 - i0, j1 - j0)
    cells = inside.sum()
    fraction = float((counts[inside] >= k).sum() / cells) if cells else 0.0
    fraction_any = float((counts[inside] >= 1).sum() / cells) if cells else 0.0
    shown = np.where(inside, counts.astype(float), np.nan)
    return CoverageResult(fraction, fraction_any, k, shown, (float(lo[0]), float(lo[1])), cell_m)

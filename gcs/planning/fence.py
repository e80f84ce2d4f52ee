"""A geofence for a planned survey: the field and the flown path plus the turn margin, home inside.

The inclusion polygon is the convex hull of the field, the flown path (transit, lanes, turns) and
the RTL circle over home, grown by a margin (default the plan's turn radius, the slack a turn flown
wide or a gust needs); each no-fly zone is an exclusion polygon. The return point is home. Written
as QGC WPL 110 fence items, the file MAVProxy's ``fence load`` and ``cropwing fence upload`` read,
and as the ``geoFence`` section of the plan's QGC ``.plan`` (QGroundControl uploads it with the mission).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.ops import unary_union

from gcs.fence_files import write_wpl
from gcs.planning.errors import PlanningError
from mavwire.dialect import mav
from mavwire.mission import MissionItem

#: the autopilot's default WP_LOITER_RAD: RTL circles home at this radius (m)
RTL_LOITER_RADIUS_M = 60.0
#: the hull is simplified by this much (m) and grown by as much again, so it stays outside
SIMPLIFY_M = 2.0
#: a fence polygon the autopilot accepts has at most this many vertices (autopilot/fence.py)
MAX_VERTICES = 500


def _rings(polygon: Polygon | MultiPolygon) -> list[Polygon]:
    return list(polygon.geoms) if isinstance(polygon, MultiPolygon) else [polygon]


def fence_polygons(plan, margin_m: float | None = None) -> tuple[Polygon, list[Polygon]]:
    """(inclusion polygon, exclusion polygons) in the field's ENU metres (x east, y north)."""
    margin = plan.turn_radius_m if margin_m is None else margin_m
    if not (math.isfinite(margin) and margin >= 0.0):
        raise PlanningError(f"--fence-margin {margin!r} must be a distance in metres, 0 or more")
    home_e, home_n = plan.field.to_enu(plan.home[0], plan.home[1])
    parts = [plan.field.polygon, Point(float(home_e), float(home_n)).buffer(RTL_LOITER_RADIUS_M)]
    if len(plan.path) >= 2:
        parts.append(LineString([(float(e), float(n)) for e, n in plan.path]))
    hull = unary_union(parts).convex_hull
    inclusion = hull.buffer(margin + SIMPLIFY_M, join_style="mitre").simplify(SIMPLIFY_M)
    exclusions = (
        [] if plan.no_fly is None else [Polygon(p.exterior).simplify(0.5) for p in _rings(plan.no_fly)]
    )
    for polygon in [inclusion, *exclusions]:
        if len(polygon.exterior.coords) - 1 > MAX_VERTICES:
            raise PlanningError(
                f"fence polygon of {len(polygon.exterior.coords) - 1} vertices (max {MAX_VERTICES})"
            )
    return inclusion, exclusions


def fence_items(plan, margin_m: float | None = None) -> list[MissionItem]:
    """The fence as mission items of type FENCE: return point (home), inclusion, exclusions."""
    inclusion, exclusions = fence_polygons(plan, margin_m)

    def e7(value) -> int:
        return int(round(float(value) * 1e7))

    items = [
        MissionItem(
            0,
            mav.MAV_FRAME_GLOBAL,
            mav.MAV_CMD_NAV_FENCE_RETURN_POINT,
            0,
            0,
            0,
            0,
            0,
            0,
            e7(plan.home[0]),
            e7(plan.home[1]),
            0.0,
        )  # fmt: skip
    ]
    polygons = [(mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, inclusion)]
    polygons += [(mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, p) for p in exclusions]
    for command, polygon in polygons:
        east, north = zip(*list(polygon.exterior.coords)[:-1], strict=True)
        lat, lon = plan.field.to_geodetic(east, north)
        count = float(len(east))
        for la, lo in zip(lat, lon, strict=True):
            items.append(
                MissionItem(
                    len(items), mav.MAV_FRAME_GLOBAL, command, 0, 0, count, 0, 0, 0, e7(la), e7(lo), 0.0
                )
            )
    return items


def fence_file(plan, path: Path, margin_m: float | None = None) -> dict[Path, str]:
    """{path: text} of the plan's fence file (QGC WPL 110 fence items)."""
    return {path: write_wpl(fence_items(plan, margin_m))}


def with_geofence(plan_text: str, plan, margin_m: float | None = None) -> str:
    """A QGC ``.plan`` document's text with its ``geoFence`` section holding the plan's fence."""
    inclusion, exclusions = fence_polygons(plan, margin_m)
    polygons = []
    for inside, polygon in [(True, inclusion), *((False, p) for p in exclusions)]:
        east, north = zip(*list(polygon.exterior.coords)[:-1], strict=True)
        lat, lon = plan.field.to_geodetic(east, north)
        vertices = [[round(float(a), 7), round(float(o), 7)] for a, o in zip(lat, lon, strict=True)]
        polygons.append({"inclusion": inside, "polygon": vertices, "version": 1})
    document = json.loads(plan_text)
    document["geoFence"] = {"version": 2, "circles": [], "polygons": polygons}
    return json.dumps(document, indent=1, allow_nan=False) + "\n"


def add_fence(files: dict[Path, str], plan, margin_m: float | None = None) -> dict[Path, str]:
    """A plan's output ``files`` ({path: text}) with NAME.fence beside NAME.plan and the fence in the
    ``.plan``'s geoFence section."""
    out = dict(files)
    for path, text in files.items():
        if path.suffix == ".plan":
            out[path] = with_geofence(text, plan, margin_m)
            out.update(fence_file(plan, path.with_suffix(".fence"), margin_m))
    return out

"""Geofence geometry: the zones a FENCE upload describes, and what a position breaches.

Pure (no clock, no I/O). Fence items are MISSION_ITEM_INT items of mission type FENCE, read as
ArduPilot's polygon fence loader reads them: ``NAV_FENCE_POLYGON_VERTEX_INCLUSION`` / ``_EXCLUSION``
(param1 the polygon's vertex count; its vertices are consecutive items), ``NAV_FENCE_CIRCLE_INCLUSION``
/ ``_EXCLUSION`` (param1 the radius, m) and ``NAV_FENCE_RETURN_POINT``; x, y are latitude and
longitude in degrees * 1e7. As in ArduPilot the aircraft must be inside every inclusion zone and
outside every exclusion zone. Altitude limits (FENCE_ALT_MAX / _MIN, m above home) and the circle
around home (FENCE_RADIUS, m) come from parameters, selected by the FENCE_TYPE bits.

Breaches are checked in the home NED frame (:func:`place`), metres north and east of home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely.geometry import LinearRing

from mavwire.dialect import mav

POLY_INCLUSION = mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
POLY_EXCLUSION = mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CIRCLE_INCLUSION = mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
CIRCLE_EXCLUSION = mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
RETURN_POINT = mav.MAV_CMD_NAV_FENCE_RETURN_POINT
FENCE_COMMANDS = frozenset({POLY_INCLUSION, POLY_EXCLUSION, CIRCLE_INCLUSION, CIRCLE_EXCLUSION, RETURN_POINT})

#: FENCE_TYPE bits (ArduPilot's AC_Fence): which checks run
TYPE_ALT_MAX = 1
TYPE_CIRCLE = 2  # the FENCE_RADIUS circle around home
TYPE_POLYGON = 4  # every uploaded zone: polygons and circles
TYPE_ALT_MIN = 8

#: ArduPilot's limit on one polygon's vertices is the fence storage; a ground station fence of a
#: field has tens. Far more would make the per-step containment test cost real time
MAX_VERTICES = 500
MIN_VERTICES = 3
ACCEPTED = mav.MAV_MISSION_ACCEPTED


@dataclass(frozen=True, slots=True)
class Zones:
    """A fence upload's zones. Polygons as (lat, lon) degree tuples, circles as (lat, lon, radius m)."""

    inclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    exclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    inclusion_circles: tuple[tuple[float, float, float], ...] = ()
    exclusion_circles: tuple[tuple[float, float, float], ...] = ()
    return_point: tuple[float, float] | None = None

    @property
    def has_boundary(self) -> bool:
        """True when there is a zone to stay in or out of (a return point alone is no fence)."""
        return bool(
            self.inclusion_polygons
            or self.exclusion_polygons
            or self.inclusion_circles
            or self.exclusion_circles
        )


def check_fence_item(item) -> tuple[int, str]:
    """One fence item on its own: (MAV_MISSION_RESULT, reason naming the item; '' if accepted)."""
    where = f"fence item {item.seq}"
    if item.command not in FENCE_COMMANDS:
        return mav.MAV_MISSION_UNSUPPORTED, f"{where}: command {item.command} is not a fence command"
    lat, lon = item.x * 1e-7, item.y * 1e-7
    if not -90.0 <= lat <= 90.0:
        return mav.MAV_MISSION_INVALID_PARAM5_X, f"{where}: latitude {lat:g} outside [-90, 90]"
    if not -180.0 <= lon <= 180.0:
        return mav.MAV_MISSION_INVALID_PARAM6_Y, f"{where}: longitude {lon:g} outside [-180, 180]"
    if item.command in (POLY_INCLUSION, POLY_EXCLUSION):
        count = item.param1
        if not math.isfinite(count) or count != round(count) or not MIN_VERTICES <= count <= MAX_VERTICES:
            return (
                mav.MAV_MISSION_INVALID_PARAM1,
                f"{where}: polygon vertex count {count:g} (a polygon has {MIN_VERTICES}-{MAX_VERTICES})",
            )
    if item.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION):
        if not (math.isfinite(item.param1) and item.param1 > 0.0):
            return mav.MAV_MISSION_INVALID_PARAM1, f"{where}: circle radius {item.param1:g} m is not positive"
    return ACCEPTED, ""


def parse_fence(items) -> tuple[int, str, Zones | None]:
    """A complete fence upload: (MAV_MISSION_RESULT, reason, the zones or None when refused).

    Each polygon's vertices must be consecutive, as many as each says (param1), and form a simple
    ring (no edge crossing another: a self-intersecting polygon has no inside)."""
    polys = {POLY_INCLUSION: [], POLY_EXCLUSION: []}
    circles = {CIRCLE_INCLUSION: [], CIRCLE_EXCLUSION: []}
    return_point = None
    index = 0
    while index < len(items):
        item = items[index]
        if item.seq != index:
            return (
                mav.MAV_MISSION_INVALID_SEQUENCE,
                f"fence item at position {index} has seq {item.seq}",
                None,
            )
        result, reason = check_fence_item(item)
        if result != ACCEPTED:
            return result, reason, None
        if item.command in polys:
            count = int(item.param1)
            vertices = items[index : index + count]
            for vertex in vertices:
                if vertex.command != item.command or vertex.param1 != item.param1:
                    return (
                        mav.MAV_MISSION_INVALID_PARAM1,
                        f"fence item {vertex.seq}: polygon from item {item.seq} has {count} vertices, "
                        f"item {vertex.seq} is not one of them",
                        None,
                    )
                result, reason = check_fence_item(vertex)
                if result != ACCEPTED:
                    return result, reason, None
            if len(vertices) < count:
                return (
                    mav.MAV_MISSION_INVALID_PARAM1,
                    f"fence item {item.seq}: polygon of {count} vertices, only {len(vertices)} uploaded",
                    None,
                )
            ring = tuple((v.x * 1e-7, v.y * 1e-7) for v in vertices)
            if len(set(ring)) < MIN_VERTICES or not LinearRing([(lon, lat) for lat, lon in ring]).is_simple:
                return (
                    mav.MAV_MISSION_INVALID,
                    f"fence item {item.seq}: polygon of items {item.seq}-{item.seq + count - 1} "
                    "intersects itself",
                    None,
                )
            polys[item.command].append(ring)
            index += count
            continue
        if item.command in circles:
            circles[item.command].append((item.x * 1e-7, item.y * 1e-7, float(item.param1)))
        else:
            return_point = (item.x * 1e-7, item.y * 1e-7)
        index += 1
    zones = Zones(
        tuple(polys[POLY_INCLUSION]),
        tuple(polys[POLY_EXCLUSION]),
        tuple(circles[CIRCLE_INCLUSION]),
        tuple(circles[CIRCLE_EXCLUSION]),
        return_point,
    )
    return ACCEPTED, "", zones


# -- the zones in the home frame ---------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Placed:
    """The zones in the home NED frame: polygons as (north, east) m, circles as (north, east, radius m)."""

    inclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    exclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    inclusion_circles: tuple[tuple[float, float, float], ...] = ()
    exclusion_circles: tuple[tuple[float, float, float], ...] = ()
    return_point: tuple[float, float] | None = None


def place(zones: Zones, frame) -> Placed:
    """``zones`` in the home frame (a :class:`autopilot.geo.LocalFrame`)."""

    def ne(lat: float, lon: float) -> tuple[float, float]:
        n, e, _ = frame.to_ned(lat, lon, frame.alt_m)
        return n, e

    return Placed(
        tuple(tuple(ne(*v) for v in poly) for poly in zones.inclusion_polygons),
        tuple(tuple(ne(*v) for v in poly) for poly in zones.exclusion_polygons),
        tuple((*ne(lat, lon), r) for lat, lon, r in zones.inclusion_circles),
        tuple((*ne(lat, lon), r) for lat, lon, r in zones.exclusion_circles),
        None if zones.return_point is None else ne(*zones.return_point),
    )


def inside_polygon(point: tuple[float, float], polygon) -> bool:
    """True when ``point`` is inside ``polygon`` (even-odd rule, a crossing count along +east)."""
    n, e = point
    inside = False
    count = len(polygon)
    for i in range(count):
        n1, e1 = polygon[i]
        n2, e2 = polygon[(i + 1) % count]
        if (n1 > n) != (n2 > n):
            crossing_e = e1 + (n - n1) * (e2 - e1) / (n2 - n1)
            if e < crossing_e:
                inside = not inside
    return inside


@dataclass(frozen=True, slots=True)
class Limits:
    """Which checks run (``types``: FENCE_TYPE bits) and the parameter limits (m above home, m)."""

    types: int
    alt_max_m: float
    alt_min_m: float
    radius_m: float

    @classmethod
    def from_params(cls, params) -> Limits:
        return cls(
            int(params["FENCE_TYPE"]),
            params["FENCE_ALT_MAX"],
            params["FENCE_ALT_MIN"],
            params["FENCE_RADIUS"],
        )

    def any_check(self, placed: Placed | None) -> bool:
        """True when some check runs: a limit selected, or uploaded zones with the polygon bit."""
        zones = placed is not None and bool(
            placed.inclusion_polygons
            or placed.exclusion_polygons
            or placed.inclusion_circles
            or placed.exclusion_circles
        )
        return bool(self.types & (TYPE_ALT_MAX | TYPE_ALT_MIN | TYPE_CIRCLE)) or (
            zones and bool(self.types & TYPE_POLYGON)
        )


def breaches(placed: Placed | None, limits: Limits, north_m: float, east_m: float, alt_m: float) -> int:
    """FENCE_TYPE bits of every check the aircraft at (north, east, altitude above home) breaches."""
    out = 0
    if limits.types & TYPE_ALT_MAX and alt_m > limits.alt_max_m:
        out |= TYPE_ALT_MAX
    if limits.types & TYPE_ALT_MIN and alt_m < limits.alt_min_m:
        out |= TYPE_ALT_MIN
    if limits.types & TYPE_CIRCLE and math.hypot(north_m, east_m) > limits.radius_m:
        out |= TYPE_CIRCLE
    if limits.types & TYPE_POLYGON and placed is not None:
        point = (north_m, east_m)
        outside = (
            any(not inside_polygon(point, poly) for poly in placed.inclusion_polygons)
            or any(inside_polygon(point, poly) for poly in placed.exclusion_polygons)
            or any(math.hypot(north_m - n, east_m - e) > r for n, e, r in placed.inclusion_circles)
            or any(math.hypot(north_m - n, east_m - e) < r for n, e, r in placed.exclusion_circles)
        )
        if outside:
            out |= TYPE_POLYGON
    return out


def breach_type(bits: int) -> int:
    """The FENCE_BREACH value FENCE_STATUS reports for breached FENCE_TYPE ``bits`` (boundary first,
    then the floor, then the ceiling, as ArduPilot orders them)."""
    if bits & (TYPE_CIRCLE | TYPE_POLYGON):
        return mav.FENCE_BREACH_BOUNDARY
    if bits & TYPE_ALT_MIN:
        return mav.FENCE_BREACH_MINALT
    if bits & TYPE_ALT_MAX:
        return mav.FENCE_BREACH_MAXALT
    return mav.FENCE_BREACH_NONE


def describe(bits: int) -> str:
    """Breached FENCE_TYPE ``bits`` in words, for a status text."""
    names = [
        name
        for bit, name in (
            (TYPE_POLYGON, "boundary"),
            (TYPE_CIRCLE, "home circle"),
            (TYPE_ALT_MIN, "minimum altitude"),
            (TYPE_ALT_MAX, "maximum altitude"),
        )
        if bits & bit
    ]
    return ", ".join(names)

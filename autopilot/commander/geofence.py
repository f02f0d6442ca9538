"""Geofence: the FENCE plan (inclusion/exclusion polygons and circles) plus ArduPilot's altitude
and home-circle limits, checked against the estimated position.

FENCE_TYPE bits (ArduPilot): 1 maximum altitude (FENCE_ALT_MAX above home), 2 circle of
FENCE_RADIUS around home, 4 the uploaded polygons and circles, 8 minimum altitude. A breach is
reported FENCE_MARGIN before the boundary, as ArduPilot does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from sitl.geo import GeoOrigin, geodetic_to_ned

POLY_INCL, POLY_EXCL, CIRCLE_INCL, CIRCLE_EXCL, RETURN_POINT = 5001, 5002, 5003, 5004, 5000

# FENCE_STATUS.breach_type (FENCE_BREACH enum): 1 min alt, 2 max alt, 3 boundary
BREACH_NONE, BREACH_MINALT, BREACH_MAXALT, BREACH_BOUNDARY = 0, 1, 2, 3


@dataclass(frozen=True)
class FenceShapes:
    incl_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    excl_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    incl_circles: tuple[tuple[float, float, float], ...] = ()     # (n, e, radius)
    excl_circles: tuple[tuple[float, float, float], ...] = ()
    return_point: tuple[float, float] | None = None
    warnings: tuple[str, ...] = field(default=())


def build_fence(items, origin: GeoOrigin) -> FenceShapes:
    """FENCE plan items -> shapes in local NE metres. Polygon vertices come as runs of
    `param1` consecutive items of the same command (MAVLink mission protocol for fences)."""
    incl, excl, cin, cex, warn = [], [], [], [], []
    ret = None
    i = 0
    items = list(items)
    while i < len(items):
        it = items[i]
        n, e, _ = geodetic_to_ned(origin, it.x / 1e7, it.y / 1e7, origin.alt_amsl_m)
        if it.command in (POLY_INCL, POLY_EXCL):
            count = int(it.param1) if it.param1 == it.param1 else 0
            run = items[i:i + count]
            if count < 3 or len(run) < count or any(r.command != it.command for r in run):
                warn.append(f"fence polygon at item {i} has {count} vertices: ignored")
                i += 1
                continue
            poly = tuple(geodetic_to_ned(origin, r.x / 1e7, r.y / 1e7, origin.alt_amsl_m)[:2]
                         for r in run)
            (incl if it.command == POLY_INCL else excl).append(poly)
            i += count
            continue
        if it.command in (CIRCLE_INCL, CIRCLE_EXCL):
            r = float(it.param1)
            if r > 0 and math.isfinite(r):
                (cin if it.command == CIRCLE_INCL else cex).append((n, e, r))
            else:
                warn.append(f"fence circle at item {i} has radius {it.param1}: ignored")
        elif it.command == RETURN_POINT:
            ret = (n, e)
        i += 1
    return FenceShapes(tuple(incl), tuple(excl), tuple(cin), tuple(cex), ret, tuple(warn))


def point_in_polygon(n: float, e: float, poly) -> bool:
    """Even-odd ray casting in the N-E plane."""
    inside = False
    j = len(poly) - 1
    for i in range(len(poly)):
        ni, ei = poly[i]
        nj, ej = poly[j]
        if (ei > e) != (ej > e):
            cross = ni + (e - ei) * (nj - ni) / (ej - ei)
            if n < cross:
                inside = not inside
        j = i
    return inside


def _dist_to_polygon_edge(n: float, e: float, poly) -> float:
    best = math.inf
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        dn, de = b[0] - a[0], b[1] - a[1]
        L2 = dn * dn + de * de
        t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((n - a[0]) * dn + (e - a[1]) * de) / L2))
        best = min(best, math.hypot(n - (a[0] + t * dn), e - (a[1] + t * de)))
    return best


def check(pos_ned, home_ned, shapes: FenceShapes, fence_type: int, alt_max: float,
          alt_min: float, radius: float, margin: float) -> int:
    """The breach (FENCE_BREACH value) at this position, BREACH_NONE when inside."""
    alt = home_ned[2] - pos_ned[2]
    if fence_type & 1 and alt > alt_max - margin:
        return BREACH_MAXALT
    if fence_type & 8 and alt < alt_min + margin:
        return BREACH_MINALT
    n, e = pos_ned[0], pos_ned[1]
    if fence_type & 2 and math.hypot(n - home_ned[0], e - home_ned[1]) > radius - margin:
        return BREACH_BOUNDARY
    if fence_type & 4:
        for poly in shapes.incl_polygons:
            if not point_in_polygon(n, e, poly) or _dist_to_polygon_edge(n, e, poly) < margin:
                return BREACH_BOUNDARY
        for poly in shapes.excl_polygons:
            if point_in_polygon(n, e, poly) or _dist_to_polygon_edge(n, e, poly) < margin:
                return BREACH_BOUNDARY
        for cn, ce, r in shapes.incl_circles:
            if math.hypot(n - cn, e - ce) > r - margin:
                return BREACH_BOUNDARY
        for cn, ce, r in shapes.excl_circles:
            if math.hypot(n - cn, e - ce) < r + margin:
                return BREACH_BOUNDARY
    return BREACH_NONE

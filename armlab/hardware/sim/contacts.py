"""How pieces in a layout meet: what rests on what, which pieces touch side by side, how far apart they are
(world frame, mm).

Pieces are ``objects.SimObject`` values seen by their outlines from above (``outlines``: the footprint, or a
cable's straight pieces one by one) and their vertical extent (bottom … top). Scenery (cables, hands) carries
nothing and rests on nothing.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from armlab.hardware.sim import props
from armlab.hardware.sim.objects import SimObject, top_face
from armlab.hardware.sim.polygons import clip_polygon, convex_hull, inside_depth, polygon_area

REST_MM = 0.5
"""A piece whose bottom is within this of another's top (mm) rests on it, where their outlines overlap."""
CONTACT_AREA_MM2 = 1.0
"""Least overlap (mm²) of a piece with the top it rests on."""
TOUCH_MM = 1.0
"""Pieces side by side this close (mm) or closer touch."""


@lru_cache(maxsize=4096)
def outlines(obj: SimObject) -> tuple[np.ndarray, ...]:
    """Convex outlines (each N×2 world mm, counter-clockwise) whose union is ``obj`` seen from above: the
    footprint, or for a cable each straight piece of cord (cached per object value)."""
    if obj.kind != "cable":
        return (obj.footprint,)
    return tuple(convex_hull(corners[:, :2]) for corners in props.part_corners(obj))


def _point_segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (N×M, mm) from N points to the M segments a[j]–b[j]."""
    d = b - a
    t = np.einsum("nmk,mk->nm", points[:, None, :] - a[None], d) / np.maximum(np.einsum("mk,mk->m", d, d), 1e-12)
    nearest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * d[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2)


def point_gap(poly: np.ndarray, point) -> float:
    """Distance (mm) from a point (x, y) to a convex polygon; 0 inside it."""
    point = np.asarray(point, float).reshape(1, 2)
    if inside_depth(poly, point[0]) >= 0.0:
        return 0.0
    return float(_point_segment_distances(point, poly, np.roll(poly, -1, axis=0)).min())


def polygon_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Distance (mm) between two convex polygons; 0 when they overlap or touch."""
    if polygon_area(clip_polygon(a, b)) > 1e-9:
        return 0.0
    a_next, b_next = np.roll(a, -1, axis=0), np.roll(b, -1, axis=0)
    return float(min(_point_segment_distances(a, b, b_next).min(), _point_segment_distances(b, a, a_next).min()))


def gap(a: SimObject, b: SimObject) -> float:
    """Horizontal distance (mm) between two pieces seen from above; 0 when their outlines overlap."""
    return min(polygon_gap(p, q) for p in outlines(a) for q in outlines(b))


def apart(a: SimObject, b: SimObject, distance: float) -> bool:
    """True when two pieces seen from above are at least ``distance`` mm apart."""
    if np.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius >= distance:
        return True
    return gap(a, b) >= distance


def overlap(a: SimObject, b: SimObject) -> float:
    """Area (mm²) where two pieces' outlines overlap."""
    if np.hypot(a.x - b.x, a.y - b.y) > a.radius + b.radius:
        return 0.0
    return sum(polygon_area(clip_polygon(p, q)) for p in outlines(a) for q in outlines(b))


def vertical_overlap(a: SimObject, b: SimObject) -> float:
    """How far (mm) the height ranges of two pieces overlap (negative: the gap between them)."""
    return min(a.top, b.top) - max(a.bottom, b.bottom)


def contact(upper: SimObject, lower: SimObject) -> np.ndarray:
    """Where ``upper`` rests on ``lower`` (a convex polygon, world mm; empty when it does not)."""
    if upper.scenery or lower.scenery or abs(upper.bottom - lower.top) > REST_MM:
        return np.zeros((0, 2))
    if np.hypot(upper.x - lower.x, upper.y - lower.y) > upper.radius + lower.radius:
        return np.zeros((0, 2))
    area = clip_polygon(upper.footprint, top_face(lower))
    return area if polygon_area(area) > CONTACT_AREA_MM2 else np.zeros((0, 2))


def supporters(obj: SimObject, objects) -> list[SimObject]:
    """The pieces ``obj`` rests on."""
    return [o for o in objects if o.id != obj.id and len(contact(obj, o))]


def riders(base: SimObject, objects) -> list[SimObject]:
    """Every piece resting on ``base``, directly or through others."""
    found, frontier = {}, [base]
    while frontier:
        below = frontier.pop()
        for obj in objects:
            if obj.id != base.id and obj.id not in found and len(contact(obj, below)):
                found[obj.id] = obj
                frontier.append(obj)
    return list(found.values())


def column_below(top: SimObject, objects) -> list[SimObject]:
    """``top`` and the pieces under it down to the board, top first, each time through the piece it rests on
    most widely."""
    column = [top]
    while under := supporters(column[-1], objects):
        column.append(max(under, key=lambda o: polygon_area(contact(column[-1], o))))
    return column


def touching(a: SimObject, b: SimObject) -> bool:
    """True when two pieces touch side by side: heights overlapping, outlines at most ``TOUCH_MM`` apart, and
    neither resting on the other."""
    if a.id == b.id or a.kind == "hand" or b.kind == "hand" or vertical_overlap(a, b) <= REST_MM:
        return False
    if np.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius > TOUCH_MM:
        return False
    return gap(a, b) <= TOUCH_MM

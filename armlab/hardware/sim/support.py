"""What holds an object up in the simulated world: whether it stands on its supports, an arch passing over
what fits in its cut-out, and an arch seating on a semicircle (world frame, mm, rad).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from armlab.hardware.sim.objects import ARCH_CUT_RATIO, SimObject, top_face
from armlab.hardware.sim.polygons import clip_polygon, convex_hull, inside_depth, polygon_centroid
from armlab.kinematics.transforms import wrap_angle

SEAT_MM = 8.0
"""An arch let down over a semicircle up to this far off its centre across the span (mm) seats on it, centred."""
SEAT_YAW = math.radians(10.0)
"""... and turned up to this much (rad) from the semicircle's axis."""


def contact_hull(resting: list[SimObject], supporters: list[SimObject]) -> np.ndarray | None:
    """The convex hull (N×2 world mm) of where the objects ``resting`` touch the tops of ``supporters``; None
    when they touch along less than an area."""
    contacts = [clip_polygon(obj.footprint, top_face(s)) for obj in resting for s in supporters]
    points = np.vstack([c for c in contacts if len(c)] or [np.zeros((0, 2))])
    if len(points) < 3:
        return None
    return convex_hull(points)


def stable(obj: SimObject, supporters: list[SimObject]) -> bool:
    """True when the centre of mass of ``obj`` lies over the convex hull of its contact areas with the tops of
    ``supporters``."""
    hull = contact_hull([obj], supporters)
    return hull is not None and inside_depth(hull, polygon_centroid(obj.footprint)) >= 0.0


def fits_under_arch(arch: SimObject, other: SimObject) -> bool:
    """True when ``other`` lies within the cut-out under ``arch`` (so the arch passes over it)."""
    r = ARCH_CUT_RATIO * arch.dims[0] / 2.0
    c, s = math.cos(arch.yaw), math.sin(arch.yaw)
    local_x = (other.footprint - (arch.x, arch.y)) @ np.array([c, s])
    return bool(np.all(np.abs(local_x) <= r + 1.0)) and other.top - arch.bottom <= r + 1.0


def seated(arch: SimObject, other: SimObject) -> SimObject | None:
    """``arch`` as it comes to rest over the semicircle ``other`` when let down over it up to ``SEAT_MM`` off
    centre across the span and ``SEAT_YAW`` off its axis (its legs slide down the curve): centred across the
    span and turned to the semicircle's axis. None when ``other`` is not such a semicircle."""
    if not (arch.kind == "arch" and other.kind == "semicircle" and arch.upright and other.upright):
        return None
    turn = (other.yaw - arch.yaw + math.pi / 2.0) % math.pi - math.pi / 2.0
    across = np.array([math.cos(other.yaw), math.sin(other.yaw)])
    along = np.array([-across[1], across[0]])
    offset = np.array([arch.x - other.x, arch.y - other.y])
    r = ARCH_CUT_RATIO * arch.dims[0] / 2.0
    if (abs(turn) > SEAT_YAW or abs(float(offset @ across)) > SEAT_MM or abs(float(offset @ along)) > arch.dims[1] / 2.0
            or other.top - arch.bottom > r + 1.0):
        return None
    x, y = np.array([other.x, other.y]) + float(offset @ along) * along
    return replace(arch, x=float(x), y=float(y), yaw=wrap_angle(arch.yaw + turn))

"""Whether a layout of pieces could stand on the board as it is (world frame, mm).

A layout is physically valid when no two pieces interpenetrate; every piece but a hand rests on the board or
on the pieces under it, with the centre of mass of it and everything it carries over where it rests; pieces
(but cables) lie on the board, off the AprilTags (touching a tag's edge is allowed); all keep off the arm's
mount area and out of the arm's solids in the pose of the frame (``arm_shape.arm_solids``, each taken as the
upright prism round it); a cable lies on the board or, off its edge, lower; a hand hovers above whatever is
under it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from armlab.board import DEFAULT_BOARD, MOUNT_X_MM, MOUNT_Y_MM, BoardLayout
from armlab.hardware.sim.contacts import (
    contact,
    outlines,
    overlap,
    polygon_gap,
    riders,
    supporters,
    vertical_overlap,
)
from armlab.hardware.sim.objects import SimObject
from armlab.hardware.sim.polygons import clip_polygon, convex_hull, inside_depth, polygon_area, polygon_centroid
from armlab.hardware.sim.props import box_corners
from armlab.kinematics.arm_shape import arm_solids
from armlab.kinematics.geometry import SLEEP

TOLERANCE_MM = 1e-6
AREA_TOLERANCE_MM2 = 1e-6


def rectangle(x: tuple[float, float], y: tuple[float, float]) -> np.ndarray:
    """The axis-aligned rectangle x0…x1 × y0…y1 (world mm) as a counter-clockwise polygon."""
    return np.array([[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]], float)


def board_outline(board: BoardLayout) -> np.ndarray:
    """The board's extent (world mm) as a counter-clockwise polygon."""
    return rectangle(board.extent_x, board.extent_y)


def tag_square(tag) -> np.ndarray:
    """A tag's printed square, white ring included, seen from above (counter-clockwise polygon, world mm)."""
    centre = np.array([tag.x, tag.y])
    return centre + (tag.corners()[:, :2] - centre) * (tag.printed_mm / tag.size_mm)


def covers(obj: SimObject, polygon: np.ndarray) -> bool:
    """True when ``obj`` seen from above overlaps ``polygon`` (touching its edge does not count)."""
    return any(polygon_area(clip_polygon(p, polygon)) > AREA_TOLERANCE_MM2 for p in outlines(obj))


@dataclass(frozen=True, eq=False)
class Prism:
    """An upright prism: a convex outline (world mm) from ``bottom`` to ``top`` (mm)."""

    outline: np.ndarray
    bottom: float
    top: float

    @property
    def centre(self) -> np.ndarray:
        return self.outline.mean(axis=0)

    @property
    def radius(self) -> float:
        """Of a circle about ``centre`` that holds the outline (mm)."""
        return float(np.linalg.norm(self.outline - self.centre, axis=1).max())


@cache
def arm_prisms(joints: tuple[float, ...] = tuple(SLEEP), gripper_mm: float = 40.0) -> tuple[Prism, ...]:
    """The upright prisms round the arm's solids at ``joints`` (rad) with ``gripper_mm`` between the fingers."""
    prisms = []
    for solid in arm_solids(np.asarray(joints), gripper_mm):
        corners = box_corners(solid.pose, solid.half_extents)
        prisms.append(Prism(convex_hull(corners[:, :2]), float(corners[:, 2].min()), float(corners[:, 2].max())))
    return tuple(prisms)


def clear_of_arm(obj: SimObject, margin: float = 0.0, prisms=None) -> bool:
    """True when ``obj`` keeps off the arm's mount area and at least ``margin`` mm from the arm's ``prisms``
    (default: the sleeping arm's)."""
    if covers(obj, rectangle(MOUNT_X_MM, MOUNT_Y_MM)):
        return False
    for prism in prisms or arm_prisms():
        if obj.bottom >= prism.top + margin or obj.top <= prism.bottom - margin:
            continue
        if math.dist((obj.x, obj.y), prism.centre) > obj.radius + prism.radius + margin:
            continue
        if covers(obj, prism.outline) or min(polygon_gap(p, prism.outline) for p in outlines(obj)) < margin:
            return False
    return True


def on_board(obj: SimObject, board: BoardLayout = DEFAULT_BOARD) -> bool:
    """True when ``obj``'s footprint lies within the board's extent."""
    poly = obj.footprint
    (x_min, x_max), (y_min, y_max) = board.extent_x, board.extent_y
    return bool(poly[:, 0].min() >= x_min - TOLERANCE_MM and poly[:, 0].max() <= x_max + TOLERANCE_MM
                and poly[:, 1].min() >= y_min - TOLERANCE_MM and poly[:, 1].max() <= y_max + TOLERANCE_MM)


def centre_of_mass(objects) -> np.ndarray:
    """Horizontal centre of mass (x, y mm) of pieces, each its footprint's centroid weighted by its volume."""
    weights = np.array([o.volume() for o in objects])
    centres = np.array([polygon_centroid(o.footprint) for o in objects])
    return weights @ centres / weights.sum()


def stands(obj: SimObject, objects) -> bool:
    """True when the centre of mass of ``obj`` and everything it carries lies over where it rests (its
    footprint on the board, or the hull of its contacts with the pieces under it)."""
    carried = [obj, *riders(obj, objects)]
    if abs(obj.bottom) <= TOLERANCE_MM:
        base = obj.footprint
    else:
        areas = [contact(obj, o) for o in supporters(obj, objects)]
        points = np.vstack([a for a in areas if len(a)] or [np.zeros((0, 2))])
        if len(points) < 3:
            return False
        base = convex_hull(points)
    return bool(inside_depth(base, centre_of_mass(carried)) >= 0.0)


def _cable_problems(cable: SimObject, board: BoardLayout) -> list[str]:
    """A cable's points on the board lie on it (z 0), those beyond its edge by more than the cord's diameter
    lower; its pieces that go lower lie off it."""
    inner = board_outline(board)
    path = np.asarray(cable.path, float) + (cable.x, cable.y, 0.0)
    problems = []
    for p in path:
        if inside_depth(inner, p[:2]) < -cable.dims[0] and p[2] >= 0.0:
            problems.append(f"cable {cable.id} floats beyond the board's edge at ({p[0]:.0f}, {p[1]:.0f}) mm")
    for a, b in zip(path[:-1], path[1:], strict=True):
        inside = [inside_depth(inner, p[:2]) > TOLERANCE_MM for p in (a, b)]
        if min(a[2], b[2]) < -TOLERANCE_MM and any(inside):
            problems.append(f"cable {cable.id} goes below the board surface over the board near ({a[0]:.0f}, "
                            f"{a[1]:.0f}) mm")
        if max(a[2], b[2]) > TOLERANCE_MM:
            problems.append(f"cable {cable.id} floats above the board near ({a[0]:.0f}, {a[1]:.0f}) mm")
    return problems


def layout_problems(objects, board: BoardLayout = DEFAULT_BOARD, arm=None) -> list[str]:
    """Everything that makes a layout on ``board`` physically invalid (module docstring), one sentence each;
    empty when it is valid. ``arm``: the arm's prisms (``arm_prisms``; default the sleeping arm's)."""
    objects = list(objects)
    problems = []
    ids = [o.id for o in objects]
    if len(set(ids)) != len(ids):
        problems.append(f"object ids repeat: {sorted(i for i in set(ids) if ids.count(i) > 1)}")
    bodies = [o for o in objects if not o.scenery]
    for obj in objects:
        what = f"{obj.kind} {obj.id} at ({obj.x:.0f}, {obj.y:.0f}, {obj.z:.0f}) mm"
        if obj.kind == "cable":
            problems += _cable_problems(obj, board)
        elif obj.kind != "hand":
            if not on_board(obj, board):
                problems.append(f"{what} is not on the board")
            if abs(obj.bottom) > TOLERANCE_MM and not supporters(obj, bodies):
                problems.append(f"{what} floats: its bottom is at {obj.bottom:.1f} mm with nothing under it")
            elif not stands(obj, bodies):
                problems.append(f"{what} would topple: its centre of mass is not over where it rests")
        if obj.kind != "hand" and any(covers(obj, tag_square(t)) for t in board.tags):
            problems.append(f"{what} lies on an AprilTag")
        if not clear_of_arm(obj, prisms=arm):
            problems.append(f"{what} is in the way of the arm")
    for i, a in enumerate(objects):
        for b in objects[i + 1:]:
            if vertical_overlap(a, b) > TOLERANCE_MM and overlap(a, b) > AREA_TOLERANCE_MM2:
                problems.append(f"{a.kind} {a.id} and {b.kind} {b.id} interpenetrate")
    return problems

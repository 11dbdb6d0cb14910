"""Props: what lies on or reaches over the board without being a block — tools, cables and a hand (mm, rad).

A prop is a ``SimObject`` of a kind in ``PROP_KINDS``; ``parts`` gives the boxes and cylinders it is drawn with,
in the object's own frame (origin at the centre of its bottom face, z up, x along its length), all inside its
bounding box (``objects.SimObject.corners``). How the world treats props: ``armlab.hardware.sim.objects``.

- ``screwdriver`` (dims: length, handle diameter, handle diameter): a handle in the object's colour over the
  back 45 % of its length (−x), a 6 mm steel shaft on the handle's axis for the rest.
- ``tape_measure`` (dims: length, width, height): a square case (width × width) in the object's colour at −x
  and a yellow blade (19 mm wide, 1 mm thick) pulled out along the board to +x, a steel hook at its end.
- ``cable`` (dims: cord diameter; ``path``): a square-section cord in straight pieces from point to point, each
  piece lengthened by half a diameter at both ends so that bends close.
- ``hand`` (dims: length, width, forearm thickness): four fingers, a thumb and the palm (``skin``) at +x, the
  forearm behind them in the object's colour (a sleeve; ``skin`` for a bare arm); its underside at z = 0.

``HandVisit`` is a hand that reaches in from the nearest side or far edge of the board, hovers over a spot and
withdraws: a pose by world time for ``World.script``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.board import BoardLayout
from armlab.hardware.sim.objects import TOOL_KINDS, SimObject, default_dims
from armlab.kinematics.transforms import rot_y, rot_z, transform

PROP_KINDS = (*TOOL_KINDS, "cable", "hand")
HANDLE_SHARE = 0.45
SHAFT_MM = 6.0
BLADE_MM = (19.0, 1.0)
"""Tape-measure blade width and thickness (mm)."""
FINGER_MM = 75.0
PALM_MM = 95.0
"""Finger and palm length along the hand (mm)."""


@dataclass(frozen=True, eq=False)
class Part:
    """A box or a cylinder (axis along its local z) of a prop: ``pose`` is T_object_part at the part's centre,
    ``half_extents`` (mm) half its size along local x, y, z (a cylinder: radius, radius, half its length),
    ``color`` a name of ``objects.COLOR_BGR``."""

    shape: str
    pose: np.ndarray
    half_extents: tuple[float, float, float]
    color: str


def _box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, color: str, yaw: float = 0.0) -> Part:
    centre = ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
    return Part("box", transform(rot_z(yaw), centre), ((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2), color)


def _rod_along_x(x0: float, x1: float, radius: float, z: float, color: str) -> Part:
    """A cylinder from x0 to x1 on the line y = 0, z = ``z``."""
    return Part("cylinder", transform(rot_y(math.pi / 2), ((x0 + x1) / 2, 0.0, z)), (radius, radius, (x1 - x0) / 2),
                color)


def _cord_piece(a: np.ndarray, b: np.ndarray, diameter: float, color: str) -> Part:
    """A square-section piece of cord whose underside runs from ``a`` to ``b`` (object frame)."""
    axis = (b - a) / np.linalg.norm(b - a)
    across = np.cross((0.0, 0.0, 1.0), axis)
    across /= np.linalg.norm(across)
    up = np.cross(axis, across)
    R = np.column_stack([axis, across, up])
    half = diameter / 2
    centre = (a + b) / 2 + up * half
    return Part("box", transform(R, centre), (float(np.linalg.norm(b - a)) / 2 + half, half, half), color)


def parts(obj: SimObject) -> tuple[Part, ...]:
    """The parts ``obj`` (a prop) is drawn with, in its own frame."""
    dx, dy, h = obj.dims
    back, front = -dx / 2, dx / 2
    if obj.kind == "screwdriver":
        handle_end = back + HANDLE_SHARE * dx
        return (_rod_along_x(back, handle_end, dy / 2, h / 2, obj.color),
                _rod_along_x(handle_end, front, SHAFT_MM / 2, h / 2, "steel"))
    if obj.kind == "tape_measure":
        case_end = back + dy
        width, thick = BLADE_MM
        return (_box(back, case_end, -dy / 2, dy / 2, 0.0, h, obj.color),
                _box(case_end, front - 2.0, -width / 2, width / 2, 0.0, thick, "yellow"),
                _box(front - 2.0, front, -width / 2, width / 2, 0.0, 6.0, "steel"))
    if obj.kind == "cable":
        path = np.asarray(obj.path, float)
        return tuple(_cord_piece(a, b, dx, obj.color) for a, b in zip(path[:-1], path[1:], strict=True))
    if obj.kind == "hand":
        return _hand_parts(dx, dy, h, obj.color)
    raise ValueError(f"object {obj.id}: {obj.kind!r} is not a prop; props are {', '.join(PROP_KINDS)}")


_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def box_corners(T: np.ndarray, half_extents) -> np.ndarray:
    """The 8 corners (8×3, mm) of the box of ``half_extents`` centred at the pose ``T`` (4×4)."""
    return (_SIGNS * np.asarray(half_extents, float)) @ T[:3, :3].T + T[:3, 3]


def part_corners(obj: SimObject) -> list[np.ndarray]:
    """The 8 corners (8×3 world mm) of the box round each part of ``obj`` (a prop), in the order of ``parts``."""
    T = obj.pose()
    return [box_corners(T @ part.pose, part.half_extents) for part in parts(obj)]


def _hand_parts(length: float, width: float, thickness: float, sleeve: str) -> tuple[Part, ...]:
    front = length / 2
    knuckles = front - FINGER_MM
    wrist = knuckles - PALM_MM
    palm_y = (-width / 2, width / 2 - 0.22 * width)
    finger_w = (palm_y[1] - palm_y[0]) / 4
    fingers = [_box(knuckles - 5.0, front - (8.0 if k in (0, 3) else 0.0), palm_y[0] + k * finger_w + 1.5,
                    palm_y[0] + (k + 1) * finger_w - 1.5, 0.0, 18.0, "skin") for k in range(4)]
    thumb = _box(wrist + 35.0, knuckles + 25.0, palm_y[1], width / 2, 2.0, 22.0, "skin")
    palm = _box(wrist, knuckles, palm_y[0], palm_y[1], 0.0, 30.0, "skin")
    forearm = _box(-length / 2, wrist + 5.0, -0.4 * width, 0.4 * width, 0.0, thickness, sleeve)
    return (*fingers, thumb, palm, forearm)


def screwdriver(object_id: int, x: float, y: float, yaw: float, color: str = "red") -> SimObject:
    """A screwdriver lying on the board, its middle at (x, y) mm, the shaft toward ``yaw`` (rad)."""
    return SimObject(object_id, "screwdriver", color, "large", x, y, 0.0, yaw, default_dims("screwdriver"))


def tape_measure(object_id: int, x: float, y: float, yaw: float, color: str = "black") -> SimObject:
    """A tape measure lying on the board, its box centred at (x, y) mm, the blade pulled out toward ``yaw``."""
    return SimObject(object_id, "tape_measure", color, "large", x, y, 0.0, yaw, default_dims("tape_measure"))


def cable(object_id: int, points, color: str = "black", diameter: float | None = None) -> SimObject:
    """A cord whose underside runs through world ``points`` (N×3 mm; z 0 on the board), placed at the middle of
    their bounding box."""
    points = np.asarray(points, float)
    centre = (points[:, :2].min(axis=0) + points[:, :2].max(axis=0)) / 2
    path = tuple((float(p[0] - centre[0]), float(p[1] - centre[1]), float(p[2])) for p in points)
    d = diameter or default_dims("cable")[0]
    return SimObject(object_id, "cable", color, "large", float(centre[0]), float(centre[1]), 0.0, 0.0, (d, d, d),
                     path=path)


def hand(object_id: int, tip, heading: float, height: float, sleeve: str = "gray") -> SimObject:
    """A hand whose fingertips are at ``tip`` (x, y mm), pointing along ``heading`` (rad), its underside
    ``height`` mm above the board."""
    length = default_dims("hand")[0]
    x = tip[0] - math.cos(heading) * length / 2
    y = tip[1] - math.sin(heading) * length / 2
    return SimObject(object_id, "hand", sleeve, "large", float(x), float(y), float(height), float(heading),
                     default_dims("hand"))


HAND_OFF_BOARD_MM = 20.0
"""A reaching hand's fingertips start and end this far beyond the board's edge (mm)."""


def entry_point(board: BoardLayout, target) -> tuple[float, float]:
    """Where a hand comes from to reach ``target`` (x, y mm): just beyond the nearest of the board's left, right
    and far edges (the arm stands at the near one)."""
    x, y = target
    (x_min, x_max), y_max = board.extent_x, board.extent_y[1]
    options = [(x - x_min, (x_min - HAND_OFF_BOARD_MM, y)),
               (x_max - x, (x_max + HAND_OFF_BOARD_MM, y)),
               (y_max - y, (x, y_max + HAND_OFF_BOARD_MM))]
    return min(options)[1]


@dataclass(frozen=True)
class HandVisit:
    """A hand that reaches from ``entry`` until its fingertips are over ``target`` (x, y mm), ``height`` mm above
    the board, in ``reach_s`` from world time ``start`` (s), stays ``stay_s`` and withdraws in ``withdraw_s``.
    Called with the world time, it gives the hand (None before and after the visit)."""

    object_id: int
    entry: tuple[float, float]
    target: tuple[float, float]
    height: float
    start: float
    reach_s: float = 1.5
    stay_s: float = 2.0
    withdraw_s: float = 1.5
    sleeve: str = "gray"

    @property
    def arrival(self) -> float:
        """When the fingertips are over the target (world s)."""
        return self.start + self.reach_s

    @property
    def end(self) -> float:
        """When the hand is gone (world s)."""
        return self.arrival + self.stay_s + self.withdraw_s

    def __call__(self, now: float) -> SimObject | None:
        if not self.start <= now <= self.end:
            return None
        share = min((now - self.start) / self.reach_s, 1.0, (self.end - now) / self.withdraw_s)
        share = share * share * (3.0 - 2.0 * share)
        entry, target = np.asarray(self.entry, float), np.asarray(self.target, float)
        heading = math.atan2(target[1] - entry[1], target[0] - entry[0])
        return hand(self.object_id, entry + share * (target - entry), heading, self.height, self.sleeve)


def hand_visit(object_id: int, board: BoardLayout, target, height: float, start: float, **timing) -> HandVisit:
    """A ``HandVisit`` to ``target`` from the nearest edge of ``board`` (``timing``: reach_s, stay_s, withdraw_s,
    sleeve)."""
    return HandVisit(object_id, entry_point(board, target), (float(target[0]), float(target[1])), float(height),
                     float(start), **timing)

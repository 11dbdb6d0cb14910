"""The objects of the simulated world: what they are (kinds, sizes, colours, default dims) and their shape seen
from above (world frame, mm, rad).

A ``SimObject`` is placed by the pose ``T_world_object = Trans(x, y, z) · Rz(yaw) · Rx(tilt)``; its own frame
has its origin at the centre of its bottom face and its body between local z = 0 and z = dims[2]. Shapes in
that frame (``dims`` = (dx, dy, h)):

- ``cube``, ``pedestal``: the box |x| ≤ dx/2, |y| ≤ dy/2, 0 ≤ z ≤ h.
- ``cylinder``: vertical cylinder of diameter dx (= dy) and height h.
- ``triangle``: prism of height h on the triangle (−dx/2, −dy/3), (dx/2, −dy/3), (0, 2·dy/3) (centroid at 0).
- ``arch``: the box minus a half-cylinder of radius ``ARCH_CUT_RATIO``·dx/2 about the local y axis at z = 0
  (profile in x-z, extruded along y).
- ``semicircle``: half-cylinder flat side down, radius h = dx/2, axis along local y (profile in x-z).
- ``bar``: a long box like ``cube`` (e.g. 75 × 25 × 25 mm lying, or 25 × 25 × 75 standing), a wooden piece.
- Props (``armlab.hardware.sim.props`` gives the parts they are drawn with): ``screwdriver`` and ``tape_measure``
  (``TOOL_KINDS``), bounded by their box; ``cable``, a cord of diameter dx along ``path`` (points in the object
  frame, its bottom at each point's z), bounded by the box round that path; ``hand``, a hand and forearm
  reaching along local +x, its underside at the object's z.

``tilt`` is 0 for every object standing on its base. A toppled object lies on its side with tilt = π/2: its
old top then faces the world direction (sin yaw, −cos yaw), horizontally, and its body spans world
z − dy/2 … z + dy/2. ``pedestal`` is a grey box that carries an elevated AprilTag on its top face; it is drawn,
supports things and is collided with, but never grasped nor pushed. Tools are treated like pedestals
(``FIXED_KINDS``): what is let down on one rests on its box, a finger entering one is a collision, and it stays
put. Cables and hands are scenery (``SCENERY_KINDS``): drawn and seen, but no part of the physics — nothing
rests on them, they are never grasped, pushed or collided with (a block set on a cable rests on the board, the
cord squashed under it). Colours: the six block colours, ``gray`` and the other colours real scenes hold
(``cyan``, ``black``, ``pink``, ``white``) for any piece, ``skin`` and ``steel`` for props; a cube of a colour
outside ``COLORS`` is not one of the six-colour blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.hardware.sim.polygons import bounding_rectangle, clip_polygon, polygon_area
from armlab.kinematics.transforms import rot_x, rot_z, transform

COLORS = ("red", "orange", "yellow", "green", "blue", "purple")
"""Block colours in rainbow order."""
COLOR_BGR = {
    "red": (32, 23, 108),
    "orange": (35, 74, 151),
    "yellow": (21, 183, 233),
    "green": (57, 85, 30),
    "blue": (102, 53, 13),
    "purple": (91, 59, 70),
    "gray": (150, 150, 150),
    "cyan": (245, 215, 50),
    "black": (28, 28, 30),
    "pink": (150, 105, 235),
    "white": (225, 228, 228),
    "skin": (120, 150, 205),
    "steel": (175, 172, 168),
}
"""Albedos (BGR): the real blocks' top faces as the lab's cameras see them (the median over labelled real
frames, white-balanced to a grey board of 120), divided by the renderer's light on a top face (0.91); ``gray`` is
the pedestals'; ``cyan`` the light-blue pieces of real frames measured the same way, ``black``, ``pink`` and
``white`` plausible painted wood, ``skin`` and ``steel`` for hands and tool shafts."""
TOOL_KINDS = ("screwdriver", "tape_measure")
SCENERY_KINDS = ("cable", "hand")
"""Drawn and seen, but no part of the physics (module docstring)."""
FIXED_KINDS = ("pedestal", *TOOL_KINDS)
"""Never grasped nor pushed; collided with and resting things on their box."""
KINDS = ("cube", "cylinder", "triangle", "arch", "semicircle", "pedestal", "bar", *TOOL_KINDS, *SCENERY_KINDS)
SIZES = tuple(CUBE_EDGE_MM)
"""Size classes: a piece's dimensions scale with its class's cube edge (``block_sizes.CUBE_EDGE_MM``)."""
LARGE_ARCH_WIDTH_MM = 64.0
"""Width of a large arch (mm); a small one is as much narrower as its cube edge."""
ARCH_CUT_RATIO = 44.0 / LARGE_ARCH_WIDTH_MM
"""Diameter of an arch's cut-out as a fraction of its width (it takes a semicircle of the same size class)."""
WOOD_DENSITY = 0.7e-3
"""Block density (g/mm³), for the payload the arm carries."""


def default_dims(kind: str, size: str = "large") -> tuple[float, float, float]:
    """Default (dx, dy, h) in mm of an object of ``kind`` and ``size``.

    A cylinder's top is a small cube's face and it is twice as tall, so from above it looks like a small cube.
    An arch with a semicircle in its cut-out forms a dx × h rectangle in its x-z profile. A bar is two large or
    three small cube edges long. A tape measure's box holds its case and 100 mm of blade; a cable's dims are its
    cord's diameter.
    """
    edge = CUBE_EDGE_MM[size]
    if kind == "cube":
        return (edge, edge, edge)
    if kind == "cylinder":
        return (edge, edge, 2.0 * edge)
    if kind == "triangle":
        return (edge, edge * math.sqrt(3.0) / 2.0, edge)
    if kind == "arch":
        return (edge * LARGE_ARCH_WIDTH_MM / CUBE_EDGE_MM["large"], edge, edge)
    if kind == "semicircle":
        diameter = edge * LARGE_ARCH_WIDTH_MM / CUBE_EDGE_MM["large"] * ARCH_CUT_RATIO
        return (diameter, edge, diameter / 2.0)
    if kind == "pedestal":
        return (80.0, 80.0, 100.0)
    if kind == "bar":
        return (2.0 * edge, edge, edge) if size == "large" else (3.0 * edge, edge, edge)
    if kind == "screwdriver":
        return (200.0, 28.0, 28.0)
    if kind == "tape_measure":
        return (170.0, 70.0, 35.0)
    if kind == "cable":
        return (6.0, 6.0, 6.0)
    if kind == "hand":
        return (420.0, 95.0, 60.0)
    raise ValueError(f"unknown object kind {kind!r}; expected one of {KINDS}")


@dataclass(frozen=True)
class SimObject:
    """One object on the board (module docstring gives the shapes): pose in world mm and rad, dims in mm;
    ``path`` only for a cable (points in the object frame, mm)."""

    id: int
    kind: str
    color: str
    size: str
    x: float
    y: float
    z: float
    yaw: float
    dims: tuple[float, float, float]
    tilt: float = 0.0
    path: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"object {self.id}: unknown kind {self.kind!r}; expected one of {KINDS}")
        if self.color not in COLOR_BGR:
            raise ValueError(f"object {self.id}: unknown colour {self.color!r}; expected one of {tuple(COLOR_BGR)}")
        if self.size not in SIZES:
            raise ValueError(f"object {self.id}: unknown size {self.size!r}; expected one of {SIZES}")
        if (self.kind == "cable" and len(self.path) < 2) or (self.kind != "cable" and self.path):
            raise ValueError(f"object {self.id}: a cable needs a path of at least two points, other kinds none")

    def pose(self) -> np.ndarray:
        """``T_world_object`` (4×4): Trans(x, y, z) · Rz(yaw) · Rx(tilt)."""
        return transform(rot_z(self.yaw) @ rot_x(self.tilt), (self.x, self.y, self.z))

    @property
    def upright(self) -> bool:
        return abs(self.tilt) < 1e-9

    @property
    def fixed(self) -> bool:
        """A pedestal, a tool or scenery stays put: it is never grasped nor pushed."""
        return self.kind in FIXED_KINDS or self.scenery

    @property
    def scenery(self) -> bool:
        """A cable or a hand: seen, but no part of the physics."""
        return self.kind in SCENERY_KINDS

    @cached_property
    def corners(self) -> np.ndarray:
        """The 8 corners of the object's bounding box in world coordinates (8×3, mm)."""
        dx, dy, h = self.dims
        if self.kind == "cable":
            path = np.asarray(self.path, float)
            lo, hi = path.min(axis=0) - (dx / 2, dx / 2, 0.0), path.max(axis=0) + (dx / 2, dx / 2, dx)
            local = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            return (self.pose() @ local.T).T[:, :3]
        local = np.array([[sx * dx / 2, sy * dy / 2, z, 1.0] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, h)])
        if self.kind == "triangle":
            local[:, 1] += dy / 6.0
        return (self.pose() @ local.T).T[:, :3]

    @cached_property
    def bottom(self) -> float:
        """Lowest world z of the object (mm)."""
        return float(self.corners[:, 2].min())

    @cached_property
    def top(self) -> float:
        """Highest world z of the object (mm)."""
        return float(self.corners[:, 2].max())

    @cached_property
    def footprint(self) -> np.ndarray:
        """The object's outline seen from above, a convex polygon (N×2 world mm, counter-clockwise); for a cable,
        the rectangle round its path."""
        dx, dy, _ = self.dims
        if self.upright and self.kind != "cable":
            if self.kind == "cylinder":
                a = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
                local = np.column_stack([dx / 2 * np.cos(a), dy / 2 * np.sin(a)])
            elif self.kind == "triangle":
                local = np.array([[-dx / 2, -dy / 3], [dx / 2, -dy / 3], [0.0, 2 * dy / 3]])
            else:
                local = np.array([[-dx / 2, -dy / 2], [dx / 2, -dy / 2], [dx / 2, dy / 2], [-dx / 2, dy / 2]])
            c, s = math.cos(self.yaw), math.sin(self.yaw)
            return local @ np.array([[c, s], [-s, c]]) + (self.x, self.y)
        return bounding_rectangle(self.corners[:, :2], self.yaw)

    @cached_property
    def radius(self) -> float:
        """Radius (mm) of a circle about (x, y) that holds the footprint."""
        return float(np.max(np.linalg.norm(self.footprint - (self.x, self.y), axis=1)))

    def volume(self) -> float:
        """Volume (mm³)."""
        dx, dy, h = self.dims
        if self.kind == "cylinder":
            return math.pi * dx * dy / 4.0 * h
        if self.kind == "triangle":
            return dx * dy / 2.0 * h
        if self.kind == "arch":
            r = ARCH_CUT_RATIO * dx / 2.0
            return dx * dy * h - math.pi * r * r / 2.0 * dy
        if self.kind == "semicircle":
            return math.pi * (dx / 2.0) ** 2 / 2.0 * dy
        return dx * dy * h

    def mass(self) -> float:
        """Mass (g)."""
        return self.volume() * WOOD_DENSITY


def overlap_area(a: SimObject, b: SimObject) -> float:
    """Area (mm²) where the footprints of two objects overlap."""
    if np.hypot(a.x - b.x, a.y - b.y) > a.radius + b.radius + 2 * max(a.dims + b.dims):
        return 0.0
    return polygon_area(clip_polygon(a.footprint, b.footprint))


def top_face(obj: SimObject) -> np.ndarray:
    """Where something set on ``obj`` touches it (a convex polygon, world mm).

    A flat top is the footprint; a semicircle's round top only carries along a 4 mm strip over its ridge.
    """
    if obj.kind == "semicircle" and obj.upright:
        return replace(obj, dims=(4.0, obj.dims[1], obj.dims[2]), kind="cube").footprint
    return obj.footprint


"""The simulated workcell's world: board, AprilTags, blocks and their simple physics (world frame, mm, rad).

World frame as in docs/architecture.md: origin on the board surface at the waist axis, +x right, +y forward, +z up.

**Objects.** A ``SimObject`` is placed by the pose ``T_world_object = Trans(x, y, z) · Rz(yaw) · Rx(tilt)``; its
own frame has its origin at the centre of its bottom face and its body between local z = 0 and z = dims[2].
Shapes in that frame (``dims`` = (dx, dy, h)):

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

**Time.** ``World.script`` moves scenery by a function of world time (a hand reaching in and withdrawing) and
``World.add_at`` puts an object into the world at a given time; both happen at the first ``step`` from then on.

**Physics** (``World.step``, fed with the servos' encoder angles) is just enough for pick and place:

- The tip pose is FK of the *true* joints (``ArmImperfections``). The fingers close along the tip's y axis.
- When the tip is at least ``GRIP_DEPTH_MM`` below an object's top, the line through it along the finger axis
  crosses the object and the object fits between the open fingers (the pads clear of it), the object is
  between the fingers: the gripper servo gets a stall limit at the object's width across the finger
  axis (``set_stall_limit(angle_from_opening(width))``), closing fingers centre it, and once the opening is
  down to the width it is grasped. It and whatever rests on it then move rigidly with the tip (upright, turning
  with the finger axis); pressed onto a support it slips up between the fingers rather than sinking in.
- Opening past the width releases it (stall limit None, set again while the tip stays between its faces): it
  drops onto the board or the highest top below its footprint, keeping x, y and yaw. If its centre of mass is
  outside the hull of its contact areas it topples over that edge and lies on its side beside the support.
  A semicircle's round top only carries along its ridge; an arch passes over what fits in its cut-out, and an
  arch let down over a semicircle it is nearly aligned with slides down the curve onto it, centred (``SEAT_MM``,
  ``SEAT_YAW``).
- A finger or the palm entering an object it is not holding is a collision (one event per contact): the object,
  with what rests on it, is pushed horizontally the shortest way out; anything left unsupported falls.

Simplified away: the arm's links other than the gripper touch nothing; a carried object passes sideways through
others; footprints are convex (a triangle's, a cylinder's as a 24-gon; an arch's is its box) and heights are
bounding heights; objects do not slide, bounce or roll once at rest.
"""

from __future__ import annotations

import bisect
import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from armlab.board import DEFAULT_BOARD, MOUNT_X_MM, MOUNT_Y_MM, TagSpec, in_mount_area
from armlab.kinematics.fk import fk_pox, joint_frames
from armlab.kinematics.geometry import RX200, ArmGeometry
from armlab.kinematics.gripper import angle_from_opening, opening_from_angle
from armlab.kinematics.transforms import rot_x, rot_z, transform, wrap_angle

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
LARGE_MM = 38.0
SMALL_MM = 25.0
TOOL_KINDS = ("screwdriver", "tape_measure")
SCENERY_KINDS = ("cable", "hand")
"""Drawn and seen, but no part of the physics (module docstring)."""
FIXED_KINDS = ("pedestal", *TOOL_KINDS)
"""Never grasped nor pushed; collided with and resting things on their box."""
KINDS = ("cube", "cylinder", "triangle", "arch", "semicircle", "pedestal", "bar", *TOOL_KINDS, *SCENERY_KINDS)
SIZES = ("large", "small")
ARCH_CUT_RATIO = 44.0 / 64.0
"""Diameter of an arch's cut-out as a fraction of its width (it takes a semicircle of the same size class)."""
SEAT_MM = 8.0
"""An arch let down over a semicircle up to this far off its centre across the span (mm) seats on it, centred."""
SEAT_YAW = math.radians(10.0)
"""... and turned up to this much (rad) from the semicircle's axis."""
WOOD_DENSITY = 0.7e-3
"""Block density (g/mm³), for the payload the arm carries."""


def default_dims(kind: str, size: str = "large") -> tuple[float, float, float]:
    """Default (dx, dy, h) in mm of an object of ``kind`` and ``size``.

    A cylinder's top is a small cube's face and it is twice as tall, so from above it looks like a small cube.
    An arch with a semicircle in its cut-out forms a dx × h rectangle in its x-z profile. A bar is two large or
    three small cube edges long. A tape measure's box holds its case and 100 mm of blade; a cable's dims are its
    cord's diameter.
    """
    edge = LARGE_MM if size == "large" else SMALL_MM
    if kind == "cube":
        return (edge, edge, edge)
    if kind == "cylinder":
        return (SMALL_MM, SMALL_MM, 2.0 * SMALL_MM) if size == "small" else (edge, edge, 2.0 * edge)
    if kind == "triangle":
        return (edge, edge * math.sqrt(3.0) / 2.0, edge)
    if kind == "arch":
        return (edge * 64.0 / 38.0, edge, edge)
    if kind == "semicircle":
        diameter = edge * 64.0 / 38.0 * ARCH_CUT_RATIO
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
        return _bounding_rectangle(self.corners[:, :2], self.yaw)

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


def _bounding_rectangle(points: np.ndarray, yaw: float) -> np.ndarray:
    """The rectangle with edges along yaw and yaw + π/2 that bounds ``points`` (N×2), counter-clockwise."""
    u = np.array([math.cos(yaw), math.sin(yaw)])
    v = np.array([-math.sin(yaw), math.cos(yaw)])
    a, b = points @ u, points @ v
    return np.array(
        [lo * u + hi * v for lo, hi in ((a.min(), b.min()), (a.max(), b.min()), (a.max(), b.max()), (a.min(), b.max()))]
    )


BOARD_TAGS = DEFAULT_BOARD.tags
"""The four board tags (z = 0), as every ArmLab station places them."""

ELEVATED_TAG_SPOTS = {
    5: (-475.0, -100.0, 150.0),
    6: (475.0, 400.0, 150.0),
    7: (-450.0, 425.0, 90.0),
    8: (450.0, -125.0, 60.0),
}
"""Default (x, y, height) mm of the optional elevated tags 5–8; all lie beyond the arm's 400 mm working radius."""
PEDESTAL_ID_BASE = 1000
"""A pedestal carrying tag n has object id PEDESTAL_ID_BASE + n."""


def elevated_tag(tag_id: int, x: float, y: float, height: float) -> tuple[TagSpec, SimObject]:
    """An elevated tag: the tag at ``height`` mm on the top face of a grey pedestal box centred at (x, y)."""
    dx, dy, _ = default_dims("pedestal")
    pedestal = SimObject(PEDESTAL_ID_BASE + tag_id, "pedestal", "gray", "large", x, y, 0.0, 0.0, (dx, dy, height))
    return TagSpec(tag_id, x, y, height), pedestal


def elevated_tags(spots: dict[int, tuple[float, float, float]] | None = None):
    """(tags, pedestals) for ``spots`` {tag id: (x, y, height) mm} (default ``ELEVATED_TAG_SPOTS``)."""
    pairs = [elevated_tag(i, *xyz) for i, xyz in sorted((spots or ELEVATED_TAG_SPOTS).items())]
    return tuple(t for t, _ in pairs), tuple(p for _, p in pairs)


@dataclass(frozen=True)
class BoardSpec:
    """The board (mm): extents, the 50 mm grid, colours (BGR) and the arm's mount area.

    Vertical grid lines lie at x = multiples of ``grid_pitch`` in [grid_x_min, grid_x_max]; horizontal ones are
    offset 25 mm from the origin, y = −175, −125, …, 475. The mount area is the rectangle around the arm's base
    where nothing may be placed.
    """

    x_min: float = -550.0
    x_max: float = 550.0
    y_min: float = -200.0
    y_max: float = 500.0
    grid_pitch: float = 50.0
    grid_x_min: float = -500.0
    grid_x_max: float = 500.0
    grid_y_min: float = -175.0
    grid_y_max: float = 475.0
    line_width_mm: float = 2.0
    line_bgr: tuple[int, int, int] = (45, 45, 45)
    board_bgr: tuple[int, int, int] = (120, 129, 125)
    """The lab's mid-grey board as real stations' cameras see it."""
    mount_x: tuple[float, float] = MOUNT_X_MM
    mount_y: tuple[float, float] = MOUNT_Y_MM
    mount_bgr: tuple[int, int, int] = (40, 40, 40)

    def vertical_lines(self) -> tuple[float, ...]:
        """x (mm) of the grid lines parallel to y."""
        n = round((self.grid_x_max - self.grid_x_min) / self.grid_pitch)
        return tuple(self.grid_x_min + i * self.grid_pitch for i in range(n + 1))

    def horizontal_lines(self) -> tuple[float, ...]:
        """y (mm) of the grid lines parallel to x."""
        n = round((self.grid_y_max - self.grid_y_min) / self.grid_pitch)
        return tuple(self.grid_y_min + i * self.grid_pitch for i in range(n + 1))

    def in_mount_area(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True when (x, y) mm lies within ``margin`` mm of the mount area."""
        return in_mount_area(x, y, margin, self.mount_x, self.mount_y)


@dataclass(frozen=True)
class WorldEvent:
    """Something that happened in the world at virtual time ``time`` (s).

    ``kind`` is ``grasp``, ``release``, ``drop`` (an object fell onto a support), ``topple`` or ``collision``.
    """

    time: float
    kind: str
    object_id: int
    detail: str = ""


# --- plane geometry on convex counter-clockwise polygons (N×2, mm) -------------------------------------------


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def polygon_area(poly: np.ndarray) -> float:
    """Area (mm²) of a polygon."""
    if len(poly) < 3:
        return 0.0
    return float(0.5 * np.sum(_cross(poly, np.roll(poly, -1, axis=0))))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid of a convex polygon (falls back to the vertex mean when degenerate)."""
    area = polygon_area(poly)
    if area < 1e-9:
        return poly.mean(axis=0)
    nxt = np.roll(poly, -1, axis=0)
    c = _cross(poly, nxt)
    return ((poly + nxt) * c[:, None]).sum(axis=0) / (6.0 * area)


def inside_depth(poly: np.ndarray, points):
    """Signed distance (mm) from a point, or from each of N points (N×2 or N×3, z ignored), to the boundary of a
    convex polygon, positive inside."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
    edges = np.roll(poly, -1, axis=0) - poly
    lengths = np.maximum(np.linalg.norm(edges, axis=1), 1e-12)
    depth = (_cross(edges[None, :, :], pts[:, None, :] - poly[None, :, :]) / lengths).min(axis=1)
    return float(depth[0]) if np.ndim(points) == 1 else depth


def clip_polygon(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Intersection of two convex polygons (Sutherland–Hodgman); empty (0×2) when they do not overlap."""
    out = subject
    for a, b in zip(clip, np.roll(clip, -1, axis=0), strict=True):
        if len(out) == 0:
            break
        edge = b - a
        side = _cross(edge, out - a)
        kept = []
        for i in range(len(out)):
            j = (i + 1) % len(out)
            if side[i] >= 0:
                kept.append(out[i])
            if (side[i] >= 0) != (side[j] >= 0):
                t = side[i] / (side[i] - side[j])
                kept.append(out[i] + t * (out[j] - out[i]))
        out = np.array(kept).reshape(-1, 2)
    return out


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (monotone chain)."""
    pts = sorted(map(tuple, np.round(points, 9)))
    if len(pts) < 3:
        return np.array(pts).reshape(-1, 2)

    def half(seq):
        chain: list = []
        for p in seq:
            while len(chain) >= 2 and _cross(np.subtract(chain[-1], chain[-2]), np.subtract(p, chain[-2])) <= 0:
                chain.pop()
            chain.append(p)
        return chain[:-1]

    return np.array(half(pts) + half(pts[::-1]))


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


# --- arm imperfections ------------------------------------------------------------------------------------------

GRAVITY = 9.81e-3
"""N per gram."""
LINK_MASSES = ((0, 0.5, 200.0), (1, 0.0, 90.0), (1, 0.5, 120.0), (2, 0.0, 170.0), (2, 0.5, 150.0))
"""Point masses lumping the RX200's links and servos for the gravity sag: (link, fraction along it, grams).

Link 0 runs shoulder → elbow, 1 elbow → wrist_angle axis, 2 wrist_angle axis → tip; the payload sits at the tip.
"""


@dataclass(frozen=True)
class ArmImperfections:
    """How the true arm differs from what its encoders say (rad).

    ``joint_offsets``: true − encoder angle per joint (waist … wrist_rotate). ``backlash``: full width of each
    joint's dead band; the output lags the motor by up to half of it on the side of the last motion.
    ``sag_compliance``: extra (shoulder, elbow, wrist_angle) angle per N·mm of gravity torque about that joint,
    so the sag grows with horizontal reach and payload.
    """

    joint_offsets: tuple[float, float, float, float, float] = (0.0,) * 5
    backlash: tuple[float, float, float, float, float] = (0.0,) * 5
    sag_compliance: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def ideal(cls) -> ArmImperfections:
        """No imperfections: the true arm is exactly its encoders."""
        return cls()

    @classmethod
    def realistic(cls, seed: int = 0) -> ArmImperfections:
        """A plausible RX200 (5–20 mm tip error across the workspace before correction), fixed per ``seed``.

        Offsets of 0.25–0.6° (waist, wrist_rotate) and 0.3–0.8° (shoulder, elbow, wrist_angle) with random signs;
        backlash 0.2–0.3°; a sag of about 3 mm near the base and 10–15 mm at full reach.
        """
        rng = np.random.default_rng(seed)
        spans = np.radians([[0.25, 0.6], [0.3, 0.8], [0.3, 0.8], [0.3, 0.8], [0.25, 0.6]])
        offsets = rng.uniform(spans[:, 0], spans[:, 1]) * rng.choice([-1.0, 1.0], size=5)
        backlash = np.radians(rng.uniform(0.2, 0.3, size=5))
        return cls(tuple(offsets.tolist()), tuple(backlash.tolist()), (1.1e-5, 1.7e-5, 0.7e-5))


def gravity_torques(q, payload_g: float = 0.0, geometry: ArmGeometry = RX200) -> np.ndarray:
    """Gravity torque (N·mm) about the shoulder, elbow and wrist_angle axes at joint angles ``q`` (rad).

    Each joint carries the masses beyond it. Positive torque tips the arm forward and down, the direction of
    positive angles of those joints.
    """
    frames = joint_frames(q, geometry)
    pivots = [frames[i][:3, 3] for i in (1, 2, 3)]
    ends = [*pivots[1:], frames[5][:3, 3]]
    masses = [(link, pivots[link] + f * (ends[link] - pivots[link]), grams) for link, f, grams in LINK_MASSES]
    masses.append((2, ends[2], payload_g))
    heading = np.array([-math.sin(q[0]), math.cos(q[0]), 0.0])
    return np.array(
        [
            sum(GRAVITY * g * float((p - pivot) @ heading) for link, p, g in masses if link >= j)
            for j, pivot in enumerate(pivots)
        ]
    )


def tip_heading(T_world_tip: np.ndarray) -> float:
    """World yaw (rad) of the finger axis (the tip's y axis) seen from above; for fingers pointing up or down,
    the yaw of the gripper axis turned by +π/2."""
    y_axis, x_axis = T_world_tip[:3, 1], T_world_tip[:3, 0]
    if math.hypot(y_axis[0], y_axis[1]) > 0.3:
        return math.atan2(y_axis[1], y_axis[0])
    return math.atan2(x_axis[1], x_axis[0]) + math.pi / 2


# --- the world -------------------------------------------------------------------------------------------------

GRIP_DEPTH_MM = 3.0
"""The tip must be at least this far below an object's top for the finger pads to hold it."""
GRASP_SLACK_MM = 1.5
"""An object is grasped once the opening is within this of its width."""
RELEASE_SLACK_MM = 3.0
"""A held object is released once the opening exceeds its width by this much."""
CONTACT_MARGIN_MM = 1.0
"""A finger point must be this far inside an object to count as touching it."""
SETTLE_MM = 0.5
"""An object whose bottom is this far above its support falls."""
FINGER_SAMPLES_MM = (-5.0, 0.0, 12.0, 24.0, 36.0)
"""Distances back from the tip, along the gripper, at which each finger is checked for contact."""
PALM = (45.0, 22.0)
"""The palm (gripper bar) lies this far back from the tip and spans ± this much across the fingers (mm)."""


def width_across(obj: SimObject, axis: np.ndarray) -> float:
    """Extent (mm) of ``obj`` along a unit direction (world), e.g. the finger axis."""
    if obj.upright:
        horizontal = math.hypot(axis[0], axis[1])
        spread = 0.0
        if horizontal > 1e-9:
            spread = float(np.ptp(obj.footprint @ (axis[:2] / horizontal))) * horizontal
        return spread + obj.dims[2] * abs(axis[2])
    return float(np.ptp(obj.corners @ axis))


def between_faces(obj: SimObject, tip: np.ndarray, fingers: np.ndarray) -> bool:
    """True when the tip is deep enough below ``obj``'s top for finger pads to hold it and the line through the
    tip along the finger axis ``fingers`` (unit, world) crosses ``obj``'s footprint, so closing pads meet it;
    for fingers one above the other, when the tip is inside the footprint."""
    if obj.fixed or not obj.bottom - 1.0 <= tip[2] <= obj.top - GRIP_DEPTH_MM:
        return False
    horizontal = math.hypot(fingers[0], fingers[1])
    if horizontal < 1e-6:
        return inside_depth(obj.footprint, tip) >= 0.0
    across = np.array([-fingers[1], fingers[0]]) / horizontal
    spread = obj.footprint @ across
    return float(spread.min()) <= float(tip[:2] @ across) <= float(spread.max())


def offset_along(obj: SimObject, tip: np.ndarray, fingers: np.ndarray) -> float:
    """Horizontal distance (mm) of ``obj``'s footprint centre from the tip along the finger axis."""
    return abs(float((polygon_centroid(obj.footprint) - tip[:2]) @ fingers[:2]))


class _Grip:
    """How the held object and what rides on it sit relative to the tip: per id, (yaw offset, offset in the
    tip-heading frame)."""

    def __init__(self, width: float):
        self.width = width
        self.offsets: dict[int, tuple[float, np.ndarray]] = {}


class World:
    """The workcell's objects and their physics; thread-safe.

    ``gripper_servo`` (anything with ``set_stall_limit(angle_rad | None)``, normally ``chain.servo(7)``) is told
    where an object between the fingers stops the gripper closing.
    """

    def __init__(
        self,
        objects=(),
        tags=BOARD_TAGS,
        board: BoardSpec | None = None,
        imperfections: ArmImperfections | None = None,
        geometry: ArmGeometry = RX200,
        gripper_servo=None,
        max_events: int = 1000,
    ):
        self._lock = threading.RLock()
        self._objects: dict[int, SimObject] = {}
        self._version = 0
        self._tags = tuple(tags)
        self._board = board or BoardSpec()
        self.imperfections = imperfections if imperfections is not None else ArmImperfections.realistic()
        self.geometry = geometry
        self.gripper_servo = gripper_servo
        self._events: deque[WorldEvent] = deque(maxlen=max_events)
        self._grip: _Grip | None = None
        self._held: int | None = None
        self._candidate: int | None = None
        self._stall: float | None = None
        self._contacts: set[int] = set()
        self._play = np.zeros(5)
        self._last_q: np.ndarray | None = None
        self._last_inputs: tuple | None = None
        self._scripts: dict[int, Callable[[float], SimObject | None]] = {}
        self._arrivals: list[tuple[float, int, SimObject]] = []
        for obj in objects:
            self.add(obj)

    # --- snapshots ---------------------------------------------------------------------------------------------

    @property
    def objects(self) -> tuple[SimObject, ...]:
        with self._lock:
            return tuple(self._objects.values())

    @property
    def version(self) -> int:
        """Increases whenever any object is added, removed or moves."""
        with self._lock:
            return self._version

    @property
    def tags(self) -> tuple[TagSpec, ...]:
        return self._tags

    @property
    def board(self) -> BoardSpec:
        return self._board

    @property
    def held_id(self) -> int | None:
        with self._lock:
            return self._held

    @property
    def events(self) -> tuple[WorldEvent, ...]:
        with self._lock:
            return tuple(self._events)

    def get(self, object_id: int) -> SimObject:
        with self._lock:
            return self._objects[object_id]

    # --- editing (tests, scene generators) ---------------------------------------------------------------------

    def add(self, obj: SimObject) -> SimObject:
        """Put ``obj`` into the world as it is (no settling)."""
        with self._lock:
            if obj.id in self._objects:
                raise ValueError(f"object id {obj.id} is already in the world; pick another id")
            self._objects[obj.id] = obj
            self._version += 1
            return obj

    def remove(self, object_id: int) -> None:
        with self._lock:
            del self._objects[object_id]
            if self._held == object_id:
                self._let_go()
            elif self._grip is not None:
                self._grip.offsets.pop(object_id, None)
            self._version += 1

    def move(self, object_id: int, **changes) -> SimObject:
        """Replace fields of an object (``x``, ``y``, ``z``, ``yaw``, ``tilt``, …) without physics."""
        with self._lock:
            obj = replace(self._objects[object_id], **changes)
            self._objects[object_id] = obj
            self._version += 1
            return obj

    def script(self, object_id: int, pose_at: Callable[[float], SimObject | None]) -> None:
        """From the next ``step`` on, scenery ``object_id`` is ``pose_at(now)`` (world time s): the object it
        returns (a cable or hand of that id), or nothing when it returns None. Replaces an earlier script of that
        id."""
        with self._lock:
            self._scripts[object_id] = pose_at

    def add_at(self, obj: SimObject, time: float) -> None:
        """Put ``obj`` into the world as it is at the first ``step`` at or after world time ``time`` (s)."""
        with self._lock:
            bisect.insort(self._arrivals, (float(time), obj.id, obj), key=lambda a: a[:2])

    def _run_timeline(self, now: float) -> None:
        """Add the objects due by ``now`` and pose the scripted scenery."""
        while self._arrivals and self._arrivals[0][0] <= now:
            self.add(self._arrivals.pop(0)[2])
        for object_id, pose_at in self._scripts.items():
            obj = pose_at(now)
            if obj is None:
                if self._objects.pop(object_id, None) is not None:
                    self._version += 1
            elif self._objects.get(object_id) != obj:
                if obj.id != object_id or not obj.scenery:
                    raise ValueError(f"the script of object {object_id} gave {obj.kind} {obj.id}; scripts move "
                                     f"scenery ({', '.join(SCENERY_KINDS)}) of their own id only")
                self._objects[object_id] = obj
                self._version += 1

    def _bodies(self) -> list[SimObject]:
        """The objects physics acts on: all but scenery."""
        return [o for o in self._objects.values() if not o.scenery]

    # --- the arm as the world sees it ----------------------------------------------------------------------------

    def payload(self) -> float:
        """Mass (g) in the gripper: the held object and everything riding on it."""
        with self._lock:
            if self._grip is None:
                return 0.0
            return sum(self._objects[i].mass() for i in self._grip.offsets)

    def true_joints(self, q_encoder, load: float | None = None) -> np.ndarray:
        """True joint angles (rad) for encoder angles ``q_encoder``: offsets, backlash play, gravity sag.

        ``load`` is the payload (g); None means what the gripper holds now. The backlash play is the state that
        ``step`` tracks.
        """
        q = np.asarray(q_encoder, dtype=float)
        imp = self.imperfections
        with self._lock:
            play = self._play.copy()
        payload = self.payload() if load is None else load
        true = q + np.asarray(imp.joint_offsets) + play
        sag = np.asarray(imp.sag_compliance) * gravity_torques(true, payload, self.geometry)
        true[1:4] += sag
        return true

    def tip_pose(self, q_encoder, load: float | None = None) -> np.ndarray:
        """The true ``T_world_tip`` (4×4, mm) for encoder angles ``q_encoder`` (rad)."""
        return fk_pox(self.true_joints(q_encoder, load), self.geometry)

    def _track_backlash(self, q: np.ndarray) -> None:
        """Backlash as play: the output stays put until the motor has taken up the dead band."""
        half = np.asarray(self.imperfections.backlash) / 2.0
        if self._last_q is not None:
            self._play = np.clip(self._play - (q - self._last_q), -half, half)
        self._last_q = q.copy()

    # --- physics -------------------------------------------------------------------------------------------------

    def step(self, q_encoder, gripper_angle: float, now: float) -> None:
        """Advance the physics to virtual time ``now`` (s) for the servos' present joint angles (rad) and the
        gripper servo angle (rad). Nothing moves by itself but scripted scenery and scheduled arrivals (run
        first), so a step with the same inputs as the last one (and no edits since) does nothing."""
        q = np.asarray(q_encoder, dtype=float)
        opening = opening_from_angle(gripper_angle)
        with self._lock:
            self._run_timeline(now)
            inputs = (q.tobytes(), float(gripper_angle), self._version)
            if inputs == self._last_inputs:
                return
            self._track_backlash(q)
            T = self.tip_pose(q)
            before = dict(self._objects)
            if self._grip is not None:
                if opening > self._grip.width + RELEASE_SLACK_MM:
                    self._release(now)
                else:
                    self._carry(T)
            if self._grip is None:
                self._approach(T, opening, now)
            self._collide(T, opening, now)
            if self._objects != before:
                self._version += 1
            self._last_inputs = (q.tobytes(), float(gripper_angle), self._version)

    def _log(self, now: float, kind: str, object_id: int, detail: str = "") -> None:
        self._events.append(WorldEvent(now, kind, object_id, detail))

    def _set_stall(self, angle: float | None) -> None:
        if angle != self._stall:
            self._stall = angle
            if self.gripper_servo is not None:
                self.gripper_servo.set_stall_limit(angle)

    def _let_go(self) -> None:
        self._grip, self._held = None, None
        self._set_stall(None)

    # grasping

    def _approach(self, T: np.ndarray, opening: float, now: float) -> None:
        """Find what lies between the open fingers, stall the gripper on it, centre it and grasp it. A tip sent
        lower than the fingertips allow is where they rest on the board (the arm cannot push them further)."""
        T = T.copy()
        T[2, 3] = max(T[2, 3], -min(FINGER_SAMPLES_MM))
        tip, f = T[:3, 3], T[:3, 1]
        candidate = self._objects.get(self._candidate) if self._candidate is not None else None
        if candidate is None or not (between_faces(candidate, tip, f)
                                     and offset_along(candidate, tip, f) <= opening / 2.0):
            fitting = [obj for obj in self._bodies()
                       if between_faces(obj, tip, f) and self._pads_clear(obj, tip, f, opening)]
            candidate = min(fitting, key=lambda obj: offset_along(obj, tip, f), default=None)
        self._candidate = candidate.id if candidate else None
        if candidate is None:
            self._set_stall(None)
            return
        width = width_across(candidate, f)
        self._set_stall(angle_from_opening(width))
        candidate = self._centre(candidate, tip, f, opening)
        if opening <= width + GRASP_SLACK_MM:
            self._grasp(self._centre(candidate, tip, f, width), T, width, now)

    def _pads_clear(self, obj: SimObject, tip: np.ndarray, f: np.ndarray, opening: float) -> bool:
        return offset_along(obj, tip, f) + width_across(obj, f) / 2.0 <= opening / 2.0 + CONTACT_MARGIN_MM

    def _centre(self, obj: SimObject, tip: np.ndarray, f: np.ndarray, opening: float) -> SimObject:
        """Let the closing fingers push ``obj`` along the finger axis until it fits between them."""
        fh = f[:2]
        norm = float(np.linalg.norm(fh))
        if norm < 1e-6:
            return obj
        fh = fh / norm
        half = width_across(obj, f) / 2.0
        e = float((polygon_centroid(obj.footprint) - tip[:2]) @ fh)
        room = max(opening / 2.0 - half, 0.0)
        shift = min(max(e, -room), room) - e
        if abs(shift) < 1e-9:
            return obj
        return self._shift_column(obj, shift * fh)

    def _grasp(self, obj: SimObject, T: np.ndarray, width: float, now: float) -> None:
        heading = tip_heading(T)
        grip = _Grip(width)
        for member in [obj, *self._riders(obj)]:
            local = rot_z(-heading) @ (np.array([member.x, member.y, member.z]) - T[:3, 3])
            grip.offsets[member.id] = (member.yaw - heading, local)
        self._grip, self._held, self._candidate = grip, obj.id, None
        self._log(now, "grasp", obj.id, f"width {width:.1f} mm")

    def _riders(self, base: SimObject) -> list[SimObject]:
        """Everything resting on ``base``, directly or through other objects."""
        riders, frontier = [], [base]
        while frontier:
            below = frontier.pop()
            for obj in self._bodies():
                if (
                    obj.id != base.id
                    and obj not in riders
                    and abs(obj.bottom - below.top) < 1.0
                    and overlap_area(obj, below) > 1.0
                ):
                    riders.append(obj)
                    frontier.append(obj)
        return riders

    def _carry(self, T: np.ndarray) -> None:
        """Move the held object and its riders rigidly with the tip; a held object cannot sink into its support
        (it slips up between the fingers instead)."""
        heading = tip_heading(T)
        R = rot_z(heading)
        ceiling = self._objects[self._held].bottom + SETTLE_MM + 1.0
        moved = {}
        for oid, (dyaw, local) in self._grip.offsets.items():
            x, y, z = T[:3, 3] + R @ local
            moved[oid] = replace(self._objects[oid], x=float(x), y=float(y), z=float(z), yaw=wrap_angle(heading + dyaw))
        held = moved[self._held]
        sink = self._supporters(held, set(moved), ceiling)[0] - held.bottom
        if sink > 0.0:
            for oid, (_dyaw, local) in self._grip.offsets.items():
                local[2] += sink
                moved[oid] = replace(moved[oid], z=moved[oid].z + sink)
        self._objects.update(moved)

    def _release(self, now: float) -> None:
        held = self._objects[self._held]
        riders = [i for i in self._grip.offsets if i != held.id]
        self._log(now, "release", held.id)
        self._let_go()
        landed = self._drop(held, now)
        if landed.upright:
            for oid in riders:
                rider = self._objects[oid]
                self._objects[oid] = replace(rider, z=rider.z + landed.z - held.z)
        self._settle(now)

    # support, dropping, toppling

    def _supporters(
        self, obj: SimObject, exclude: set[int], ceiling: float | None = None
    ) -> tuple[float, list[SimObject]]:
        """The height (mm) ``obj`` would rest at and the objects it would rest on (empty: the board).

        Only objects whose top is below ``ceiling`` (default: just above the bottom of ``obj``) count.
        """
        ceiling = obj.bottom + SETTLE_MM + 1.0 if ceiling is None else ceiling
        below = []
        for other in self._bodies():
            if other.id == obj.id or other.id in exclude or other.top > ceiling:
                continue
            if obj.kind == "arch" and obj.upright and (_fits_under_arch(obj, other) or _seated(obj, other)):
                continue
            if overlap_area(obj, other) > 1.0:
                below.append(other)
        if not below:
            return 0.0, []
        level = max(o.top for o in below)
        return level, [o for o in below if o.top > level - 1.0]

    def _support_height(self, obj: SimObject, exclude: set[int]) -> float:
        return self._supporters(obj, exclude)[0]

    def _drop(self, obj: SimObject, now: float, exclude: set[int] = frozenset()) -> SimObject:
        """Let ``obj`` fall onto what is below it (an arch over a semicircle seating on it), then topple it if its
        centre of mass is not supported."""
        seat = next((s for o in self._bodies() if o.id not in exclude and (s := _seated(obj, o))), None)
        if seat is not None:
            off = math.hypot(seat.x - obj.x, seat.y - obj.y)
            obj = seat
            self._log(now, "seat", obj.id, f"centred at ({obj.x:.0f}, {obj.y:.0f}) mm from {off:.1f} mm off")
        level, supporters = self._supporters(obj, exclude | {obj.id})
        fall = obj.bottom - level
        landed = replace(obj, z=obj.z - fall)
        self._objects[obj.id] = landed
        if fall > 1.0:
            self._log(now, "drop", obj.id, f"fell {fall:.1f} mm")
        if supporters and not self._stable(landed, supporters):
            landed = self._topple(landed, supporters, now, exclude)
        return landed

    @staticmethod
    def _stable(obj: SimObject, supporters: list[SimObject]) -> bool:
        """True when the centre of mass lies over the convex hull of the contact areas."""
        contacts = [clip_polygon(obj.footprint, top_face(s)) for s in supporters]
        points = np.vstack([c for c in contacts if len(c)] or [np.zeros((0, 2))])
        if len(points) < 3:
            return False
        return inside_depth(convex_hull(points), polygon_centroid(obj.footprint)) >= 0.0

    def _topple(self, obj: SimObject, supporters: list[SimObject], now: float, exclude: set[int]) -> SimObject:
        """Tip ``obj`` over the edge of its support: it ends lying on its side beside the support."""
        support_centre = np.mean([polygon_centroid(top_face(s)) for s in supporters], axis=0)
        com = polygon_centroid(obj.footprint)
        d = com - support_centre
        d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-6 else np.array([1.0, 0.0])
        yaw = math.atan2(d[0], -d[1])
        lying = replace(obj, yaw=yaw, tilt=math.pi / 2)
        for step in range(200):
            origin = com + d * 2.0 * step
            lying = replace(lying, x=float(origin[0]), y=float(origin[1]), z=1e4)
            if all(overlap_area(lying, s) < 1.0 for s in supporters):
                break
        level = self._support_height(lying, exclude | {obj.id})
        lying = replace(lying, z=level + obj.dims[1] / 2.0)
        self._objects[obj.id] = lying
        self._log(now, "topple", obj.id, f"landed at ({lying.x:.0f}, {lying.y:.0f}) mm")
        return lying

    def _settle(self, now: float) -> None:
        """Drop every object (lowest first) that has lost its support; what the gripper holds stays up."""
        carried = set(self._grip.offsets) if self._grip else set()
        for oid in [o.id for o in sorted(self._bodies(), key=lambda o: o.bottom)]:
            obj = self._objects[oid]
            if oid in carried:
                continue
            if obj.bottom - self._support_height(obj, carried) > SETTLE_MM:
                self._drop(obj, now, carried)

    # collisions

    def _finger_points(self, T: np.ndarray, opening: float) -> np.ndarray:
        tip, x_axis, y_axis = T[:3, 3], T[:3, 0], T[:3, 1]
        points = [tip - s * x_axis + side * opening / 2.0 * y_axis for s in FINGER_SAMPLES_MM for side in (-1, 1)]
        points += [tip - PALM[0] * x_axis + k * PALM[1] * y_axis for k in (-1, 0, 1)]
        return np.array(points)

    def _collide(self, T: np.ndarray, opening: float, now: float) -> None:
        """Push aside every object a finger or the palm has entered (not the held one, nor the one between the
        fingers), logging one collision per contact."""
        points = self._finger_points(T, opening)
        skip = set(self._grip.offsets) if self._grip else set()
        if self._candidate is not None:
            skip.add(self._candidate)
        pushed = False
        touching = set()
        for oid in [o.id for o in self._bodies()]:
            obj = self._objects[oid]
            if oid in skip or np.min(np.hypot(points[:, 0] - obj.x, points[:, 1] - obj.y)) > obj.radius + 5.0:
                continue
            level = points[(points[:, 2] > obj.bottom) & (points[:, 2] < obj.top)]
            deepest = inside_depth(obj.footprint, level).max(initial=-np.inf)
            if oid in self._contacts and deepest > -3.0:
                touching.add(oid)
            if deepest <= CONTACT_MARGIN_MM:
                continue
            if oid not in self._contacts:
                self._log(now, "collision", oid, f"at z {level[:, 2].min():.0f} mm")
            touching.add(oid)
            if not obj.fixed:
                self._push_out(obj, level)
                pushed = True
        self._contacts = touching
        if pushed:
            self._settle(now)

    def _push_out(self, obj: SimObject, points: np.ndarray) -> None:
        """Shift ``obj`` (and what rides on it) the shortest way out past one of its edges so that none of
        ``points`` is inside it."""
        poly = obj.footprint
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
        best = None
        for a, n in zip(poly, normals, strict=True):
            shift = 0.0
            for _ in range(len(points) + 1):
                inside = points[inside_depth(poly - n * shift, points) > -CONTACT_MARGIN_MM]
                if len(inside) == 0:
                    break
                shift = max(shift, float(np.max(2.0 * CONTACT_MARGIN_MM - (inside[:, :2] - a) @ n)))
            if best is None or shift < best[0]:
                best = (shift, n)
        self._shift_column(obj, -best[1] * best[0])

    def _shift_column(self, obj: SimObject, delta: np.ndarray) -> SimObject:
        """Move ``obj`` and everything resting on it by ``delta`` (2-vector, mm); returns the moved ``obj``."""
        for member in [obj, *self._riders(obj)]:
            self._objects[member.id] = replace(member, x=member.x + float(delta[0]), y=member.y + float(delta[1]))
        return self._objects[obj.id]


def _fits_under_arch(arch: SimObject, other: SimObject) -> bool:
    """True when ``other`` lies within the cut-out under ``arch`` (so the arch passes over it)."""
    r = ARCH_CUT_RATIO * arch.dims[0] / 2.0
    c, s = math.cos(arch.yaw), math.sin(arch.yaw)
    local_x = (other.footprint - (arch.x, arch.y)) @ np.array([c, s])
    return bool(np.all(np.abs(local_x) <= r + 1.0)) and other.top - arch.bottom <= r + 1.0


def _seated(arch: SimObject, other: SimObject) -> SimObject | None:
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

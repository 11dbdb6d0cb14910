"""Seeded lab scenes that look like real frames of lab stations, for vision, and clutter round event layouts
(world frame, mm, rad).

``lab_scene(name, level, seed)`` (also through ``scenes.make_scene``) lays out:

- ``lab_blocks``: cubes of the six colours, large and small: rows of two to four touching side by side, 2×2
  clusters, cubes against an AprilTag's edge and against the board's near or far edge, cubes turned (some by
  45°), the rest apart.
- ``lab_stacks``: stacks of two to four cubes, larger lower: aligned, offset, turned on the one below or
  leaning (every block shifted the same way); from level 2 two stacks side by side touching; a few single cubes.
- ``lab_mixed``: cubes (single, in rows, stacked) among distractors — cubes of other colours (``OTHER_COLORS``),
  bars lying and standing, cylinders standing and lying, triangles, arches and semicircles — a screwdriver or
  tape measure, cables across the board's edge and, from level 2, leaning towers of mixed pieces; at level 3 a
  hand reaching in over the board from its nearest edge, above everything under it.

``level`` (1–3) sets the crowding: more pieces, closer together (``GROUP_GAP_MM``). Every layout passes
``layout_check.layout_problems`` and keeps pieces inside the board (the board layout's extent),
off its fixtures (the rails), off the tags by ``scenes.TAG_CLEARANCE`` but where one deliberately touches a
tag's edge, and ``ARM_MARGIN_MM`` from the sleeping arm; only cables and hands run off the board. Pieces that
touch are ``TOUCH_GAP_MM`` apart.

``edge_clutter`` adds what lies round real boards to an event layout: cables over the board's left, right or far
edge and a tool near its edge, all beyond ``CLUTTER_REACH_MM`` from the waist axis, clear of the layout and of the
default elevated-tag pedestals (which stand in the lab board's corners).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.hardware.sim import props
from armlab.hardware.sim.contacts import REST_MM, apart, gap, outlines, overlap, polygon_gap, vertical_overlap
from armlab.hardware.sim.layout_check import (
    board_outline,
    clear_of_arm,
    covers,
    layout_problems,
    rectangle,
    stands,
    tag_square,
)
from armlab.hardware.sim.objects import COLORS, SimObject, default_dims
from armlab.hardware.sim.polygons import inside_depth
from armlab.hardware.sim.render import TABLE_Z
from armlab.hardware.sim.scenes import TAG_CLEARANCE, TOUCH_GAP_MM
from armlab.hardware.sim.sim_board import elevated_tags

OTHER_COLORS = ("cyan", "black", "pink", "white")
"""Colours of real pieces that are not one of the six block colours."""
GROUP_GAP_MM = {1: 40.0, 2: 20.0, 3: 8.0}
"""Least free space (mm) between pieces that do not touch, by level."""
ARM_MARGIN_MM = 10.0
FIXTURE_MARGIN_MM = 5.0
HAND_ABOVE_MM = 40.0
"""A hand hovers at least this far above the pieces under it (mm)."""
HAND_HEIGHT_MM = (120.0, 250.0)
"""Height range (mm) of a hand's underside above the board."""
TOWER_MAX_MM = 240.0
CLUTTER_REACH_MM = 430.0
"""Event clutter keeps this far (mm) from the waist axis: beyond the arm's working region."""
CLUTTER_GAP_MM = 20.0
"""Free space (mm) between event clutter and the layout, the pedestals and itself."""
CORNER_CUT_MM = (60.0, 220.0)
"""How far from a corner (mm) a cable across it comes onto the board and leaves it."""
TRIES = 300
"""Random spots tried for a group before it is left out."""
CORD_OFF_BOARD_MM = (15.0, 70.0)
"""Where a cable, off the board's edge, reaches the table and where it ends there (mm beyond the edge)."""


# --- groups: pieces laid out round their own origin, ids negative until placed ---------------------------------


def _piece(kind: str, color: str, size: str = "large", dims=None, tilt: float = 0.0) -> SimObject:
    """One piece at the origin, resting on the board."""
    obj = SimObject(-1, kind, color, size, 0.0, 0.0, 0.0, 0.0, tuple(dims or default_dims(kind, size)), tilt)
    return replace(obj, z=-obj.bottom) if tilt else obj


def _renumbered(group: list[SimObject]) -> list[SimObject]:
    return [replace(o, id=-1 - i) for i, o in enumerate(group)]


def _moved(group: list[SimObject], x: float, y: float, yaw: float = 0.0) -> list[SimObject]:
    """``group`` turned by ``yaw`` about its origin and moved by (x, y)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return [replace(o, x=float(x + c * o.x - s * o.y), y=float(y + s * o.x + c * o.y), yaw=float(o.yaw + yaw))
            for o in group]


def _on_top(group: list[SimObject], piece: SimObject, dx: float = 0.0, dy: float = 0.0,
            dyaw: float = 0.0) -> list[SimObject]:
    """``group`` with ``piece`` set on its last piece, offset by (dx, dy) mm and turned by ``dyaw``."""
    below = group[-1]
    on = replace(piece, x=below.x + dx, y=below.y + dy, z=below.top + piece.z, yaw=below.yaw + dyaw)
    return _renumbered([*group, on])


def _beside(left: list[SimObject], right: list[SimObject], angle: float = 0.0) -> list[SimObject]:
    """``left`` and ``right`` side by side: ``right`` moved from where it is along ``angle`` until it stands
    ``TOUCH_GAP_MM`` from ``left`` (where the heights of their pieces overlap or meet: none rests on the
    other group)."""
    direction = np.array([math.cos(angle), math.sin(angle)])

    def nearest(d: float) -> float:
        shifted = _moved(right, *(direction * d))
        pairs = [(a, b) for a in left for b in shifted if vertical_overlap(a, b) > -REST_MM]
        return min((gap(a, b) for a, b in pairs), default=math.inf)

    lo, hi = 0.0, max(o.radius for o in left) + max(o.radius for o in right) + 1.0
    for _ in range(30):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if nearest(mid) >= TOUCH_GAP_MM else (mid, hi)
    return _renumbered([*left, *_moved(right, *(direction * hi))])


def _row(pieces: list[SimObject]) -> list[SimObject]:
    """Pieces side by side along x, each touching the one before, centred on the origin."""
    group = [pieces[0]]
    for piece in pieces[1:]:
        group = _beside(group, [replace(piece, x=group[-1].x)], 0.0)
    return _moved(group, -(group[0].x + group[-1].x) / 2, 0.0)


def _cluster(pieces: list[SimObject]) -> list[SimObject]:
    """Four pieces in two touching rows of two."""
    front, back = _row(pieces[:2]), _row(pieces[2:4])
    return _beside(front, back, math.pi / 2)


# --- random choices --------------------------------------------------------------------------------------------


def _color(rng: np.random.Generator) -> str:
    return str(rng.choice(COLORS))


def _size(rng: np.random.Generator, large_share: float = 0.6) -> str:
    return "large" if rng.random() < large_share else "small"


def _cube(rng: np.random.Generator, color: str | None = None, size: str | None = None) -> SimObject:
    return _piece("cube", color or _color(rng), size or _size(rng))


def _turn(rng: np.random.Generator) -> float:
    """A yaw (rad) like real layouts': nearly square to the board, turned by about 45°, or anything."""
    pick = rng.random()
    if pick < 0.35:
        return float(rng.uniform(-0.07, 0.07))
    if pick < 0.55:
        return float(math.pi / 4 + rng.uniform(-0.03, 0.03))
    return float(rng.uniform(-math.pi / 4, math.pi / 4))


def _stack(rng: np.random.Generator, pieces: list[SimObject], style: str) -> list[SimObject]:
    """``pieces`` stacked bottom first in a ``style``: ``exact`` (each squarely on the one below), ``aligned``
    (within 2 mm and 5°), ``offset`` (each moved 3–8 mm any way), ``turned`` (each turned 15–45° on the one
    below) or ``leaning`` (each moved 3–7 mm the same way); an offset that would topple the stack is drawn again,
    at worst exact."""
    lean = rng.uniform(-math.pi, math.pi)
    for attempt in range(20):
        group = [pieces[0]]
        for piece in pieces[1:]:
            angle, shift, dyaw = rng.uniform(-math.pi, math.pi), rng.uniform(0.0, 2.0), rng.uniform(-0.09, 0.09)
            if style == "offset":
                shift = rng.uniform(3.0, 8.0)
            elif style == "turned":
                dyaw = rng.choice([-1.0, 1.0]) * rng.uniform(0.26, math.pi / 4)
            elif style == "leaning":
                angle, shift = lean, rng.uniform(3.0, 7.0)
            if attempt == 19 or style == "exact":
                shift = dyaw = 0.0
            group = _on_top(group, piece, shift * math.cos(angle), shift * math.sin(angle), dyaw)
        if all(stands(o, group) for o in group):
            return group
    raise AssertionError("an exact stack, larger pieces lower, always stands")


# --- placing groups on the board -------------------------------------------------------------------------------


class _Placer:
    """A layout being built: what is on the board so far and the rules every new group keeps."""

    def __init__(self, rng: np.random.Generator, gap_mm: float, board: BoardLayout = DEFAULT_BOARD, objects=(),
                 min_reach: float = 0.0):
        self.rng, self.gap = rng, gap_mm
        self.board = board
        m = FIXTURE_MARGIN_MM
        self.fixtures = [rectangle((f.x[0] - m, f.x[1] + m), (f.y[0] - m, f.y[1] + m)) for f in board.fixtures]
        self.objects: list[SimObject] = list(objects)
        self.min_reach = min_reach
        self.first_id = max((o.id for o in self.objects), default=0) + 1
        self.added: list[SimObject] = []

    def _inside(self, obj: SimObject) -> bool:
        poly = obj.footprint
        (x_min, x_max), (y_min, y_max) = self.board.extent_x, self.board.extent_y
        return bool(x_min <= poly[:, 0].min() and poly[:, 0].max() <= x_max
                    and y_min <= poly[:, 1].min() and poly[:, 1].max() <= y_max)

    def _reach_ok(self, obj: SimObject) -> bool:
        if not self.min_reach:
            return True
        points = (np.asarray(obj.path)[:, :2] + (obj.x, obj.y)) if obj.kind == "cable" else obj.footprint
        return bool(np.hypot(points[:, 0], points[:, 1]).min() >= self.min_reach)

    def _tags_ok(self, obj: SimObject, touching_tag: int | None) -> bool:
        """Off every tag, and ``TAG_CLEARANCE`` from those it is not meant to touch (a hand only off them)."""
        for tag in self.board.tags:
            square = tag_square(tag)
            if math.hypot(obj.x - tag.x, obj.y - tag.y) > obj.radius + tag.printed_mm + TAG_CLEARANCE:
                continue
            if covers(obj, square):
                return False
            if tag.id != touching_tag and obj.kind != "hand" and min(
                    polygon_gap(p, square) for p in outlines(obj)) < TAG_CLEARANCE:
                return False
        return True

    def fits(self, group: list[SimObject], touching_tag: int | None = None) -> bool:
        """True when ``group`` (placed) keeps every rule against the board and what is on it."""
        for obj in group:
            if not obj.scenery and (not self._inside(obj) or any(covers(obj, f) for f in self.fixtures)):
                return False
            if not (self._reach_ok(obj) and clear_of_arm(obj, ARM_MARGIN_MM)
                    and self._tags_ok(obj, touching_tag)):
                return False
            for other in self.objects:
                if "hand" in (obj.kind, other.kind):
                    if vertical_overlap(obj, other) > -HAND_ABOVE_MM and overlap(obj, other) > 0.0:
                        return False
                elif not apart(obj, other, self.gap):
                    return False
        return True

    def add(self, group: list[SimObject]) -> list[SimObject]:
        """Put a placed group on the board, numbering its pieces on from the last."""
        placed = [replace(o, id=self.first_id + len(self.added) + i) for i, o in enumerate(group)]
        self.objects += placed
        self.added += placed
        return placed

    def spot(self, margin: float = 0.0) -> tuple[float, float]:
        """A random point of the board's piece area."""
        (x_min, x_max), (y_min, y_max) = self.board.extent_x, self.board.extent_y
        return (float(self.rng.uniform(x_min + margin, x_max - margin)),
                float(self.rng.uniform(y_min + margin, y_max - margin)))

    def place(self, group: list[SimObject], yaw: float | None = None) -> list[SimObject] | None:
        """``group`` at the first random spot (and yaw, unless given) where it fits; None when none does."""
        for _ in range(TRIES):
            turn = _turn(self.rng) if yaw is None else yaw
            placed = _moved(group, *self.spot(), turn)
            if self.fits(placed):
                return self.add(placed)
        return None

    def place_first(self, candidates) -> list[SimObject] | None:
        """The first of ``candidates`` (placed groups, with the tag they may touch) that fits."""
        for group, touching_tag in candidates:
            if self.fits(group, touching_tag):
                return self.add(group)
        return None


def _against_tag(placer: _Placer, piece: SimObject) -> list[SimObject] | None:
    """``piece`` square to a board tag, one face touching the edge of its printed square."""
    rng, tags = placer.rng, placer.board.tags

    def candidates():
        for _ in range(TRIES):
            tag = tags[int(rng.integers(len(tags)))]
            side = rng.integers(4) * math.pi / 2 + tag.yaw
            normal, along = np.array([math.cos(side), math.sin(side)]), np.array([-math.sin(side), math.cos(side)])
            centre = (np.array([tag.x, tag.y]) + normal * (tag.printed_mm / 2 + TOUCH_GAP_MM + piece.dims[0] / 2)
                      + along * rng.uniform(-tag.printed_mm / 2, tag.printed_mm / 2))
            yield _moved([piece], *centre, tag.yaw), tag.id

    return placer.place_first(candidates())


def _against_edge(placer: _Placer, piece: SimObject) -> list[SimObject] | None:
    """``piece`` square to the board, touching its near or far edge."""
    (y_min, y_max), rng = placer.board.extent_y, placer.rng
    inset = TOUCH_GAP_MM + piece.dims[1] / 2

    def candidates():
        for _ in range(TRIES):
            y = y_max - inset if rng.random() < 0.6 else y_min + inset
            yield _moved([piece], placer.spot(piece.radius)[0], y, 0.0), None

    return placer.place_first(candidates())


# --- cables and hands ------------------------------------------------------------------------------------------


def _off_edge(point: np.ndarray, outward: np.ndarray) -> list[np.ndarray]:
    """The points of a cord that leaves the board at ``point`` (on its edge) along ``outward``: down to the
    table just beyond the edge, then along it."""
    near, far = CORD_OFF_BOARD_MM
    return [np.array([*(point + outward * d), TABLE_Z]) for d in (near, far)]


def _bezier(a: np.ndarray, control: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - t) ** 2 * a + 2 * (1 - t) * t * control + t**2 * b


def _corner_cable(board: BoardLayout, rng: np.random.Generator, color: str) -> SimObject:
    """A cable that crosses one of the board's corners: on at one edge, a bowed curve, off at the other, each
    ``CORNER_CUT_MM`` from the corner."""
    sx, sy = rng.choice([-1.0, 1.0], size=2)
    (x_min, x_max), (y_min, y_max) = board.extent_x, board.extent_y
    corner = np.array([x_max if sx > 0 else x_min, y_max if sy > 0 else y_min])
    a, b = rng.uniform(*CORNER_CUT_MM, size=2)
    on_side = corner + (0.0, -sy * a)
    on_end = corner + (-sx * b, 0.0)
    control = corner - np.array([sx, sy]) * rng.uniform(0.2, 0.9) * min(a, b)
    curve = [np.array([*p, 0.0]) for p in _bezier(on_side, control, on_end, 7)]
    points = [*_off_edge(on_side, np.array([sx, 0.0]))[::-1], *curve, *_off_edge(on_end, np.array([0.0, sy]))]
    return props.cable(-1, points, color)


def _edge_cable(board: BoardLayout, rng: np.random.Generator, color: str) -> SimObject:
    """A cable that comes over the board's left, right or far edge and ends on the board."""
    edge = int(rng.integers(3))
    (x_min, x_max), (y_min, y_max) = board.extent_x, board.extent_y
    if edge < 2:
        outward = np.array([-1.0, 0.0]) if edge == 0 else np.array([1.0, 0.0])
        start = np.array([x_min if edge == 0 else x_max, rng.uniform(y_min + 50, y_max - 50)])
    else:
        outward = np.array([0.0, 1.0])
        start = np.array([rng.uniform(x_min + 50, x_max - 50), y_max])
    heading = math.atan2(-outward[1], -outward[0]) + rng.uniform(-0.5, 0.5)
    curve = [start]
    for _ in range(int(rng.integers(2, 6))):
        heading += rng.uniform(-0.6, 0.6)
        curve.append(curve[-1] + rng.uniform(35.0, 70.0) * np.array([math.cos(heading), math.sin(heading)]))
    points = [*_off_edge(start, outward)[::-1], *(np.array([*p, 0.0]) for p in curve)]
    return props.cable(-1, points, color)


def _cable(placer: _Placer, corner_share: float) -> list[SimObject] | None:
    """A cable across the board's edge (across a corner with probability ``corner_share``) where it fits, the
    part of it on the board within the board."""
    rng, b = placer.rng, placer.board
    board = board_outline(b)
    for _ in range(TRIES):
        color = str(rng.choice(("black", "gray", "white", "cyan")))
        corner = rng.random() < corner_share
        group = [_corner_cable(b, rng, color) if corner else _edge_cable(b, rng, color)]
        on_board = [p for p in np.asarray(group[0].path) + (group[0].x, group[0].y, 0.0) if p[2] == 0.0]
        if min(inside_depth(board, p) for p in on_board) >= -1e-9 and placer.fits(group):
            return placer.add(group)
    return None


def _hand(placer: _Placer) -> list[SimObject] | None:
    """A hand reaching in 100–280 mm from the board's nearest edge, 40 mm or more above what is under it."""
    b, rng = placer.board, placer.rng
    for _ in range(TRIES):
        target = np.array(placer.spot(100.0))
        entry = np.array(props.entry_point(b, target))
        inward = (target - entry) / np.linalg.norm(target - entry)
        target = entry + inward * (props.HAND_OFF_BOARD_MM + rng.uniform(100.0, 280.0))
        heading = math.atan2(inward[1], inward[0])
        probe = props.hand(-1, target, heading, 0.0)
        under = [o.top for o in placer.objects if overlap(probe, o) > 0.0]
        low = max(HAND_HEIGHT_MM[0], max(under, default=0.0) + HAND_ABOVE_MM)
        if low > HAND_HEIGHT_MM[1]:
            continue
        group = [replace(probe, z=float(rng.uniform(low, HAND_HEIGHT_MM[1])))]
        if placer.fits(group):
            return placer.add(group)
    return None


# --- distractors and towers ------------------------------------------------------------------------------------


def _distractor(rng: np.random.Generator) -> SimObject:
    """A piece that is not a six-colour cube: a cube of another colour, a bar (lying or standing), a cylinder
    (standing or lying), a triangle, an arch or a semicircle."""
    kind = str(rng.choice(("other_cube", "bar", "standing_bar", "cylinder", "lying_cylinder", "triangle", "arch",
                           "semicircle"), p=(0.24, 0.16, 0.08, 0.14, 0.1, 0.1, 0.1, 0.08)))
    color = _color(rng) if rng.random() < 0.7 else str(rng.choice(OTHER_COLORS))
    size = _size(rng)
    if kind == "other_cube":
        return _piece("cube", str(rng.choice(OTHER_COLORS)), size)
    if kind == "standing_bar":
        dx, dy, h = default_dims("bar", size)
        return _piece("bar", color, size, (dy, h, dx))
    if kind == "lying_cylinder":
        return _piece("cylinder", color, "small", tilt=math.pi / 2)
    if kind == "cylinder":
        return _piece("cylinder", color, "small" if rng.random() < 0.6 else "large")
    return _piece(kind, color, size)


def _tower(rng: np.random.Generator) -> list[SimObject]:
    """A leaning tower of three to five mixed pieces (cubes, a lying bar, a standing cylinder), up to
    ``TOWER_MAX_MM``."""
    def any_color() -> str:
        return _color(rng) if rng.random() < 0.6 else str(rng.choice(OTHER_COLORS))

    for _ in range(20):
        pieces = [_piece("cube", any_color(), "large")]
        for _ in range(int(rng.integers(2, 5))):
            kind = str(rng.choice(("cube", "bar", "cylinder"), p=(0.6, 0.2, 0.2)))
            size = "large" if kind == "bar" else _size(rng, 0.5)
            pieces.append(_piece(kind, any_color(), size))
        pieces = [pieces[0], *sorted(pieces[1:], key=lambda o: -o.dims[1])]
        if sum(p.dims[2] for p in pieces) <= TOWER_MAX_MM:
            return _stack(rng, pieces, "leaning")
    return _stack(rng, pieces[:3], "leaning")


def _tool(rng: np.random.Generator) -> SimObject:
    if rng.random() < 0.5:
        return props.screwdriver(-1, 0.0, 0.0, 0.0, str(rng.choice(("red", "yellow", "black", "blue"))))
    return props.tape_measure(-1, 0.0, 0.0, 0.0, str(rng.choice(("yellow", "black"))))


# --- the scenes ------------------------------------------------------------------------------------------------


def _row_of_cubes(rng: np.random.Generator, n: int) -> list[SimObject]:
    size = _size(rng)
    return _row([_cube(rng, size=size if rng.random() < 0.75 else None) for _ in range(n)])


def _lab_blocks(level: int, placer: _Placer) -> None:
    rng = placer.rng
    for _ in range(1 if level < 3 else 2):
        _against_tag(placer, _cube(rng))
        _against_edge(placer, _cube(rng))
    for _ in range(max(1, level - 1)):
        size = _size(rng)
        placer.place(_cluster([_cube(rng, size=size) for _ in range(4)]))
    for _ in range(level):
        placer.place(_row_of_cubes(rng, int(rng.integers(2, 5 if level > 1 else 4))))
    placer.place([_cube(rng)], yaw=math.pi / 4)
    for _ in range((4, 7, 10)[level - 1]):
        placer.place([_cube(rng)])


def _stack_of_cubes(rng: np.random.Generator, height: int, style: str | None = None) -> list[SimObject]:
    cubes = sorted((_cube(rng) for _ in range(height)), key=lambda o: -o.dims[0])
    return _stack(rng, cubes, style or str(rng.choice(("aligned", "offset", "turned", "leaning"))))


def _lab_stacks(level: int, placer: _Placer) -> None:
    rng = placer.rng
    top = (3, 4, 4)[level - 1]
    placer.place(_stack_of_cubes(rng, top, "leaning"))
    if level > 1:
        placer.place(_beside(_stack_of_cubes(rng, int(rng.integers(2, 4)), "exact"),
                             _stack_of_cubes(rng, int(rng.integers(2, 4)), "exact")))
    for _ in range((3, 4, 6)[level - 1]):
        placer.place(_stack_of_cubes(rng, int(rng.integers(2, top + 1))))
    for _ in range((3, 4, 6)[level - 1]):
        placer.place([_cube(rng)])


def _lab_mixed(level: int, placer: _Placer) -> None:
    rng = placer.rng
    for _ in range(level):
        _cable(placer, corner_share=0.5)
    for _ in range(1 if level < 3 else 2):
        placer.place([_tool(rng)], yaw=float(rng.uniform(-math.pi, math.pi)))
    for _ in range(level - 1):
        placer.place(_tower(rng))
    if level > 1:
        placer.place(_stack_of_cubes(rng, int(rng.integers(2, 4))))
    for _ in range(1 if level < 3 else 2):
        cubes = [_cube(rng), _cube(rng), _piece("cube", str(rng.choice(OTHER_COLORS)), "large")]
        placer.place(_row([cubes[i] for i in rng.permutation(3)]))
    for _ in range((4, 5, 7)[level - 1]):
        placer.place([_cube(rng)])
    for _ in range((4, 7, 10)[level - 1]):
        placer.place([_distractor(rng)])
    if level == 3:
        _hand(placer)


@dataclass(frozen=True)
class LabScene:
    """A lab scene family: its levels and the rule that fills a board for (level, placer)."""

    levels: tuple[int, ...]
    fill: Callable[[int, _Placer], None]


LAB_SCENES = {
    "lab_blocks": LabScene((1, 2, 3), _lab_blocks),
    "lab_stacks": LabScene((1, 2, 3), _lab_stacks),
    "lab_mixed": LabScene((1, 2, 3), _lab_mixed),
}


def lab_scene(name: str, level: int = 1, seed: int = 0) -> list[SimObject]:
    """The lab scene ``name`` at ``level`` for ``seed`` (the same seed gives the same layout); ids start at 1."""
    if name not in LAB_SCENES:
        raise ValueError(f"unknown lab scene {name!r}; choose one of {', '.join(LAB_SCENES)}")
    scene = LAB_SCENES[name]
    if level not in scene.levels:
        raise ValueError(f"scene {name!r} has levels {scene.levels}, not {level}")
    placer = _Placer(np.random.default_rng([seed, level, zlib.crc32(name.encode())]), GROUP_GAP_MM[level])
    scene.fill(level, placer)
    return _checked(placer.objects, f"{name} level {level} seed {seed}", placer.board)


def edge_clutter(objects, rng: np.random.Generator, board: BoardLayout = DEFAULT_BOARD) -> list[SimObject]:
    """Cables over the board's edges and a tool near one, for an event layout ``objects``: the new pieces only
    (ids after the layout's), all beyond ``CLUTTER_REACH_MM`` from the waist axis."""
    _, pedestals = elevated_tags()
    placer = _Placer(rng, CLUTTER_GAP_MM, board, objects=[*objects, *pedestals], min_reach=CLUTTER_REACH_MM)
    placer.first_id = max((o.id for o in objects), default=0) + 1
    for _ in range(int(rng.integers(1, 3))):
        _cable(placer, corner_share=0.0)
    placer.place([_tool(rng)], yaw=float(rng.uniform(-math.pi, math.pi)))
    _checked([*objects, *placer.added], "the layout with edge clutter", board)
    return placer.added


def _checked(objects: list[SimObject], what: str, board: BoardLayout) -> list[SimObject]:
    problems = layout_problems(objects, board)
    if problems:
        raise AssertionError(f"{what} is not a valid layout: {'; '.join(problems)}")
    return objects

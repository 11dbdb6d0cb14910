"""Seeded start layouts for the competition events (W24 rules and the newer Sort 'n stack) and the checkpoint
stacks (world frame, mm, rad).

``make_scene(name, level, seed)`` returns the objects of one start layout; ``SCENES`` lists the names and their
levels. Every layout keeps objects apart (a finger gap between columns), off the AprilTags, the arm's mount area
and the spot below the gripper in the sleep pose, on the board and within the arm's reach (120–370 mm from the
waist axis, 350 mm for stacks above two). Pre-stacked columns have the larger blocks at the bottom; each upper
block is within 2 mm (in x and y) and 5° of the bottom one.

Two options make an event layout more like a real one; both are off by default, and off they leave every layout
exactly as it is: ``touching`` sets single cubes of one size side by side in rows of two or three (each touching
the next, ``TOUCH_GAP_MM`` apart; every cube still follows the rules above), ``clutter`` adds cables
over the board's edges and a tool near one beyond the arm's working region (``lab_scenes.edge_clutter``;
the layout's own objects stay the same). ``make_scene`` also makes the lab scenes for vision
(``lab_scenes.LAB_SCENES``).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout, in_mount_area
from armlab.hardware.sim.objects import COLORS, SimObject, default_dims
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.geometry import SLEEP

REACH_MIN = 120.0
REACH_MAX = 370.0
REACH_MAX_TALL = 350.0
"""Reach limit (mm) for columns more than two blocks high."""
COLUMN_GAP = 20.0
"""Free space (mm) between neighbouring columns, room for a finger."""
TAG_CLEARANCE = 5.0
"""Free space (mm) between an object and a tag's printed square."""
TOUCH_GAP_MM = 0.3
"""Free space (mm) between pieces set side by side, touching."""
STACK_JITTER_MM = 2.0
STACK_JITTER_RAD = math.radians(5.0)
SLEEP_TIP_XY = tuple(fk_pox(SLEEP)[:2, 3])
"""Where the gripper hangs in the sleep pose, about 74 mm above the board (mm)."""
SLEEP_CLEARANCE = 60.0
"""Columns keep this far (plus their radius) from ``SLEEP_TIP_XY`` so a stack cannot reach the sleeping fingers."""
DISTRACTOR_KINDS = ("cylinder", "triangle")
CHECKPOINT_SPOTS = ((0.0, 175.0), (-300.0, -75.0), (300.0, -75.0), (300.0, 325.0))
"""Where the handout's checkpoint asks for stacks of large blocks (mm)."""
CHECKPOINT_HEIGHTS = (0, 1, 2, 4, 6)

Piece = tuple[str, str, str]
"""(kind, colour, size)."""


@dataclass(frozen=True)
class SceneSpec:
    """What a start layout holds: cubes (may be pre-stacked up to ``max_stack``), single ``extras`` (never
    stacked) and ``distractors`` objects, all starting in ``region`` ("front", "inside_tags" or "anywhere")."""

    cubes: tuple[tuple[str, str], ...]
    region: str
    max_stack: int = 1
    extras: tuple[Piece, ...] = ()
    distractors: int = 0


def _large(colors) -> tuple[tuple[str, str], ...]:
    return tuple((c, "large") for c in colors)


def _small(colors) -> tuple[tuple[str, str], ...]:
    return tuple((c, "small") for c in colors)


def _random_colors(rng: np.random.Generator, n: int) -> list[str]:
    """``n`` colours of ROYGBV, distinct while n ≤ 6."""
    picked = []
    while len(picked) < n:
        picked += list(rng.permutation(COLORS))
    return [str(c) for c in picked[:n]]


def _three_and_three(rng: np.random.Generator) -> tuple[tuple[str, str], ...]:
    return _large(_random_colors(rng, 3)) + _small(_random_colors(rng, 3))


RGB = ("red", "green", "blue")
RAINBOW_12 = _large(COLORS) + _small(COLORS)


def _pick_n_sort(level: int, rng: np.random.Generator) -> SceneSpec:
    """W24 Event 1: L1 3 large RGB; L2 3 large + 3 small; L3 9 random blocks, possibly two high (front)."""
    if level == 1:
        return SceneSpec(_large(RGB), "front")
    if level == 2:
        return SceneSpec(_three_and_three(rng), "front")
    n_large = int(rng.integers(3, 7))
    return SceneSpec(_large(_random_colors(rng, n_large)) + _small(_random_colors(rng, 9 - n_large)), "front", 2)


def _sort_n_stack(level: int, rng: np.random.Generator) -> SceneSpec:
    """F24+ Event 1: L1 3 large RGB; L2 3 + 3 not stacked; L3 3 + 3 possibly two high, with distractors."""
    if level == 1:
        return SceneSpec(_large(RGB), "front")
    if level == 2:
        return SceneSpec(_three_and_three(rng), "front")
    return SceneSpec(_three_and_three(rng), "front", 2, distractors=3)


def _pick_n_stack(level: int, rng: np.random.Generator) -> SceneSpec:
    """W24 Event 2, inside the tags: L1 3 large RGB; L2 3 + 3; L3 3 + 3 possibly two high."""
    if level == 1:
        return SceneSpec(_large(RGB), "inside_tags")
    return SceneSpec(_three_and_three(rng), "inside_tags", 1 if level == 2 else 2)


def _line_em_up(level: int, rng: np.random.Generator) -> SceneSpec:
    """W24 Event 3: L1 6 large ROYGBV; L2 6 large + 6 small up to four high; L3 the same with distractors."""
    if level == 1:
        return SceneSpec(_large(COLORS), "anywhere")
    return SceneSpec(RAINBOW_12, "anywhere", 4, distractors=0 if level == 2 else int(rng.integers(3, 5)))


def _stack_em_high(level: int, rng: np.random.Generator) -> SceneSpec:
    """W24 Event 4: L1 6 large; L2 6 large + 6 small up to four high; L3 6 small (up to four high) plus three
    semicircles and three arches (never stacked) coloured in rainbow order semicircle, arch, …"""
    if level == 1:
        return SceneSpec(_large(COLORS), "anywhere")
    if level == 2:
        return SceneSpec(RAINBOW_12, "anywhere", 4)
    extras = tuple(("semicircle" if i % 2 == 0 else "arch", c, "large") for i, c in enumerate(COLORS))
    return SceneSpec(_small(COLORS), "anywhere", 4, extras=extras)


def _to_the_sky(level: int, rng: np.random.Generator) -> SceneSpec:
    """Bonus: large blocks of any colours, not stacked, in front of the arm."""
    return SceneSpec(_large(_random_colors(rng, 12)), "front")


@dataclass(frozen=True)
class Event:
    """A scene family: its levels and the rule that turns (level, rng) into a ``SceneSpec``."""

    levels: tuple[int, ...]
    spec: Callable[[int, np.random.Generator], SceneSpec]


SCENES = {
    "pick_n_sort": Event((1, 2, 3), _pick_n_sort),
    "pick_n_stack": Event((1, 2, 3), _pick_n_stack),
    "line_em_up": Event((1, 2, 3), _line_em_up),
    "stack_em_high": Event((1, 2, 3), _stack_em_high),
    "to_the_sky": Event((1,), _to_the_sky),
    "sort_n_stack": Event((1, 2, 3), _sort_n_stack),
}
"""Competition scenes by name; ``make_scene`` also knows ``checkpoint`` (level = stack height)."""


CLUTTER_STREAM = 1
"""Seeds the clutter's random numbers apart from the layout's, so that clutter leaves the layout as it is."""


def scene_names() -> tuple[str, ...]:
    """Every name ``make_scene`` accepts."""
    from armlab.hardware.sim.lab_scenes import LAB_SCENES  # deferred: lab_scenes builds on this module

    return (*SCENES, "checkpoint", *LAB_SCENES)


def make_scene(name: str, level: int = 1, seed: int = 0, *, clutter: bool = False,
               touching: bool = False) -> list[SimObject]:
    """The start layout of event ``name`` at ``level`` for ``seed`` (the same seed gives the same layout), or a
    checkpoint set-up or a lab scene; ``clutter`` and ``touching`` (event layouts only) as the module says."""
    if name in SCENES:
        event = SCENES[name]
        if level not in event.levels:
            raise ValueError(f"scene {name!r} has levels {event.levels}, not {level}")
        rng = np.random.default_rng([seed, level, zlib.crc32(name.encode())])
        objects = layout(event.spec(level, rng), rng, touching=touching)
        if clutter:
            from armlab.hardware.sim.lab_scenes import edge_clutter  # deferred: lab_scenes builds on this module

            objects += edge_clutter(objects, np.random.default_rng([seed, level, zlib.crc32(name.encode()),
                                                                    CLUTTER_STREAM]))
        return objects
    if clutter or touching:
        raise ValueError(f"clutter and touching are options of the event layouts ({', '.join(SCENES)}), not of "
                         f"{name!r}")
    if name == "checkpoint":
        return checkpoint_stacks((level,))[level]
    from armlab.hardware.sim.lab_scenes import LAB_SCENES, lab_scene  # deferred: lab_scenes builds on this module

    if name in LAB_SCENES:
        return lab_scene(name, level, seed)
    raise ValueError(f"unknown scene {name!r}; choose one of {', '.join(scene_names())}")


def checkpoint_stacks(heights=CHECKPOINT_HEIGHTS) -> dict[int, list[SimObject]]:
    """The handout's checkpoint set-ups: for each height, a stack of that many large blocks (rainbow colours
    from the bottom) at each of (0, 175), (−300, −75), (300, −75) and (300, 325)."""
    scenes = {}
    for height in heights:
        objects: list[SimObject] = []
        for x, y in CHECKPOINT_SPOTS:
            pieces = [("cube", COLORS[i % len(COLORS)], "large") for i in range(height)]
            objects += _stack(pieces, x, y, 0.0, len(objects) + 1, jitter=None)
        scenes[height] = objects
    return scenes


# --- layout ----------------------------------------------------------------------------------------------------


def _columns(spec: SceneSpec, rng: np.random.Generator) -> list[list[Piece]]:
    """Group the pieces into columns: cubes pre-stacked (at least one stack when allowed), larger ones lower."""
    cubes = [("cube", c, s) for c, s in spec.cubes]
    order = rng.permutation(len(cubes))
    pool = [cubes[i] for i in order]
    columns: list[list[Piece]] = []
    while pool:
        height = 1
        if spec.max_stack > 1 and len(pool) > 1 and rng.random() < 0.5:
            height = int(rng.integers(2, min(spec.max_stack, len(pool)) + 1))
        column, pool = pool[:height], pool[height:]
        columns.append(column)
    if spec.max_stack > 1 and len(columns) > 1 and all(len(c) == 1 for c in columns):
        columns[0] += columns.pop()
    columns = [sorted(c, key=lambda p: default_dims(p[0], p[2])[0], reverse=True) for c in columns]
    distractors = [_distractor(rng) for _ in range(spec.distractors)]
    return columns + [[p] for p in spec.extras] + [[p] for p in distractors]


def _distractor(rng: np.random.Generator) -> Piece:
    """A tall small cylinder (looks like a small cube from above) or a triangle of either size."""
    kind, color = str(rng.choice(DISTRACTOR_KINDS)), str(rng.choice(COLORS))
    return kind, color, "small" if kind == "cylinder" else str(rng.choice(("small", "large")))


def _column_radius(column: list[Piece]) -> float:
    """Radius (mm) about its axis that holds every footprint of a column, stacking jitter included."""
    radius = max(SimObject(0, k, c, s, 0.0, 0.0, 0.0, 0.0, default_dims(k, s)).radius for k, c, s in column)
    return radius + (math.sqrt(2.0) * STACK_JITTER_MM if len(column) > 1 else 0.0)


def _in_region(region: str, x: float, y: float, r: float, board: BoardLayout) -> bool:
    if region == "front":
        return y - r >= 0.0
    if region == "inside_tags":
        xs, ys = [t.x for t in board.tags], [t.y for t in board.tags]
        return min(xs) + r <= x <= max(xs) - r and min(ys) + r <= y <= max(ys) - r
    if region == "anywhere":
        return True
    raise ValueError(f"unknown start region {region!r}")


def _allowed(x: float, y: float, r: float, tall: bool, region: str, board: BoardLayout) -> bool:
    """True when a column of footprint radius ``r`` at (x, y) is reachable, on the board, in ``region``, off the
    tags and clear of the mount area and of the sleeping gripper."""
    reach = math.hypot(x, y)
    if not REACH_MIN <= reach <= (REACH_MAX_TALL if tall else REACH_MAX):
        return False
    (x_min, x_max), (y_min, y_max) = board.extent_x, board.extent_y
    if not (x_min + r <= x <= x_max - r and y_min + r <= y <= y_max - r):
        return False
    if in_mount_area(x, y, margin=r + COLUMN_GAP) or not _in_region(region, x, y, r, board):
        return False
    if math.hypot(x - SLEEP_TIP_XY[0], y - SLEEP_TIP_XY[1]) < SLEEP_CLEARANCE + r:
        return False
    return all(math.hypot(x - t.x, y - t.y) >= r + t.printed_mm / math.sqrt(2.0) + TAG_CLEARANCE for t in board.tags)


def _side_by_side(columns: list[list[Piece]], rng: np.random.Generator) -> list[list[list[Piece]]]:
    """The columns in units placed together: single cubes of one size in rows of two or three (some stay
    alone), everything else alone."""
    units: list[list[list[Piece]]] = [[c] for c in columns if len(c) > 1 or c[0][0] != "cube"]
    for size in ("large", "small"):
        singles = [c for c in columns if len(c) == 1 and c[0][0] == "cube" and c[0][2] == size]
        while singles:
            n = min(len(singles), int(rng.choice((1, 2, 2, 3))))
            units.append(singles[:n])
            singles = singles[n:]
    return units


def _place_row(unit: list[list[Piece]], placed: list, spec: SceneSpec, rng: np.random.Generator,
               board: BoardLayout) -> list[tuple[float, float, float, float]]:
    """Spots (x, y, yaw, radius) for a row of single cubes side by side, each touching the next, every cube
    allowed by the rules and ``COLUMN_GAP`` from the columns ``placed``."""
    r = _column_radius(unit[0])
    kind, _, size = unit[0][0]
    pitch = default_dims(kind, size)[0] + TOUCH_GAP_MM
    for _ in range(5000):
        x, y = rng.uniform(*board.extent_x), rng.uniform(*board.extent_y)
        yaw = rng.uniform(-math.pi / 4, math.pi / 4)
        offsets = (np.arange(len(unit)) - (len(unit) - 1) / 2) * pitch
        spots = [(x + k * math.cos(yaw), y + k * math.sin(yaw), yaw, r) for k in offsets]
        if all(_allowed(sx, sy, r, False, spec.region, board)
               and all(math.hypot(sx - px, sy - py) >= r + pr + COLUMN_GAP for px, py, pr in placed)
               for sx, sy, _, _ in spots):
            return spots
    raise RuntimeError(f"no room for a row of {len(unit)} cubes in region {spec.region!r}")


def layout(spec: SceneSpec, rng: np.random.Generator, board: BoardLayout = DEFAULT_BOARD,
           touching: bool = False) -> list[SimObject]:
    """Place the columns of ``spec`` at random non-overlapping spots of ``board`` allowed by the rules; ids start
    at 1. With ``touching``, single cubes of one size go side by side in rows (module docstring)."""
    columns = _columns(spec, rng)
    placed: list[tuple[float, float, float]] = []
    objects: list[SimObject] = []
    units = _side_by_side(columns, rng) if touching else [[c] for c in columns]
    for unit in sorted(units, key=lambda u: len(u[0]), reverse=True):
        if len(unit) > 1:
            for (x, y, yaw, r), column in zip(_place_row(unit, placed, spec, rng, board), unit, strict=True):
                placed.append((x, y, r))
                objects += _stack(column, x, y, yaw, len(objects) + 1, jitter=None)
            continue
        column = unit[0]
        r = _column_radius(column)
        for _ in range(5000):
            x, y = rng.uniform(*board.extent_x), rng.uniform(*board.extent_y)
            clear = all(math.hypot(x - px, y - py) >= r + pr + COLUMN_GAP for px, py, pr in placed)
            if clear and _allowed(x, y, r, len(column) > 2, spec.region, board):
                break
        else:
            raise RuntimeError(f"no room for a column of {len(column)} in region {spec.region!r}")
        placed.append((x, y, r))
        yaw = rng.uniform(-math.pi / 4, math.pi / 4) if column[0][0] == "cube" else rng.uniform(-math.pi, math.pi)
        objects += _stack(column, x, y, yaw, len(objects) + 1, jitter=rng)
    return objects


def _stack(pieces: list[Piece], x: float, y: float, yaw: float, first_id: int, jitter) -> list[SimObject]:
    """Objects stacked bottom-up at (x, y); ``jitter`` (an rng or None) offsets the upper ones slightly."""
    objects, z = [], 0.0
    for i, (kind, color, size) in enumerate(pieces):
        dx = dy = dyaw = 0.0
        if jitter is not None and i > 0:
            dx, dy = jitter.uniform(-STACK_JITTER_MM, STACK_JITTER_MM, size=2)
            dyaw = jitter.uniform(-STACK_JITTER_RAD, STACK_JITTER_RAD)
        dims = default_dims(kind, size)
        objects.append(
            SimObject(first_id + i, kind, color, size, float(x + dx), float(y + dy), z, float(yaw + dyaw), dims)
        )
        z += dims[2]
    return objects

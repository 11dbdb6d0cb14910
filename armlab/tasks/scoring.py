"""Official scoring of the competition events from the simulated world's ground truth (mm, s).

Points follow the W24 rules (``reference/armlab.md`` §5.1) and, for Sort 'n stack, the F24 rules (§5.2):
per-block points, a time bonus when every block is done within the time limit, stack points (first block 10,
each further n·10), neatness and distractor bonuses. Autonomous runs use no clicks, so no click deductions.
The objects scored are any with the attributes of ``Piece``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from armlab.board import DEFAULT_BOARD
from armlab.tasks.layouts import RAINBOW

ON_TOP_MM = 2.0
LINE_TOLERANCE_MM = 30.0
LINE_LENGTH_MM = 300.0
TAG_RADIUS_MM = 30.0
RECTANGLE_MM = 10.0
SKY_CLASS_RECORD = 20
"""The tallest To the sky tower of large blocks the class has built."""
"""How far off the piece below (mm) a piece of an arch and semicircle stack may stand."""


class Piece(Protocol):
    """What scoring reads of an object on the board (read-only; the simulated world's objects have it): id,
    kind ("cube", "arch", "semicircle", "cylinder", "triangle", …), colour, size ("large" or "small"), the
    centre of its bottom face (x, y, z world mm), ``dims`` (dx, dy, h mm), whether it stands ``upright``, and
    its lowest and highest world z (``bottom``, ``top`` mm)."""

    @property
    def id(self) -> int: ...

    @property
    def kind(self) -> str: ...

    @property
    def color(self) -> str: ...

    @property
    def size(self) -> str: ...

    @property
    def x(self) -> float: ...

    @property
    def y(self) -> float: ...

    @property
    def z(self) -> float: ...

    @property
    def dims(self) -> tuple[float, float, float]: ...

    @property
    def upright(self) -> bool: ...

    @property
    def bottom(self) -> float: ...

    @property
    def top(self) -> float: ...


@dataclass(frozen=True)
class Score:
    """Points scored, the most the layout could score, and a line per scoring item."""

    points: int
    max_points: int
    details: tuple[str, ...] = field(default=())

    @property
    def full(self) -> bool:
        return self.points >= self.max_points


def _cubes(objects: Sequence[Piece], size=None):
    return [o for o in objects if o.kind == "cube" and o.upright and (size is None or o.size == size)]


def columns(objects: Sequence[Piece]) -> list[list[Piece]]:
    """Upright blocks grouped into columns, each bottom-up (a block on another within its footprint)."""
    cubes = sorted(_cubes(objects), key=lambda o: o.z)
    result: list[list] = []
    for cube in cubes:
        for column in result:
            top = column[-1]
            if abs(cube.bottom - top.top) < ON_TOP_MM and math.hypot(cube.x - top.x, cube.y - top.y) < top.dims[0] / 2:
                column.append(cube)
                break
        else:
            if cube.bottom < ON_TOP_MM:
                result.append([cube])
    return result


def ordered_height(column) -> int:
    """How many blocks from the bottom of ``column`` are in rainbow order (strictly increasing colours)."""
    n = 0
    for i, block in enumerate(column):
        if i and RAINBOW.index(block.color) <= RAINBOW.index(column[i - 1].color):
            break
        n += 1
    return n


def stack_points(n: int) -> int:
    """First block 10, each additional block n·10."""
    return 10 * n * (n + 1) // 2


def _time_bonus(done: bool, elapsed_s: float, limit_s: float, bonus: int) -> int:
    return bonus if done and elapsed_s <= limit_s else 0


def pick_n_sort(objects: Sequence[Piece], level: int, elapsed_s: float, limit_s: float) -> Score:
    """+30 per block in the negative half-plane on its side (small x < 0, large x > 0); +10·level in time."""
    cubes = _cubes(objects)
    good = [o for o in cubes if o.y < 0 and (o.x < 0) == (o.size == "small")]
    all_cubes = [o for o in objects if o.kind == "cube"]
    done = len(good) == len(all_cubes)
    points = 30 * len(good) + _time_bonus(done, elapsed_s, limit_s, 10 * level)
    return Score(points, 30 * len(all_cubes) + 10 * level, (f"{len(good)}/{len(all_cubes)} sorted",))


def sort_n_stack(objects: Sequence[Piece], level: int, elapsed_s: float, limit_s: float,
                 distractors_touched: bool) -> Score:
    """As Pick 'n sort; at L2/L3 each size must stand in one stack in rainbow order (red at the bottom);
    +90 at L3 when the distractors were not touched."""
    all_cubes = [o for o in objects if o.kind == "cube"]
    if level == 1:
        good = [o for o in _cubes(objects) if o.y < 0 and (o.x < 0) == (o.size == "small")]
    else:
        good = []
        for column in columns(objects):
            base = column[0]
            ordered = column[:ordered_height(column)]
            if base.y < 0 and all(o.size == base.size for o in ordered) and (base.x < 0) == (base.size == "small"):
                good += ordered
    done = len(good) == len(all_cubes)
    bonus = 90 if level == 3 and done and not distractors_touched else 0
    points = 30 * len(good) + _time_bonus(done, elapsed_s, limit_s, 10 * level) + bonus
    return Score(points, 30 * len(all_cubes) + 10 * level + (90 if level == 3 else 0),
                 (f"{len(good)}/{len(all_cubes)} sorted", f"distractor bonus {bonus}"))


def pick_n_stack(objects: Sequence[Piece], level: int, elapsed_s: float, limit_s: float) -> Score:
    """+40 per block in a stack three high standing on an AprilTag; +20·level in time."""
    all_cubes = [o for o in objects if o.kind == "cube"]
    good = 0
    for column in columns(objects):
        base = column[0]
        on_tag = any(math.hypot(base.x - t.x, base.y - t.y) < TAG_RADIUS_MM for t in DEFAULT_BOARD.tags)
        if on_tag and len(column) >= 3:
            good += len(column)
    done = good == len(all_cubes)
    points = 40 * good + _time_bonus(done, elapsed_s, limit_s, 20 * level)
    return Score(points, 40 * len(all_cubes) + 20 * level, (f"{good}/{len(all_cubes)} in stacks of three",))


def _line_score(blocks, total: int) -> tuple[int, int, str]:
    """(points, max points, note) of the upright ``blocks`` of one size meant to form one rainbow line, out of
    ``total`` blocks of that size."""
    n_max = 30 * total + 20
    if len(blocks) < 2:
        return 30 * len(blocks), n_max, "line of one"
    xy = np.array([(b.x, b.y) for b in blocks])
    centre = xy.mean(axis=0)
    _, _, vt = np.linalg.svd(xy - centre)
    direction = vt[0]
    along = (xy - centre) @ direction
    off = np.abs((xy - centre) @ np.array([-direction[1], direction[0]]))
    forward = list(np.argsort(along))
    expected = sorted((b.color for b in blocks), key=RAINBOW.index)
    matches = [sum(blocks[i].color == c for i, c in zip(seq, expected, strict=True))
               for seq in (forward, forward[::-1])]
    positions = forward if matches[0] >= matches[1] else forward[::-1]
    in_order = [blocks[i].color for i in positions] == expected
    length = float(np.ptp(along)) + max(b.dims[0] for b in blocks)
    points = 0
    for rank, i in enumerate(positions):
        right_place = blocks[i].color == expected[rank]
        points += 30 if right_place and off[i] <= LINE_TOLERANCE_MM else 10
    neat = in_order and bool(np.all(off <= LINE_TOLERANCE_MM)) and length < LINE_LENGTH_MM
    points += 20 if neat else 0
    return points, n_max, f"line of {len(blocks)}: {'neat' if neat else 'not neat'}, {length:.0f} mm"


def line_em_up(objects: Sequence[Piece], level: int, distractors_touched: bool) -> Score:
    """+30 per block in place and order (+10 if lined up but off), +20 per neat line, +100 at L3 with
    distractors left alone; L2/L3 need separate large and small lines."""
    points, max_points, details = 0, 100 if level == 3 else 0, []
    sizes = ("large",) if level == 1 else ("large", "small")
    for size in sizes:
        total = sum(o.kind == "cube" and o.size == size for o in objects)
        p, m, note = _line_score(_cubes(objects, size), total)
        points, max_points = points + p, max_points + m
        details.append(f"{size} {note}")
    perfect = points == max_points - (100 if level == 3 else 0)
    if level == 3 and perfect and not distractors_touched:
        points += 100
    return Score(points, max_points, tuple(details))


def rectangle_height(objects: Sequence[Piece]) -> int:
    """Pieces, from the board up, of the tallest arch and semicircle stack in order: a semicircle, an arch
    over it (seated on the same surface within ``ON_TOP_MM``, centred within ``RECTANGLE_MM``), the next
    semicircle on the arch, …, colours in rainbow order."""
    pieces = [o for o in objects if o.kind in ("arch", "semicircle") and o.upright]
    best = 0
    for base in (p for p in pieces if p.kind == "semicircle" and p.bottom < ON_TOP_MM):
        column = [base]
        while True:
            below = column[-1]
            kind = "arch" if below.kind == "semicircle" else "semicircle"
            level = below.bottom if kind == "arch" else below.top
            nxt = [p for p in pieces if p.kind == kind and p not in column and abs(p.bottom - level) < ON_TOP_MM
                   and math.hypot(p.x - below.x, p.y - below.y) < RECTANGLE_MM]
            if not nxt:
                break
            column.append(nxt[0])
        best = max(best, ordered_height(column))
    return best


def stack_em_high(objects: Sequence[Piece], level: int) -> Score:
    """Per stack of one size in rainbow order from red: 10 + 20 + … per block, +40 when all six stand;
    L3 also gives +100 when the three semicircles and three arches stand as one rectangle in rainbow order."""
    sizes = ("large",) if level == 1 else ("large", "small") if level == 2 else ("small",)
    points, max_points, details = 0, 0, []
    for size in sizes:
        best = 0
        for column in columns(objects):
            same = [o for o in column if o.size == size]
            if same and len(same) == len(column) and column[0].color == "red":
                best = max(best, ordered_height(column))
        points += stack_points(best) + (40 if best == 6 else 0)
        max_points += stack_points(6) + 40
        details.append(f"{size} stack of {best}")
    if level == 3:
        pieces = sum(o.kind in ("arch", "semicircle") for o in objects)
        height = rectangle_height(objects)
        points += 100 if pieces and height == pieces else 0
        max_points += 100
        details.append(f"rectangle of {height}/{pieces} arches and semicircles")
    return Score(points, max_points, tuple(details))


def to_the_sky(objects: Sequence[Piece], limit_blocks: int, goal_blocks: int) -> Score:
    """First block 10, each additional n·10, for the tallest column; the maximum is the tower of ``goal_blocks``
    the station builds by carrying a pile onto it. The details also give the tower against the goal, the arm's
    top-placement limit and the class record, and under the later terms' tables."""
    best = max((len(c) for c in columns(objects)), default=0)
    return Score(stack_points(best), stack_points(goal_blocks), (
        f"tower of {best} (goal {goal_blocks}, top-placement limit {limit_blocks}, class record {SKY_CLASS_RECORD})",
        f"F24 table 50·e^(0.15N): {sky_exponential_points(best)}",
        f"W25 table 30 each for the first 8, then 50: {sky_linear_points(best)}",
    ))


def sky_exponential_points(n: int) -> int:
    """To the sky under the F24 table: 50·e^(0.15·N) rounded to 10 (0 for no tower)."""
    return 10 * round(5.0 * math.exp(0.15 * n)) if n else 0


def sky_linear_points(n: int) -> int:
    """To the sky under the W25 table: 30 for each of the first 8 blocks, 50 for each further one."""
    return 30 * min(n, 8) + 50 * max(n - 8, 0)


def tower_from_points(points: int) -> int:
    """The tower (blocks) that scores ``points`` by ``stack_points``."""
    return round((math.sqrt(1.0 + 8.0 * points / 10.0) - 1.0) / 2.0)

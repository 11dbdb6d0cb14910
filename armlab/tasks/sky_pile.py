"""To the sky past the arm's top-placement reach: a second pile built far out, its base block gripped level (the
gripper horizontal), the pile lifted whole and set on the tower (world frame, mm, rad, s).

The split comes from the IK. The tower is as high as a base block can still be set on it with the gripper level;
the pile stands ``PILE_REACH_MM`` from the waist axis, where its base can be gripped level on the board, and is
as high as the goal asks (no higher than a block can be set on it from above there). The pile's heading about the
waist axis is far from the tower's, so the arm working at one never reaches across the other.

The level grip carries its own arm error: along the reach, neither the fingers (which close across it) nor the
top-down correction take it up. So before the pile is built, its first block is carried alone the same way onto
the tower, and where the camera sees it land is taken off the pile's set-down (``LevelOffset``). Under the
pile's weight the arm sags and tips the gripper down, leaning the pile out: just off the board the camera sees
how far its top has moved (``pile_tilt``) and the rest of the carry tips the gripper back as much. The carry
moves slowly (``CARRY_MOVE_S`` a leg, a quarter of it speeding up and a quarter slowing down), far below the
acceleration g·(w/2)/(h/2) that tips a pile of width w and height h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import UnreachableError
from armlab.kinematics.ik import solve_ik
from armlab.kinematics.transforms import wrap_angle
from armlab.planning.approach import LOOK
from armlab.planning.motion import move_to, set_gripper
from armlab.planning.planner import GRASP_TOLERANCE_MM, Planner
from armlab.planning.scene import Scene
from armlab.station.routines import Routine, Say

EDGE = CUBE_EDGE_MM["large"]
PILE_REACH_MM = 350.0
"""How far from the waist axis the pile stands (mm): its base can be gripped level on the board from there."""
PILE_HEADINGS = tuple(math.radians(a) for a in (150.0, 30.0, 145.0, 35.0, 155.0, 25.0, 140.0, 40.0))
"""Headings (rad, about the waist axis from +x) the pile may stand at, in order of preference: not so far round
that the camera, looking down on the middle of the board, sees a tall pile's top too much from the side to
tell it from an arch."""
SEPARATION = math.radians(50.0)
"""Least angle (rad) about the waist axis between the pile and the tower."""
BOARD_MARGIN_MM = 40.0
"""The pile's spot stays this far inside the board's edges (mm)."""
PILE_CLEARANCE_MM = 80.0
"""No other block may stand this close to the pile's spot (mm)."""
GOAL_BLOCKS = 22
"""How many blocks the tower and the pile make together: past the class record of 20, with one to spare."""
GRIP_ABOVE_MM = 6.0
"""The level grip holds the base block this far above its middle (mm): the arm sags under the pile, and the
fingers must stay off the board."""
REACH_IN_MM = 40.0
"""The fingers come down this far short of the pile (mm, along the reach) and then slide onto its base block."""
APPROACH_Z_MM = 250.0
TURN_REACH_MM = 150.0
"""The level gripper turns toward the pile this far from the waist axis and this high (mm)."""
LIFT_MM = 20.0
"""The pile is first raised straight up this far (mm), off the board."""
RISE_STEP_MM = 10.0
"""Step (mm) by which the height the pile rises to at its spot comes down when the level grip cannot reach it."""
TURN_AT_REACH_MM = 200.0
"""The pile is drawn in to this far from the waist axis before it turns toward the tower (mm)."""
ABOVE_TOWER_MM = 30.0
"""The pile's base passes this far above the tower's top (mm): more than the arm sags under the pile (about
15 mm for a dozen blocks on the simulated arm) ..."""
SET_DOWN_MM = 1.0
"""... and is let go this far above it."""
WITHDRAW_MM = 80.0
"""After letting go the fingers draw back this far along the reach (mm), off the base block."""
CARRY_MOVE_S = 4.0
"""Each leg of a carry takes at least this long (s)."""
SCATTER_MM = 300.0
LOW_MM = 2.5 * EDGE
"""A pile that tipped lies within ``SCATTER_MM`` of the tower, no higher than ``LOW_MM`` (mm)."""
TILT_SEEN_MM = 60.0
"""The top of a lifted pile is looked for this close (mm) to where it was seen before the lift."""
LANDED_MM = 30.0
"""A carried block is looked for this close (mm) to where it was set."""


@dataclass(frozen=True)
class Split:
    """How many blocks go into the tower and into the pile at ``pile_spot`` (x, y mm)."""

    tower: int
    pile: int
    pile_spot: tuple[float, float]


@dataclass(frozen=True)
class LevelOffset:
    """Where a block carried level lands (x, y mm) less where it was sent: taken off later level set-downs."""

    dx: float = 0.0
    dy: float = 0.0


def level_joints(x: float, y: float, z: float, current=None, pitch: float = 0.0) -> np.ndarray | None:
    """Joints (rad) with the tip at (x, y, z) mm, the gripper level along the reach (or tipped down by
    ``pitch`` rad) and the fingers closing across it, solved near ``current``; None when out of reach."""
    result = solve_ik((x, y, z), pitch, 0.0, current=current)
    return result.best if result.ok else None


def along(spot, reach: float) -> tuple[float, float]:
    """The point ``reach`` mm from the waist axis on the heading of ``spot`` (x, y mm)."""
    heading = math.atan2(spot[1], spot[0])
    return reach * math.cos(heading), reach * math.sin(heading)


def _grip_stops(pile) -> list[tuple[float, float, float]]:
    """The tip's stops (x, y, z mm) to the level grip of the base block at ``pile`` (x, y mm)."""
    r = math.hypot(*pile)
    short = along(pile, r - REACH_IN_MM)
    return [(*along(pile, TURN_REACH_MM), APPROACH_Z_MM), (*short, APPROACH_Z_MM), (*short, EDGE / 2 + GRIP_ABOVE_MM),
            (*pile, EDGE / 2 + GRIP_ABOVE_MM)]


def _carry_stops(pile, tower, tower_blocks: int) -> list[tuple[float, float, float]]:
    """The tip's stops (x, y, z mm) from the gripped base at ``pile`` to its set-down on a tower of
    ``tower_blocks`` at ``tower`` (x, y mm): up off the board, up as high as the tower's top or as the level grip
    reaches there, drawn in, up over the tower's height, turned over the tower, down onto it."""
    grip_z = EDGE / 2 + GRIP_ABOVE_MM
    over = tower_blocks * EDGE + grip_z + ABOVE_TOWER_MM
    high = next((z for z in np.arange(over, grip_z + LIFT_MM, -RISE_STEP_MM) if level_joints(*pile, z) is not None),
                grip_z + LIFT_MM)
    inner = along(pile, TURN_AT_REACH_MM)
    return [(*pile, grip_z + LIFT_MM), (*pile, float(high)), (*inner, over), (*tower, over),
            (*tower, tower_blocks * EDGE + grip_z + SET_DOWN_MM)]


def reachable(stops) -> bool:
    """Whether every stop (x, y, z mm) is reachable with the gripper level."""
    return all(level_joints(*stop) is not None for stop in stops)


def plan_split(tower: tuple[float, float], pile_spot: tuple[float, float], pile_limit: int) -> Split | None:
    """The tallest tower on which a base block from ``pile_spot`` can be set with a level grip, and a pile making
    ``GOAL_BLOCKS`` with it, at most ``pile_limit`` (the pile the arm can build from above at ``pile_spot``); None
    when the base cannot be gripped level there or no such pile makes the goal."""
    if not reachable(_grip_stops(pile_spot)):
        return None
    for blocks in range(GOAL_BLOCKS - 1, 1, -1):
        if reachable(_carry_stops(pile_spot, tower, blocks)):
            pile = GOAL_BLOCKS - blocks
            return Split(blocks, pile, pile_spot) if pile <= pile_limit else None
    return None


def _on_board(x: float, y: float, board) -> bool:
    (x_min, x_max), (y_min, y_max), m = board.extent_x, board.extent_y, BOARD_MARGIN_MM
    return x_min + m <= x <= x_max - m and y_min + m <= y <= y_max - m


def split_for(scene: Scene, tower: tuple[float, float], board, limit_at) -> Split | None:
    """The split for a tower at ``tower`` (mm) with the pile at ``PILE_REACH_MM`` on one of ``PILE_HEADINGS``
    that lies on ``board`` and ``SEPARATION`` round from the tower: the one with the fewest blocks and objects
    ``scene`` holds within ``PILE_CLEARANCE_MM`` (the tower takes those blocks first), the first in order among
    equals; ``limit_at(x, y)`` is the tower the arm can build from above at (x, y) mm. None when there is no such
    spot."""
    heading = math.atan2(tower[1], tower[0])
    spots = [(PILE_REACH_MM * math.cos(a), PILE_REACH_MM * math.sin(a)) for a in PILE_HEADINGS
             if abs(wrap_angle(a - heading)) >= SEPARATION]
    splits = [split for spot in spots if _on_board(*spot, board)
              and (split := plan_split(tower, spot, limit_at(*spot))) is not None]
    return min(splits, key=lambda split: len(near_pile(scene, split.pile_spot)), default=None)


def near_pile(scene: Scene, spot) -> list:
    """The blocks and objects ``scene`` holds within ``PILE_CLEARANCE_MM`` of the pile's ``spot`` (x, y mm)."""
    return [t for t in (*scene.blocks, *scene.distractors)
            if math.hypot(t.x - spot[0], t.y - spot[1]) < PILE_CLEARANCE_MM]


def count_around(scene: Scene, spots) -> int:
    """How many blocks and objects ``scene`` holds lying low (``LOW_MM``) round each of ``spots`` (x, y mm),
    between a block's width and ``SCATTER_MM`` from it: where the blocks of a pile that tipped come to lie."""
    return sum(t.z < LOW_MM and EDGE < math.hypot(t.x - x, t.y - y) < SCATTER_MM
               for x, y in spots for t in (*scene.blocks, *scene.distractors))


def _solve(stops, current, pitch: float = 0.0) -> list[np.ndarray]:
    """Joints (rad) for each of ``stops`` (x, y, z mm) with the gripper tipped down ``pitch`` rad from level,
    each solved near the one before. Raises UnreachableError (before anything moves)."""
    poses, q = [], current
    for stop in stops:
        q = level_joints(*stop, q, pitch)
        if q is None:
            raise UnreachableError(f"cannot reach ({stop[0]:.0f}, {stop[1]:.0f}, {stop[2]:.0f}) mm with the "
                                   "gripper level; nothing moved")
        poses.append(q)
    return poses


def pile_tilt(seen, base: tuple[float, float], top_before: tuple[float, float], top_z: float) -> float | None:
    """How far (rad) the held pile leans out along the reach since it stood on the board, from where its top
    is ``seen`` now (detections, the arm in view: the highest block or object near where it was; a leaning top
    face may not read as a block's) against ``top_before`` (x, y mm) and the top's height ``top_z`` (mm) over
    the grip at ``base`` (x, y mm); None when its top is not seen."""
    heading = math.atan2(base[1], base[0])
    tops = [t for t in (*seen.blocks, *seen.distractors)
            if math.hypot(t.x - top_before[0], t.y - top_before[1]) < TILT_SEEN_MM]
    if not tops or top_z <= 0.0:
        return None
    top = max(tops, key=lambda b: b.z)
    out = (top.x - top_before[0]) * math.cos(heading) + (top.y - top_before[1]) * math.sin(heading)
    return math.atan2(out, top_z)


def carry(planner: Planner, base: tuple[float, float], riders: int, tower: tuple[float, float],
          tower_blocks: int, offset: LevelOffset = LevelOffset(), top_before: tuple[float, float] | None = None
          ) -> Routine:
    """Grip the block at ``base`` (x, y mm, as seen) level, lift it with the ``riders`` blocks on it (whose top
    was seen at ``top_before``) and set it on the tower of ``tower_blocks`` whose top is seen at ``tower`` (mm),
    ``offset`` taken off; then let go and draw back. Just off the board the camera sees how far the arm, sagging
    under the pile, leans it out, and the rest of the carry tips the gripper back by as much. Nothing moves when a
    stop is out of reach. Returns where the tip was sent over the tower (x, y mm), or None when the fingers
    closed on nothing (they open and draw back first)."""
    parts = planner.parts
    target = (tower[0] - offset.dx, tower[1] - offset.dy)
    carry_stops = _carry_stops(base, target, tower_blocks)
    grip = _solve(_grip_stops(base), None)
    lift = _solve(carry_stops, grip[-1])
    yield from set_gripper(parts, "open")
    at_look = np.array(LOOK)
    at_look[0] = grip[0][0]
    yield from move_to(parts, at_look, planner.settings.travel_speed)  # turn at the look pose, clear of both
    for q in grip:
        yield from move_to(parts, q, min_time=CARRY_MOVE_S / 2)
    yield from set_gripper(parts, "closed", 0.0)
    if not parts.arm.grasp_confirmed(EDGE - GRASP_TOLERANCE_MM, EDGE + GRASP_TOLERANCE_MM):
        yield from set_gripper(parts, "open")
        for q in reversed(grip[1:-1]):
            yield from move_to(parts, q, min_time=CARRY_MOVE_S / 2)
        return None
    for seen in [b for b in planner.scene.blocks if math.hypot(b.x - base[0], b.y - base[1]) < EDGE]:
        planner.scene.forget(seen)  # lifted: not hidden where it stood
    yield from move_to(parts, lift[0], min_time=CARRY_MOVE_S)
    if riders and top_before is not None:
        top_z = riders * EDGE + EDGE / 2 - GRIP_ABOVE_MM
        tilt = pile_tilt((yield from planner.detect_in_place()), base, top_before, top_z)
        if tilt is not None:
            yield Say(f"To the sky: the arm leans the pile {math.degrees(tilt):+.1f}° out; tipping the gripper back")
            lift = [lift[0], *_solve(carry_stops, lift[0], -tilt)]
    if riders:
        yield Say(f"To the sky: lifting the pile of {riders + 1} onto the tower of {tower_blocks}")
    for q in lift[1:]:
        yield from move_to(parts, q, min_time=CARRY_MOVE_S)
    yield from set_gripper(parts, "open")
    back = level_joints(*along(target, math.hypot(*target) - WITHDRAW_MM), carry_stops[-1][2], lift[-1])
    if back is not None:
        yield from move_to(parts, back, min_time=CARRY_MOVE_S / 2)
    return target


def landed(scene: Scene, sent: tuple[float, float], tower_blocks: int) -> LevelOffset | None:
    """Where a single block carried level onto a tower of ``tower_blocks`` was seen to land, less where the tip
    was ``sent`` (x, y mm); None when it is not seen on top of the tower."""
    top = scene.block_at(*sent, radius=LANDED_MM)
    if top is None or round(top.z / EDGE) != tower_blocks + 1:
        return None
    return LevelOffset(top.x - sent[0], top.y - sent[1])


def pile_arrived(scene: Scene, pile: tuple[float, float], tower: tuple[float, float], tower_blocks: int,
                 pile_blocks: int, around_before: int) -> bool:
    """Whether, as ``scene`` now holds it, the pile of ``pile_blocks`` from ``pile`` (x, y mm) stands on the tower
    of ``tower_blocks`` at ``tower``: its spot is bare, and the tower is seen as high as the two together or, as
    the camera cannot see so high a top (it comes too near the lens, and the tower may not be seen at all), no
    more blocks or objects are seen lying round the two spots than ``around_before`` (nothing fell)."""
    if scene.surface_at(*pile, radius=EDGE / 2) > EDGE / 2:
        return False
    seen = round(scene.surface_at(*tower, radius=EDGE / 2) / EDGE)
    return seen >= tower_blocks + pile_blocks - 1 or count_around(scene, (tower, pile)) <= around_before

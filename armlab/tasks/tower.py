"""To the sky's tower (world frame, mm; clock s): large blocks stacked at a tower spot as high as the arm can
set them from above (``tower_limit``, from the IK), and past that a pile built far round and carried onto the
tower (``sky_pile``). Blocks are fed by a team member (the workcell's hand in simulation) onto feed spots clear
of the columns; none is taken from beside a column or from behind a tall one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cache

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import ArmLabError, RouteBlockedError, UnreachableError
from armlab.kinematics.geometry import HOME
from armlab.planning.approach import GRASP_DEPTH_MM, RELEASE_CLEARANCE_MM, straight_approach
from armlab.planning.planner import Planner
from armlab.planning.scene import Scene
from armlab.station.routines import Routine, Say, Sleep
from armlab.tasks import sky_pile
from armlab.tasks.arrange import recover
from armlab.tasks.layouts import buffer_spots

TOWER_SPOT = (0.0, 200.0)
"""Where To the sky builds its tower (mm) when it is clear: close enough in for the highest placement."""
TOWER_SPOTS = (TOWER_SPOT, (-100.0, 180.0), (100.0, 180.0), (-150.0, 150.0), (150.0, 150.0))
"""Tower spots in order of preference (mm); none straight in front of the look pose, whose arm would hide a
tall tower's top from the camera."""
TOWER_CLEARANCE_MM = 100.0
"""No other block may stand this close to the tower (fingers grasping it would knock the tower)."""
FEED_SPOTS = ((-150.0, 150.0), (150.0, 150.0), (-200.0, 250.0), (200.0, 250.0))
"""Where a team member sets down the next block for To the sky (mm)."""
REACHING_IN_MM = 50.0
"""Something seen standing higher than this over the board while To the sky waits for a block is a hand
setting it down (the blocks fed lie single, 38 mm high); the arm waits for it to go."""
FEED_WAIT_S = 20.0
FEED_LOOK_S = 0.5
"""How long (s) To the sky waits for a block set down for it to be seen with the hand gone, looking every
``FEED_LOOK_S``."""
SHADOW_HEIGHT_MM = 4 * CUBE_EDGE_MM["large"]
SHADOW_MM = 80.0
"""To the sky takes no block from behind a column taller than ``SHADOW_HEIGHT_MM`` (seen from the waist axis)
within ``SHADOW_MM`` of the line to it."""
SKY_SAFE_HEIGHT = 8
"""From this many blocks up, To the sky stops at the first placement that goes wrong rather than risk the tower
(the final tower is what scores); a way refused before anything moved is no risk: the block is set aside."""
SKY_RETRIES = 3
"""Placements To the sky may fail (and be retried) before it gives up; blocks the tower cuts off are skipped
without counting."""


@cache
def tower_limit(x: float = TOWER_SPOT[0], y: float = TOWER_SPOT[1]) -> int:
    """Blocks in the highest tower the arm can build at (x, y): one more than the tallest tower whose top a
    large block can still be set on by any pitch from straight down to horizontal (IK)."""
    hold = CUBE_EDGE_MM["large"] - GRASP_DEPTH_MM["large"] + RELEASE_CLEARANCE_MM
    n = 0
    while True:
        try:
            straight_approach(x, y, (n + 1) * CUBE_EDGE_MM["large"] + hold, math.atan2(y, x) + math.pi / 2, HOME)
        except UnreachableError:
            return n + 1
        n += 1


def _behind(scene: Scene, spot, columns) -> bool:
    """Whether one of the ``columns`` (x, y, radius mm) seen taller than ``SHADOW_HEIGHT_MM`` stands between
    the waist axis and ``spot`` (x, y mm), within ``SHADOW_MM`` of the line to it: the gripper reaching past it,
    tilted, would touch it with the back of its fingers."""
    sx, sy = spot
    reach = math.hypot(sx, sy)
    return any(scene.surface_at(x, y) > SHADOW_HEIGHT_MM and (x * sx + y * sy) / reach < reach
               and abs(x * sy - y * sx) / reach < SHADOW_MM for x, y, _ in columns)


def _clear_of(columns, x: float, y: float) -> bool:
    """Whether (x, y) mm lies outside every one of the ``columns`` (x, y, clearance radius mm)."""
    return all(math.hypot(x - cx, y - cy) > r for cx, cy, r in columns)


def _usable(planner: Planner, columns, blocked) -> list:
    """Large blocks seen clear of the ``columns`` (x, y, radius mm: fingers taking them would knock a column),
    not behind a tall one (``_behind``) and not at one of the ``blocked`` spots (x, y mm) a column cuts off."""
    return [b for b in planner.scene.blocks if b.size == "large"
            and _clear_of(columns, b.x, b.y)
            and not _behind(planner.scene, (b.x, b.y), columns)
            and all(math.hypot(b.x - x, b.y - y) > 20 for x, y in blocked)]


def _feed(station, scene: Scene, columns, hand: bool = False) -> Routine:
    """Have the next large block set down on a spot of ``FEED_SPOTS`` free in ``scene`` (and clear of the
    ``columns`` and not behind one, where it could not be used): in simulation by the workcell's team member
    (``feed_block``; with ``hand``, under a hand that reaches in and withdraws), otherwise by asking the user."""
    usable = [(x, y) for x, y in FEED_SPOTS if not _behind(scene, (x, y), columns)
              and _clear_of(columns, x, y)]
    spot = scene.free_spot("large", usable or FEED_SPOTS)
    feed_block = getattr(station.workcell, "feed_block", None)
    if feed_block is None:
        yield Say(f"To the sky: set a large block down at x = {spot[0]:.0f}, y = {spot[1]:.0f} mm")
    else:
        feed_block(spot, hand)


def _tower_spot(planner: Planner) -> tuple[float, float]:
    """The first tower spot with no block or object seen within TOWER_CLEARANCE_MM."""
    things = [(b.x, b.y) for b in planner.scene.blocks] + [(d.x, d.y) for d in planner.scene.distractors]
    for x, y in TOWER_SPOTS:
        if all(math.hypot(x - tx, y - ty) > TOWER_CLEARANCE_MM for tx, ty in things):
            return x, y
    return TOWER_SPOT


def _fed_block(station, planner: Planner, columns, blocked) -> Routine:
    """Look until a block set down for a column is seen and nothing reaches over the board any more (a team
    member's hand: anything seen standing higher than ``REACHING_IN_MM`` away from the ``columns``, whose own
    sides can read as pieces), for up to ``FEED_WAIT_S``; returns the usable blocks then (none when the time is
    up)."""
    waited_until = station.clock.now() + FEED_WAIT_S
    while True:
        seen = yield from planner.look()
        loose = _usable(planner, columns, blocked)
        reaching = [d for d in seen.distractors if d.z > REACHING_IN_MM
                    and _clear_of(columns, d.x, d.y)]
        if (loose and not reaching) or station.clock.now() > waited_until:
            return loose if not reaching else []
        yield Say("To the sky: waiting for the hand to leave the board" if reaching
                  else "To the sky: waiting for the next block")
        yield Sleep(FEED_LOOK_S)


@dataclass
class _SkyRun:
    """What the columns of one To the sky run share: the station and planner, spare spots, the deadline (s),
    whether a hand feeds the blocks, the columns (x, y, clearance mm), the spots cut off and the failures."""

    station: object
    planner: Planner
    spare: list
    deadline: float
    hand: bool
    columns: list
    blocked: list = field(default_factory=list)
    failures: int = 0


@dataclass(frozen=True)
class _Built:
    """A column built by ``_build``: its height (blocks), where it stands (x, y mm: its top as seen), where its
    first block was seen (x, y mm, None when it had one already), the status, and whether it reached the goal."""

    height: int
    spot: tuple[float, float]
    base: tuple[float, float] | None
    status: str
    done: bool


def _next_block(loose, spot, first_from):
    """The block of ``loose`` to stack next at ``spot`` (x, y mm): one within ``first_from`` (x, y, radius mm,
    or None) if any, the farthest from ``spot`` among them (the fingers keep furthest from the column)."""
    def order(b) -> tuple[bool, float]:
        first = first_from is not None and math.dist((b.x, b.y), first_from[:2]) < first_from[2]
        return first, math.hypot(b.x - spot[0], b.y - spot[1])

    return max(loose, key=order)


def _build(run: _SkyRun, name: str, spot: tuple[float, float], goal: int, first_from=None, height: int = 0
           ) -> Routine:
    """Stack large blocks at ``spot`` (mm) up to ``goal`` high on a column known to be ``height`` high, from
    blocks seen (and fed) clear of every column, those within ``first_from`` (x, y, radius mm) first and then
    the farthest; each round starts from what the camera saw last (after the placement, or the recovery).
    Nothing more is put on a column the camera sees lower than it was. Returns ``_Built``."""
    planner, base = run.planner, None

    def built(status: str, done: bool = False) -> _Built:
        return _Built(height, spot, base, status, done)

    while run.failures <= SKY_RETRIES:
        if run.station.clock.now() > run.deadline:
            return built(f"time is up with a {name} of {height}")
        top = planner.scene.block_at(*spot, radius=30.0)
        if top is not None and height:
            spot = (top.x, top.y)  # follow the column where it stands
        seen = round(planner.scene.surface_at(*spot, radius=20.0) / CUBE_EDGE_MM["large"])
        if seen < height - 1:
            return built(f"{name} of {height} blocks: the camera now sees {seen}, so nothing more is put on it")
        height = seen
        if height >= goal:
            return built(f"{name} of {height} blocks", True)
        loose = _usable(planner, run.columns, run.blocked)
        if not loose:
            yield from _feed(run.station, planner.scene, run.columns, run.hand)
            loose = yield from _fed_block(run.station, planner, run.columns, run.blocked)
        if not loose:
            return built(f"{name} of {height}: no more blocks")
        block = _next_block(loose, spot, first_from)
        yield Say(f"To the sky: {name} block {height + 1} of {goal}")
        try:
            placed = yield from planner.transfer(block, *spot, height * CUBE_EDGE_MM["large"], spare_spots=run.spare)
            if height == 0:
                base = (placed.x, placed.y)
        except ArmLabError as error:
            yield Say(f"To the sky: {error}; going on")
            refused = isinstance(error, RouteBlockedError)  # nothing moved
            if refused and planner.held is None:
                run.blocked.append((block.x, block.y))  # the column stands in its way: use the others
            else:
                run.failures += 1
            yield from recover(planner, run.spare)
            if not refused and height >= SKY_SAFE_HEIGHT:
                return built(f"{name} of {height} blocks: stopped after a placement went wrong, before risking it")
    return built(f"{name} of {height} blocks; {run.failures} placements went wrong")


def _rehearse(run: _SkyRun, split: sky_pile.Split, tower: _Built) -> Routine:
    """Carry the pile's first block alone, level, onto the tower one short of its height in ``split``; returns the
    tower then and the ``LevelOffset`` learned, or None when the block was not seen on the tower."""
    first = yield from _build(run, "pile", split.pile_spot, 1)
    if not first.done or first.base is None:
        return tower, None
    yield Say("To the sky: carrying one block level onto the tower, to learn where a level carry lands")
    sent = yield from sky_pile.carry(run.planner, first.base, 0, tower.spot, tower.height)
    yield from run.planner.look()
    offset = None if sent is None else sky_pile.landed(run.planner.scene, sent, tower.height)
    if offset is None:
        return tower, None
    yield Say(f"To the sky: the level carry lands {offset.dx:+.0f}, {offset.dy:+.0f} mm off; taking that off")
    return _Built(tower.height + 1, (sent[0] + offset.dx, sent[1] + offset.dy), None, tower.status, True), offset


def _pile_on_tower(run: _SkyRun, split: sky_pile.Split, tower_spot: tuple[float, float]) -> Routine:
    """Build the tower one short of ``split.tower``, learn the level carry with one block, build the pile and
    lift it onto the tower; returns the tower as built, ``done`` when the pile arrived whole (otherwise the plain
    tower goes on from what stands then)."""
    pile_column = (*split.pile_spot, sky_pile.PILE_CLEARANCE_MM)
    tower = yield from _build(run, "tower", tower_spot, split.tower - 1, first_from=pile_column)
    if not tower.done:
        return tower
    run.columns.append(pile_column)
    tower, offset = yield from _rehearse(run, split, tower)
    if offset is None:
        yield Say("To the sky: the level carry did not arrive; building the plain tower on")
        return replace(tower, done=False)
    pile = yield from _build(run, "pile", split.pile_spot, split.pile)
    if not pile.done or pile.base is None:
        return replace(tower, done=False)
    planner = run.planner
    around = sky_pile.count_around(planner.scene, (tower.spot, pile.spot))
    sent = yield from sky_pile.carry(planner, pile.base, pile.height - 1, tower.spot, tower.height, offset,
                                     pile.spot)
    yield from planner.look()
    scene = planner.scene
    if sent is not None and sky_pile.pile_arrived(scene, pile.spot, tower.spot, tower.height, pile.height, around):
        total = tower.height + pile.height
        return _Built(total, tower.spot, None, f"tower of {total} blocks: a pile of {pile.height} set on a tower of "
                      f"{tower.height}", True)
    yield Say(f"To the sky: the pile did not arrive whole (the camera sees the tower "
              f"{round(scene.surface_at(*tower.spot, radius=sky_pile.EDGE / 2) / sky_pile.EDGE)} high, "
              f"{sky_pile.count_around(scene, (tower.spot, pile.spot))} things lying round it and the pile's spot "
              f"against {around} before, and "
              f"{scene.surface_at(*pile.spot, radius=sky_pile.EDGE / 2):.0f} mm at the pile's spot); building the "
              "plain tower on")
    return replace(tower, done=False)


def build_tower(station, planner: Planner, deadline: float, hand: bool = True) -> Routine:
    """As high a tower of large blocks as the arm can reach by the clock's ``deadline`` (s), with ``planner``
    after its first look, and past that: a tower as high as a base block can be set on it level, a second pile
    far out, and the pile lifted whole by its base onto the tower (``sky_pile``); the plain tower when there is
    no room for the pile or a carry fails. Blocks are never taken from next to a column. ``hand``: in simulation
    the fed blocks are set down by a hand (``_feed``), and the arm waits for it to leave the board. Returns the
    status."""
    tower = _tower_spot(planner)
    split = sky_pile.split_for(planner.scene, tower, station.board, tower_limit)
    columns = [(*tower, TOWER_CLEARANCE_MM)]
    keep = columns + ([(*split.pile_spot, sky_pile.PILE_CLEARANCE_MM)] if split is not None else [])
    planner.scene.reserved.extend(keep)
    run = _SkyRun(station, planner, buffer_spots(keep_out=keep), deadline, hand, columns)
    if split is not None:
        built = yield from _pile_on_tower(run, split, tower)
        if built.done:
            return built.status
        return (yield from _build(run, "tower", built.spot, tower_limit(*built.spot), height=built.height)).status
    return (yield from _build(run, "tower", tower, tower_limit(*tower))).status

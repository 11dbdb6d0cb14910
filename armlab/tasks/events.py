"""The competition events: official rules, levels and time limits, each as a step routine ``routine(station,
level)``, and ``score`` from the final objects on the board (``scoring.Piece``; world frame, mm; clock s).

Every event starts with a look; ordered events (stacks and lines in rainbow order) first take pre-stacked
blocks apart so that every colour is seen, then fill their target slots (``arrange``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from armlab.planning.planner import Planner, PlannerParts
from armlab.station.routines import Routine
from armlab.tasks import scoring, sky_pile
from armlab.tasks.arrange import arrange, unstack
from armlab.tasks.layouts import RAINBOW, SORT_LARGE, SORT_SMALL, Slot, buffer_spots, line, rainbow, stack
from armlab.tasks.rectangle import build_rectangle
from armlab.tasks.tower import build_tower, tower_limit

STACK_SPOTS = ((-150.0, 230.0), (150.0, 230.0), (0.0, 250.0), (-200.0, 150.0), (200.0, 150.0))
"""Where Stack 'em high builds its stacks (mm), large on the first clear one, small on the next."""
STACK_CLEARANCE_MM = 60.0
"""How far (mm) a stack's spot should be from every distractor's centre."""
RECTANGLE_CLEARANCE_MM = 90.0
"""How far (mm) the arch and semicircle rectangle's spot should be from every other piece's centre: two arches
turned any way, 64 mm long, reach 74 mm. At level 3 the six-high small stack keeps as far from the pieces still
to be picked: in the image it leans ~25 mm outward and its blurred depth edges reach what stands beside it."""
LINE_FINGERS = math.pi / 2
"""Finger axis (rad) while placing into a line along x: across the line, clear of the neighbours."""
LINE_PRECISION_MM = 4.0
"""How close to its slot a block in a line is set (mm): the gap to its neighbours is 10 mm."""
LINE_SHIFTS = (0.0, -30.0, 30.0, -60.0, 60.0)
"""Sideways shifts (mm) a line may take, after its other rows, to keep clear of distractors."""
LINE_CLEARANCE_MM = 50.0
"""How far (mm) every slot of a line should stand from a distractor's centre."""


@dataclass(frozen=True)
class LineSpec:
    """Where a Line 'em up line may go (mm): its rows in order of preference, first slot x, pitch, block size,
    and the radius round its centre kept free of set-aside blocks."""

    rows: tuple[float, ...]
    x0: float
    pitch: float
    size: str
    keep_mm: float


LARGE_LINE = LineSpec((320.0, 340.0, 300.0), -120.0, 48.0, "large", 170.0)
SMALL_LINE = LineSpec((220.0, 200.0, 240.0, 180.0), -105.0, 42.0, "small", 160.0)


@dataclass(frozen=True)
class Event:
    """One competition event: title, levels, time limit (s), its routine(station, level) and its rules in one
    line for people (``reference/armlab.md`` §5)."""

    title: str
    levels: tuple[int, ...]
    time_limit_s: float
    routine: Callable[[object, int], Routine]
    rules: str


def _seen(planner: Planner, size: str) -> list[str]:
    return [b.color for b in planner.scene.blocks if b.size == size]


def _begin(station) -> Routine:
    """A fresh planner for one event (nothing seen, held or learned yet) after its first look, and the clock's
    time then (s)."""
    planner = Planner(PlannerParts.of(station))
    yield from planner.look()
    return planner, station.clock.now()


def _sort(station, level: int, stacked: bool, limit: float) -> Routine:
    planner, start = yield from _begin(station)
    spare = buffer_spots(keep_out=[(x, y, 40.0) for x, y in SORT_LARGE + SORT_SMALL])
    spare = [(x, y) for x, y in spare if y > 40.0]
    if not stacked:
        slots = [Slot(x, y, "large") for x, y in SORT_LARGE] + [Slot(x, y, "small") for x, y in SORT_SMALL]
        status = ""
        for _ in range(3):  # hidden blocks show up once the ones on them are gone
            status = yield from arrange(planner, slots, spare, start + limit, confirm=False)
            if not [b for b in planner.scene.blocks if b.y > 0]:
                break
        return status
    yield from unstack(planner, spare, start + limit)
    slots = (stack(200.0, -90.0, "large", rainbow(_seen(planner, "large")))
             + stack(-200.0, -90.0, "small", rainbow(_seen(planner, "small"))))
    return (yield from arrange(planner, slots, spare, start + limit))


def pick_n_sort(station, level: int) -> Routine:
    """Small blocks to the left, large to the right, into the negative half-plane (W24 Event 1)."""
    return (yield from _sort(station, level, False, EVENTS["pick_n_sort"].time_limit_s))


def sort_n_stack(station, level: int) -> Routine:
    """Sort into the negative half-plane; at L2/L3 in one rainbow stack per size (F24 Event 1)."""
    return (yield from _sort(station, level, level > 1, EVENTS["sort_n_stack"].time_limit_s))


def pick_n_stack(station, level: int) -> Routine:
    """Stacks of three on the AprilTags: large on tag 2, small on tag 1 (W24 Event 2)."""
    planner, start = yield from _begin(station)
    tags = {"large": (250.0, -25.0), "small": (-250.0, -25.0)}
    spare = [(x, y) for x, y in buffer_spots(keep_out=[(x, y, 40.0) for x, y in tags.values()])
             if -250 < x < 250 and 0 < y < 250]
    slots = []
    for size, (x, y) in tags.items():
        slots += stack(x, y, size, [None] * 3)
    status = ""
    for _ in range(3):
        status = yield from arrange(planner, slots, spare, start + EVENTS["pick_n_stack"].time_limit_s)
        yield from planner.look()
        if all(any(abs(b.x - s.x) < 25 and abs(b.y - s.y) < 25 for s in slots) for b in planner.scene.blocks):
            break
    return status


def _first_clear(planner: Planner, options, points_of, radius: float):
    """The first of ``options`` whose points (``points_of(option)``, x, y mm) all stand further than ``radius``
    from every distractor seen, or else the one farthest from them."""
    def clearance(option) -> float:
        return min((math.hypot(d.x - x, d.y - y) for d in planner.scene.distractors for x, y in points_of(option)),
                   default=math.inf)

    return next((o for o in options if clearance(o) > radius), max(options, key=clearance))


def _line_row(planner: Planner, line_: LineSpec) -> tuple[float, float]:
    """Row y and first slot x (mm) for ``line_``: its first row and shift whose slots all stand further than
    ``LINE_CLEARANCE_MM`` from every distractor seen, or else the one farthest from them."""
    options = [(y, line_.x0 + shift) for shift in LINE_SHIFTS for y in line_.rows]
    return _first_clear(planner, options, lambda o: [(o[1] + k * line_.pitch, o[0]) for k in range(len(RAINBOW))],
                        LINE_CLEARANCE_MM)


def line_em_up(station, level: int) -> Routine:
    """Rainbow lines, large near y = 320 and small near y = 220, each on a row clear of distractors (W24 Event
    3); pre-stacked blocks are taken apart onto spots off both lines first."""
    planner, start = yield from _begin(station)
    lines = [LARGE_LINE, SMALL_LINE] if level > 1 else [LARGE_LINE]
    rows = [_line_row(planner, spec) for spec in lines]
    middle = (len(RAINBOW) - 1) / 2
    keep = [(x0 + middle * spec.pitch, y, spec.keep_mm) for spec, (y, x0) in zip(lines, rows, strict=True)]
    spare = buffer_spots(keep_out=keep)
    yield from unstack(planner, spare, start + EVENTS["line_em_up"].time_limit_s)
    slots = []
    for spec, (y, x0) in zip(lines, rows, strict=True):
        slots += line(y, x0, spec.pitch, spec.size, rainbow(_seen(planner, spec.size)))
    return (yield from arrange(planner, slots, spare, start + EVENTS["line_em_up"].time_limit_s, LINE_FINGERS,
                               LINE_PRECISION_MM))


def stack_em_high(station, level: int) -> Routine:
    """Rainbow stacks, red at the bottom, on the first of STACK_SPOTS clear of distractors (W24 Event 4); at L3
    the small stack, then the arches and semicircles as one rectangle on the spot a large stack would take."""
    planner, start = yield from _begin(station)
    clearance = RECTANGLE_CLEARANCE_MM if level == 3 else STACK_CLEARANCE_MM
    large = _first_clear(planner, STACK_SPOTS, lambda p: [p], clearance)
    spots = {"large": large, "small": _first_clear(planner, [p for p in STACK_SPOTS if p != large], lambda p: [p],
                                                   clearance)}
    spare = buffer_spots(keep_out=[(x, y, 60.0) for x, y in spots.values()])
    deadline = start + EVENTS["stack_em_high"].time_limit_s
    yield from unstack(planner, spare, deadline)
    sizes = ("large",) if level == 1 else ("large", "small") if level == 2 else ("small",)
    slots = []
    for size in sizes:
        slots += stack(*spots[size], size, rainbow(_seen(planner, size)))
    status = yield from arrange(planner, slots, spare, deadline)
    if level < 3:
        return status
    return f"{status}; {(yield from build_rectangle(planner, *spots['large'], spare, deadline))}"


def to_the_sky(station, level: int, hand: bool = True) -> Routine:
    """As high a tower of large blocks as the arm can reach, and past that by carrying a pile onto it (bonus
    event; ``tower.build_tower``)."""
    planner, start = yield from _begin(station)
    return (yield from build_tower(station, planner, start + EVENTS["to_the_sky"].time_limit_s, hand))


EVENTS = {
    "pick_n_sort": Event("Pick 'n sort!", (1, 2, 3), 180.0, pick_n_sort,
                         "into y < 0, small left, large right: +30 a block, +10×level if all in time"),
    "sort_n_stack": Event("Sort 'n stack!", (1, 2, 3), 180.0, sort_n_stack,
                          "as Pick 'n sort, from level 2 in one rainbow stack a size; level 3: +90 if distractors "
                          "untouched"),
    "pick_n_stack": Event("Pick 'n stack!", (1, 2, 3), 120.0, pick_n_stack,
                          "stacks three high on the AprilTags: +40 a block, +20×level if all in time"),
    "line_em_up": Event("Line 'em up!", (1, 2, 3), 600.0, line_em_up,
                        "rainbow lines (one a size from level 2) within 3 cm of straight, under 30 cm: +30 a block, "
                        "+20 a neat line"),
    "stack_em_high": Event("Stack 'em high!", (1, 2, 3), 600.0, stack_em_high,
                           "rainbow stacks from red (one a size from level 2; level 3: small, and arches on "
                           "semicircles): 10, 20, 30… a block"),
    "to_the_sky": Event("To the sky!", (1,), 600.0, to_the_sky,
                        "one tower of large blocks, as high as the arm reaches: 10, 20, 30… a block"),
}


def distractors_touched(world_events, objects) -> bool:
    """True when a distractor (cylinder, triangle) was grasped, pushed or knocked over."""
    ids = {o.id for o in objects if o.kind in ("cylinder", "triangle")}
    return any(e.object_id in ids for e in world_events)


def score(name: str, level: int, world_objects, elapsed_s: float, world_events=()) -> scoring.Score:
    """The official score of event ``name`` at ``level`` for the final world objects after ``elapsed_s`` s."""
    limit = EVENTS[name].time_limit_s
    touched = distractors_touched(world_events, world_objects)
    if name == "pick_n_sort":
        return scoring.pick_n_sort(world_objects, level, elapsed_s, limit)
    if name == "sort_n_stack":
        return scoring.sort_n_stack(world_objects, level, elapsed_s, limit, touched)
    if name == "pick_n_stack":
        return scoring.pick_n_stack(world_objects, level, elapsed_s, limit)
    if name == "line_em_up":
        return scoring.line_em_up(world_objects, level, touched)
    if name == "stack_em_high":
        return scoring.stack_em_high(world_objects, level)
    if name == "to_the_sky":
        return scoring.to_the_sky(world_objects, tower_limit(), sky_pile.GOAL_BLOCKS)
    raise KeyError(f"unknown event {name!r}; choose one of {', '.join(EVENTS)}")

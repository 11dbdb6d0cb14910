"""Lab scenes like real frames, the layout check, and the clutter and touching options of event layouts: valid
over many seeds, holding what real scenes hold, and leaving event layouts as they were when off."""

import math
from collections import Counter

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.hardware.sim import props
from armlab.hardware.sim.contacts import TOUCH_MM, column_below, contact, polygon_gap, touching
from armlab.hardware.sim.lab_scenes import CLUTTER_REACH_MM, HAND_ABOVE_MM, LAB_SCENES, OTHER_COLORS
from armlab.hardware.sim.layout_check import layout_problems, on_board, rectangle, tag_square
from armlab.hardware.sim.objects import COLORS, SimObject, default_dims
from armlab.hardware.sim.scenes import REACH_MAX, REACH_MIN, SCENES, make_scene

LAB_CASES = [(name, level) for name, scene in LAB_SCENES.items() for level in scene.levels]
SEEDS = range(8)
EVENT_CASES = [(name, level) for name, event in SCENES.items() for level in event.levels]


def cube(oid, x, y, z=0.0, yaw=0.0, size="large", color="red"):
    return SimObject(oid, "cube", color, size, x, y, z, yaw, default_dims("cube", size))


def tops(objects):
    bodies = [o for o in objects if not o.scenery]
    return [o for o in bodies if not any(len(contact(p, o)) for p in bodies)]


def columns(objects):
    bodies = [o for o in objects if not o.scenery]
    return [column_below(t, bodies)[::-1] for t in tops(objects)]


def touching_counts(objects):
    """For each piece, how many others it touches side by side."""
    return {a.id: sum(touching(a, b) for b in objects if b.id != a.id) for a in objects}


# --- the layout check ------------------------------------------------------------------------------------------


def test_the_layout_check_passes_every_event_layout():
    for name, level in EVENT_CASES:
        for seed in range(6):
            assert layout_problems(make_scene(name, level, seed)) == [], (name, level, seed)


@pytest.mark.parametrize(("objects", "problem"), [
    ([cube(1, 200, 200), cube(2, 220, 210)], "interpenetrate"),
    ([cube(1, 200, 200, z=10.0)], "floats"),
    ([cube(1, 200, 200), cube(2, 225, 200, z=38.0, size="small")], "topple"),
    ([cube(1, 250, 275)], "AprilTag"),
    ([cube(1, 0, -50)], "arm"),
    ([cube(1, 0, 120, z=38.0), cube(2, 0, 120)], "arm"),
    ([cube(1, 540, 200)], "not on the board"),
    ([props.cable(1, [(-700, 100, 0), (-400, 100, 0)])], "floats beyond the board's edge"),
    ([props.cable(1, [(-500, 100, -12), (-400, 100, 0)])], "below the board surface"),
    ([cube(1, 300, 200), props.hand(2, (300, 200), math.pi, 20.0)], "interpenetrate"),
])
def test_the_layout_check_names_what_is_wrong(objects, problem):
    problems = layout_problems(objects)
    assert problems and any(problem in p for p in problems), problems


def test_the_layout_check_accepts_pieces_touching_each_other_and_a_tag_and_a_hand_above():
    tag = DEFAULT_BOARD.tags[2]
    objects = [cube(1, 200, 150), cube(2, 238.3, 150), cube(3, tag.x, tag.y - tag.printed_mm / 2 - 19.3),
               props.hand(4, (220, 150), math.pi, 80.0), props.cable(5, [(-550, 100, -12), (-500, 100, 0),
                                                                         (-400, 130, 0)])]
    assert layout_problems(objects) == []
    assert touching(objects[0], objects[1]) and not touching(objects[0], objects[2])


# --- lab scenes ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "level"), LAB_CASES)
def test_lab_scenes_are_physically_valid_and_keep_to_the_board(name, level):
    x0, x1 = DEFAULT_BOARD.extent_x
    fixtures = [rectangle(f.x, f.y) for f in DEFAULT_BOARD.fixtures]
    for seed in SEEDS:
        objects = make_scene(name, level, seed)
        assert layout_problems(objects) == [], (seed, layout_problems(objects))
        assert sorted(o.id for o in objects) == list(range(1, len(objects) + 1))
        for obj in objects:
            if obj.scenery:
                assert not on_board(obj), f"{obj.kind} {obj.id} runs off the board"
                continue
            assert x0 <= obj.footprint[:, 0].min() and obj.footprint[:, 0].max() <= x1
            assert all(polygon_gap(obj.footprint, f) > 0.0 for f in fixtures), (seed, obj)


def test_lab_scenes_are_reproducible_per_seed_and_refuse_unknown_levels():
    assert make_scene("lab_mixed", 3, 5) == make_scene("lab_mixed", 3, 5)
    assert make_scene("lab_mixed", 3, 5) != make_scene("lab_mixed", 3, 6)
    with pytest.raises(ValueError, match="levels"):
        make_scene("lab_blocks", 4)


def test_lab_scenes_grow_more_crowded_with_the_level():
    for name in LAB_SCENES:
        counts = [np.mean([len(make_scene(name, level, s)) for s in range(3)]) for level in (1, 2, 3)]
        assert counts == sorted(counts) and counts[2] > counts[0] + 5, (name, counts)


def test_lab_blocks_hold_rows_clusters_cubes_against_tags_and_edges_and_turned_cubes():
    for seed in SEEDS:
        objects = make_scene("lab_blocks", 2, seed)
        assert {o.kind for o in objects} == {"cube"} and {o.color for o in objects} <= set(COLORS)
        assert {o.size for o in objects} == {"large", "small"}
        counts = touching_counts(objects)
        assert max(counts.values()) >= 3, "a 2×2 cluster: each cube touches its two sides and its diagonal"
        assert sum(c > 0 for c in counts.values()) >= 6, "rows and a cluster"
        assert any(polygon_gap(o.footprint, tag_square(t)) <= TOUCH_MM for o in objects for t in DEFAULT_BOARD.tags)
        y_min, y_max = DEFAULT_BOARD.extent_y
        assert any(y_max - o.footprint[:, 1].max() <= TOUCH_MM or o.footprint[:, 1].min() - y_min <= TOUCH_MM
                   for o in objects)
        assert any(abs((math.degrees(o.yaw) % 90.0) - 45.0) < 3.0 for o in objects)


def test_lab_stacks_hold_stacks_of_two_to_four_larger_lower_offset_turned_and_touching():
    offset = turned = side_by_side = False
    for seed in SEEDS:
        objects = make_scene("lab_stacks", 3, seed)
        stacks = [c for c in columns(objects) if len(c) > 1]
        assert len(stacks) >= 4 and max(map(len, stacks)) == 4 and all(len(c) <= 4 for c in stacks)
        for stack in stacks:
            assert [o.dims[0] for o in stack] == sorted((o.dims[0] for o in stack), reverse=True)
            for lower, upper in zip(stack, stack[1:], strict=False):
                offset |= math.hypot(upper.x - lower.x, upper.y - lower.y) > 3.0
                turned |= abs(math.remainder(upper.yaw - lower.yaw, math.pi / 2)) > math.radians(12.0)
        side_by_side |= any(touching(a[0], b[0]) for a in stacks for b in stacks if a is not b)
    assert offset and turned and side_by_side


def test_lab_mixed_holds_distractors_tools_cables_towers_and_at_level_3_a_hand():
    for seed in SEEDS:
        objects = make_scene("lab_mixed", 3, seed)
        kinds = Counter(o.kind for o in objects)
        assert kinds["cube"] >= 8 and kinds["cable"] == 3 and kinds["hand"] == 1
        assert kinds["screwdriver"] + kinds["tape_measure"] == 2
        assert any(o.kind == "cube" and o.color in OTHER_COLORS for o in objects)
        assert any(o.kind != "cube" and o.color in COLORS for o in objects if not o.scenery)
        towers = [c for c in columns(objects) if len(c) >= 3]
        assert towers and any(len({o.kind for o in c}) > 1 or any(o.color in OTHER_COLORS for o in c) for c in towers)
        hand = next(o for o in objects if o.kind == "hand")
        under = [o for o in objects if o is not hand and polygon_gap(o.footprint, hand.footprint) == 0.0]
        assert all(hand.bottom - o.top >= HAND_ABOVE_MM for o in under)
        for cable in (o for o in objects if o.kind == "cable"):
            path = np.asarray(cable.path) + (cable.x, cable.y, 0.0)
            assert (path[:, 2] == 0.0).any() and (path[:, 2] < 0.0).any(), "on the board and off its edge"
    assert "bar" in {o.kind for s in SEEDS for o in make_scene("lab_mixed", 2, s)}


# --- clutter and touching rows for event layouts ---------------------------------------------------------------


@pytest.mark.parametrize(("name", "level"), EVENT_CASES)
def test_clutter_adds_cables_and_a_tool_beyond_the_working_region_and_leaves_the_layout(name, level):
    for seed in range(4):
        plain = make_scene(name, level, seed)
        assert make_scene(name, level, seed, clutter=False, touching=False) == plain
        cluttered = make_scene(name, level, seed, clutter=True)
        assert cluttered[:len(plain)] == plain
        extra = cluttered[len(plain):]
        assert {o.kind for o in extra} <= {"cable", "screwdriver", "tape_measure"} and extra
        assert any(o.kind == "cable" for o in extra)
        for obj in extra:
            points = np.asarray(obj.path)[:, :2] + (obj.x, obj.y) if obj.kind == "cable" else obj.footprint
            assert np.hypot(points[:, 0], points[:, 1]).min() >= CLUTTER_REACH_MM
        assert layout_problems(cluttered) == []


@pytest.mark.parametrize(("name", "level"), EVENT_CASES)
def test_touching_sets_single_cubes_side_by_side_and_keeps_the_rules(name, level):
    touching_cubes, pairs_possible = 0, False
    for seed in range(4):
        plain, rowed = make_scene(name, level, seed), make_scene(name, level, seed, touching=True)
        assert Counter((o.kind, o.color, o.size) for o in rowed) == Counter((o.kind, o.color, o.size) for o in plain)
        assert layout_problems(rowed) == []
        for obj in (o for o in rowed if o.z == 0.0):
            assert REACH_MIN <= math.hypot(obj.x, obj.y) <= REACH_MAX, (seed, obj)
        touching_cubes += sum(c > 0 for c in touching_counts(rowed).values())
        singles = Counter(c[0].size for c in columns(plain) if len(c) == 1 and c[0].kind == "cube")
        pairs_possible |= max(singles.values(), default=0) >= 2
    assert (touching_cubes > 0) == pairs_possible


def test_clutter_and_touching_are_options_of_event_layouts_only():
    for name in ("checkpoint", "lab_blocks"):
        with pytest.raises(ValueError, match="event layouts"):
            make_scene(name, 1, 0, clutter=True)

"""Scene generators: the rules' counts, colours, sizes, start regions and pre-stacking for every event and level,
over many seeds; layouts that do not overlap, stay off the tags and the arm's base, and are reachable."""

import math
from collections import Counter

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD, MOUNT_X_MM, MOUNT_Y_MM
from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.lab_scenes import LAB_SCENES
from armlab.hardware.sim.objects import COLORS, overlap_area
from armlab.hardware.sim.polygons import clip_polygon, polygon_area
from armlab.hardware.sim.scenes import (
    CHECKPOINT_SPOTS,
    SCENES,
    checkpoint_stacks,
    make_scene,
    scene_names,
)
from armlab.hardware.sim.world import World
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.gripper import OPEN_ANGLE

SEEDS = range(25)
CASES = [(name, level) for name, event in SCENES.items() for level in event.levels]
LAB_CASES = [(name, level) for name, scene in LAB_SCENES.items() for level in scene.levels]


def columns(objects):
    """Objects grouped into stacks, bottom first (an object belongs to the stack of what it rests on)."""
    stacks = []
    for obj in sorted(objects, key=lambda o: o.z):
        below = [s for s in stacks if abs(s[-1].top - obj.bottom) < 1e-6 and overlap_area(s[-1], obj) > 1.0]
        if below:
            below[0].append(obj)
        else:
            assert obj.z == 0.0, f"object {obj.id} floats at z {obj.z}"
            stacks.append([obj])
    return stacks


def cube_set(objects):
    return Counter((o.color, o.size) for o in objects if o.kind == "cube")


RAINBOW_LARGE = Counter((c, "large") for c in COLORS)
RAINBOW_SMALL = Counter((c, "small") for c in COLORS)
RGB = Counter((c, "large") for c in ("red", "green", "blue"))

# (name, level) → (check of the cubes, most pre-stacked, distractor count range, region)
RULES = {
    ("pick_n_sort", 1): (lambda c: c == RGB, 1, (0, 0), "front"),
    ("pick_n_sort", 2): (lambda c: sizes(c) == {"large": 3, "small": 3}, 1, (0, 0), "front"),
    ("pick_n_sort", 3): (lambda c: sum(c.values()) == 9, 2, (0, 0), "front"),
    ("sort_n_stack", 1): (lambda c: c == RGB, 1, (0, 0), "front"),
    ("sort_n_stack", 2): (lambda c: sizes(c) == {"large": 3, "small": 3}, 1, (0, 0), "front"),
    ("sort_n_stack", 3): (lambda c: sizes(c) == {"large": 3, "small": 3}, 2, (3, 3), "front"),
    ("pick_n_stack", 1): (lambda c: c == RGB, 1, (0, 0), "inside_tags"),
    ("pick_n_stack", 2): (lambda c: sizes(c) == {"large": 3, "small": 3}, 1, (0, 0), "inside_tags"),
    ("pick_n_stack", 3): (lambda c: sizes(c) == {"large": 3, "small": 3}, 2, (0, 0), "inside_tags"),
    ("line_em_up", 1): (lambda c: c == RAINBOW_LARGE, 1, (0, 0), "anywhere"),
    ("line_em_up", 2): (lambda c: c == RAINBOW_LARGE + RAINBOW_SMALL, 4, (0, 0), "anywhere"),
    ("line_em_up", 3): (lambda c: c == RAINBOW_LARGE + RAINBOW_SMALL, 4, (3, 4), "anywhere"),
    ("stack_em_high", 1): (lambda c: c == RAINBOW_LARGE, 1, (0, 0), "anywhere"),
    ("stack_em_high", 2): (lambda c: c == RAINBOW_LARGE + RAINBOW_SMALL, 4, (0, 0), "anywhere"),
    ("stack_em_high", 3): (lambda c: c == RAINBOW_SMALL, 4, (0, 0), "anywhere"),
    ("to_the_sky", 1): (lambda c: sizes(c) == {"large": 12}, 1, (0, 0), "front"),
}


def sizes(cubes):
    out = Counter()
    for (_, size), n in cubes.items():
        out[size] += n
    return dict(out)


def test_every_event_and_level_has_a_rule():
    assert set(RULES) == set(CASES)
    assert set(scene_names()) == {*SCENES, "checkpoint", *LAB_SCENES}


@pytest.mark.parametrize(("name", "level"), CASES)
def test_scenes_follow_the_rules(name, level):
    check, max_stack, (dmin, dmax), region = RULES[(name, level)]
    stacked_somewhere = False
    for seed in SEEDS:
        objects = make_scene(name, level, seed)
        assert len({o.id for o in objects}) == len(objects)
        assert check(cube_set(objects)), (seed, cube_set(objects))
        distractors = [o for o in objects if o.kind in ("cylinder", "triangle")]
        assert dmin <= len(distractors) <= dmax
        assert all(o.kind != "cylinder" or o.size == "small" for o in distractors)
        stacks = columns(objects)
        for stack in stacks:
            assert len(stack) <= max_stack
            if len(stack) > 1:
                stacked_somewhere = True
                assert all(o.kind == "cube" for o in stack)
                widths = [o.dims[0] for o in stack]
                assert widths == sorted(widths, reverse=True), "larger blocks at the bottom"
                for upper in stack[1:]:
                    assert max(abs(upper.x - stack[0].x), abs(upper.y - stack[0].y)) <= 2.0
                    assert abs(upper.yaw - stack[0].yaw) <= math.radians(5.0)
        for obj in objects:
            assert_in_region(obj, region)
    assert stacked_somewhere == (max_stack > 1)


def test_stack_em_high_level_3_has_rainbow_semicircles_and_arches_never_stacked():
    for seed in SEEDS:
        objects = make_scene("stack_em_high", 3, seed)
        shapes = [(o.kind, o.color) for o in objects if o.kind in ("semicircle", "arch")]
        assert sorted(shapes, key=lambda s: COLORS.index(s[1])) == [
            ("semicircle", "red"),
            ("arch", "orange"),
            ("semicircle", "yellow"),
            ("arch", "green"),
            ("semicircle", "blue"),
            ("arch", "purple"),
        ]
        assert all(o.z == 0.0 for o in objects if o.kind in ("semicircle", "arch"))


def assert_in_region(obj, region):
    poly = obj.footprint
    if region == "front":
        assert poly[:, 1].min() >= -1e-9, obj
    elif region == "inside_tags":
        xs, ys = [t.x for t in DEFAULT_BOARD.tags], [t.y for t in DEFAULT_BOARD.tags]
        assert min(xs) <= poly[:, 0].min() and poly[:, 0].max() <= max(xs), obj
        assert min(ys) <= poly[:, 1].min() and poly[:, 1].max() <= max(ys), obj


def tag_square(tag):
    h = tag.printed_mm / 2
    return np.array([[tag.x - h, tag.y - h], [tag.x + h, tag.y - h], [tag.x + h, tag.y + h], [tag.x - h, tag.y + h]])


@pytest.mark.parametrize(("name", "level"), CASES)
def test_layouts_do_not_overlap_and_keep_off_tags_base_and_edges(name, level):
    (x_min, x_max), (mount_x, mount_y) = DEFAULT_BOARD.extent_x, (MOUNT_X_MM, MOUNT_Y_MM)
    mount = np.array(
        [
            [mount_x[0], mount_y[0]],
            [mount_x[1], mount_y[0]],
            [mount_x[1], mount_y[1]],
            [mount_x[0], mount_y[1]],
        ]
    )
    for seed in SEEDS:
        objects = make_scene(name, level, seed)
        for i, a in enumerate(objects):
            assert polygon_area(clip_polygon(a.footprint, mount)) == 0.0
            assert all(polygon_area(clip_polygon(a.footprint, tag_square(t))) == 0.0 for t in DEFAULT_BOARD.tags)
            assert x_min <= a.footprint[:, 0].min() and a.footprint[:, 0].max() <= x_max
            for b in objects[i + 1 :]:
                if min(a.top, b.top) - max(a.bottom, b.bottom) > 1e-6:
                    assert overlap_area(a, b) == 0.0, (seed, a, b)


@pytest.mark.parametrize(("name", "level"), CASES)
def test_every_top_object_can_be_grasped_from_above(name, level):
    for seed in range(6):
        for stack in columns(make_scene(name, level, seed)):
            top = stack[-1]
            reach = math.hypot(top.x, top.y)
            assert 100.0 <= reach <= 400.0
            plan = plan_grasp(top.x, top.y, top.top - 10.0, top.yaw)
            assert plan.ok and plan.top_down, (seed, top, plan.reason)


@pytest.mark.parametrize(("name", "level"), CASES + LAB_CASES)
def test_a_scene_is_at_rest_in_the_world_with_the_arm_asleep(name, level):
    for seed in range(8):
        world = World(make_scene(name, level, seed), imperfections=ArmImperfections.realistic(seed))
        version = world.version
        world.step(SLEEP, OPEN_ANGLE, 0.0)
        assert world.version == version and world.events == ()


def test_scenes_are_reproducible_per_seed():
    assert make_scene("line_em_up", 3, 7) == make_scene("line_em_up", 3, 7)
    assert make_scene("line_em_up", 3, 7) != make_scene("line_em_up", 3, 8)


def test_unknown_scenes_and_levels_are_refused():
    with pytest.raises(ValueError, match="unknown scene"):
        make_scene("free_throw", 1)
    with pytest.raises(ValueError, match="levels"):
        make_scene("to_the_sky", 2)


def test_checkpoint_stacks_match_the_handout():
    scenes = checkpoint_stacks()
    assert sorted(scenes) == [0, 1, 2, 4, 6]
    assert scenes[0] == [] and make_scene("checkpoint", 4) == scenes[4]
    for height, objects in scenes.items():
        stacks = columns(objects)
        assert len(stacks) == (4 if height else 0)
        for stack in stacks:
            assert len(stack) == height
            assert (stack[0].x, stack[0].y) in CHECKPOINT_SPOTS
            assert all(o.size == "large" and o.kind == "cube" for o in stack)
            assert stack[-1].top == pytest.approx(38.0 * height)

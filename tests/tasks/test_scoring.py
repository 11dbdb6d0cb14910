"""Official points from world ground truth, on hand-built final layouts."""

import math

from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.tasks import scoring
from armlab.tasks.events import EVENTS, score
from armlab.tasks.sky_pile import GOAL_BLOCKS
from armlab.tasks.tower import tower_limit


def cube(i, color, size, x, y, z=0.0):
    return SimObject(i, "cube", color, size, x, y, z, 0.0, default_dims("cube", size))


def tower(colors, x, y, size="large", first=1):
    edge = default_dims("cube", size)[2]
    return [cube(first + i, c, size, x, y, i * edge) for i, c in enumerate(colors)]


def test_pick_n_sort_counts_sides_and_the_time_bonus():
    layout = [cube(1, "red", "large", 150, -60), cube(2, "blue", "small", -150, -60),
              cube(3, "green", "large", 150, 60)]
    result = score("pick_n_sort", 2, layout, 100.0)
    assert (result.points, result.max_points) == (60, 110)
    done = [cube(3, "green", "large", 200, -60)] + layout[:2]
    assert score("pick_n_sort", 2, done, 100.0).points == 110
    assert score("pick_n_sort", 2, done, 200.0).points == 90, "no bonus after the 180 s limit"


def test_stack_points_follow_the_rules():
    assert [scoring.stack_points(n) for n in (1, 2, 6)] == [10, 30, 210]
    rainbow = tower(["red", "orange", "yellow", "green", "blue", "purple"], -150, 230)
    assert score("stack_em_high", 1, rainbow, 300.0).points == 250
    wrong = tower(["red", "yellow", "orange", "green", "blue", "purple"], -150, 230)
    assert score("stack_em_high", 1, wrong, 300.0).points == 30


def test_line_em_up_rewards_order_straightness_and_length():
    colors = ["red", "orange", "yellow", "green", "blue", "purple"]
    neat = [cube(i + 1, c, "large", -125 + 50 * i, 320) for i, c in enumerate(colors)]
    assert score("line_em_up", 1, neat, 300.0).points == 200
    swapped = [cube(i + 1, c, "large", -125 + 50 * i, 320) for i, c in enumerate(["orange", "red", *colors[2:]])]
    assert score("line_em_up", 1, swapped, 300.0).points == 4 * 30 + 2 * 10


def test_pick_n_stack_needs_three_on_a_tag_and_sort_n_stack_rainbow_order():
    on_tag = tower(["green", "red", "blue"], 250, -25)
    assert score("pick_n_stack", 1, on_tag, 100.0).points == 3 * 40 + 20
    assert score("pick_n_stack", 1, tower(["green", "red", "blue"], 150, 100), 100.0).points == 0
    good = tower(["red", "green", "blue"], 200, -90) + tower(["orange", "yellow", "purple"], -200, -90, "small", 4)
    assert score("sort_n_stack", 2, good, 100.0).full


def test_to_the_sky_is_scored_against_the_goal_past_the_kinematic_limit():
    limit = tower_limit()
    assert 8 <= limit < GOAL_BLOCKS
    plain = score("to_the_sky", 1, tower(["red"] * limit, 0, 200), 500.0)
    assert not plain.full and plain.max_points == scoring.stack_points(GOAL_BLOCKS)
    assert score("to_the_sky", 1, tower(["red"] * GOAL_BLOCKS, 0, 200), 500.0).full
    assert set(EVENTS) == {"pick_n_sort", "sort_n_stack", "pick_n_stack", "line_em_up", "stack_em_high", "to_the_sky"}


def test_to_the_sky_counts_a_tower_past_the_limit_under_every_terms_table():
    limit = tower_limit()
    result = score("to_the_sky", 1, tower(["red"] * 20, 0, 200) + tower(["blue"] * 3, 150, 200, first=40), 500.0)
    assert result.points == scoring.stack_points(20) == 2100 and not result.full
    assert result.details == (f"tower of 20 (goal {GOAL_BLOCKS}, top-placement limit {limit}, class record 20)",
                              "F24 table 50·e^(0.15N): 1000", "W25 table 30 each for the first 8, then 50: 840")
    assert [scoring.sky_exponential_points(n) for n in (0, 1, 8, 19)] == [0, 60, 170, 860]
    assert [scoring.sky_linear_points(n) for n in (0, 1, 8, 9, 19, 20)] == [0, 30, 240, 290, 790, 840]
    assert [scoring.tower_from_points(scoring.stack_points(n)) for n in (0, 1, 13, 21)] == [0, 1, 13, 21]


def rectangle(colors, x, y, yaw=0.3, arch_offset=0.0, first=20):
    """Semicircle, arch over it, semicircle on the arch, … at (x, y); arches shifted across their span."""
    pieces = []
    for i, color in enumerate(colors):
        kind = "semicircle" if i % 2 == 0 else "arch"
        shift = arch_offset if kind == "arch" else 0.0
        pieces.append(SimObject(first + i, kind, color, "large", x + shift * math.cos(yaw), y + shift * math.sin(yaw),
                                38.0 * (i // 2), yaw, default_dims(kind)))
    return pieces


def test_stack_em_high_level_3_adds_100_for_the_rainbow_rectangle_of_arches_and_semicircles():
    colors = ["red", "orange", "yellow", "green", "blue", "purple"]
    small = tower(colors, -150, 230, size="small")
    assert scoring.rectangle_height(rectangle(colors, 150, 230)) == 6
    result = score("stack_em_high", 3, small + rectangle(colors, 150, 230), 300.0)
    assert (result.points, result.max_points) == (350, 350)
    swapped = rectangle(["orange", "red", *colors[2:]], 150, 230)
    assert scoring.rectangle_height(swapped) == 1
    assert score("stack_em_high", 3, small + swapped, 300.0).points == 250
    assert scoring.rectangle_height(rectangle(colors, 150, 230, arch_offset=15.0)) == 1, "an arch beside it"
    assert scoring.rectangle_height(rectangle(colors[:4], 150, 230)) == 4

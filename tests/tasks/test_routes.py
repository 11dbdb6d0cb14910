"""Travel routes against the RX200's real kinematics: a tall tower between two poses is detected on the
joint-space move, and the way round by the waist axis clears it."""

import math
from itertools import pairwise
from typing import NamedTuple

import numpy as np
import pytest

from armlab.kinematics.fk import fk_pox
from armlab.kinematics.ik import solve_ik
from armlab.planning.routes import HUB_RADIUS_MM, hub_route, obstruction, rise_first


class Thing(NamedTuple):
    """Something standing on the board: centre (x, y) and top z, mm."""

    x: float
    y: float
    z: float


def above(x: float, y: float, z: float) -> np.ndarray:
    return solve_ik((x, y, z), math.pi / 2).best


def test_a_tall_tower_between_two_poses_is_in_the_way_and_a_low_block_is_not():
    start, goal = above(-150.0, 150.0, 150.0), above(150.0, 150.0, 150.0)
    tower = Thing(0.0, 212.0, 300.0)
    assert obstruction(start, goal, [tower]) == tower
    assert obstruction(start, goal, [Thing(0.0, 212.0, 38.0)]) is None
    assert obstruction(start, goal, [tower._replace(x=0.0, y=320.0)]) is None  # well beside the arc


def test_what_is_carried_counts_and_what_the_tip_starts_over_does_not():
    start, goal = above(-150.0, 150.0, 150.0), above(150.0, 150.0, 150.0)
    low = Thing(0.0, 212.0, 120.0)
    assert obstruction(start, goal, [low]) is None
    assert obstruction(start, goal, [low], hanging_mm=30.0) == low
    assert obstruction(start, goal, [Thing(-150.0, 150.0, 140.0)]) is None  # the pick it rises from


def test_the_way_round_by_the_waist_axis_clears_the_tower():
    start, goal = above(-150.0, 150.0, 150.0), above(150.0, 150.0, 150.0)
    tower = Thing(0.0, 212.0, 300.0)
    route = [start, *hub_route(start, goal), goal]
    assert len(route) >= 4
    drawn_in = fk_pox(route[1])[:3, 3]
    assert math.hypot(drawn_in[0], drawn_in[1]) == pytest.approx(HUB_RADIUS_MM, abs=1.0)
    assert all(obstruction(a, b, [tower]) is None for a, b in pairwise(route))



def test_rising_first_clears_a_stack_beside_a_low_start():
    start, goal = above(-40.0, 200.0, 60.0), above(-120.0, 200.0, 250.0)
    stack = Thing(-120.0, 200.0, 190.0)  # what the goal is over: in the way only while the tip is below its top
    assert obstruction(start, goal, [stack], hanging_mm=24.0) == stack
    route = [start, *rise_first(start, goal), goal]
    assert len(route) == 3
    assert fk_pox(route[1])[2, 3] == pytest.approx(250.0, abs=1.0)
    assert all(obstruction(a, b, [stack], hanging_mm=24.0) is None for a, b in pairwise(route))


def test_a_move_from_beside_a_tower_may_leave_it_but_not_sweep_into_it():
    """Starting 57 mm from a tall tower, below its top: moving away is allowed; the joint-space move up to a
    tilted pose over the tower swings the tip (and the block it holds) through the tower's top blocks."""
    tower = Thing(0.0, 200.0, 342.0)
    start = solve_ik((45.0, 235.0, 237.0), math.pi / 2).best
    assert obstruction(start, solve_ik((120.0, 240.0, 200.0), math.pi / 2).best, [tower]) is None
    over = solve_ik((0.0, 174.0, 398.0), math.radians(38.0)).best
    assert obstruction(start, over, [tower], hanging_mm=24.0) == tower


def test_a_move_ending_beside_a_tower_may_come_down_beside_it_but_not_sweep_into_it():
    """A side placement on a 12-block tower: the move from a pick up to the pose 53 mm in front of the
    tower's top, the held block's bottom just under it, swings the block into the tower's upper blocks, and so
    does rising to that height first; rising over the tower, across and down clears it. Coming straight down
    beside it is allowed."""
    tower = Thing(-2.0, 194.0, 456.0)
    start = solve_ik((-150.0, 150.0, 250.0), math.pi / 2).best
    side = solve_ik((0.0, 141.0, 486.0), 0.03).best
    assert obstruction(start, side, [tower], hanging_mm=24.0) == tower
    level = [start, *rise_first(start, side), side]
    assert any(obstruction(a, b, [tower], hanging_mm=24.0) for a, b in pairwise(level))
    over = [start, *rise_first(start, side, clear_z=495.0), side]
    assert len(over) == 4 and fk_pox(over[2])[2, 3] == pytest.approx(495.0, abs=1.0)
    assert all(obstruction(a, b, [tower], hanging_mm=24.0) is None for a, b in pairwise(over))
    beside = solve_ik((0.0, 141.0, 420.0), 0.03).best
    assert obstruction(side, beside, [tower], hanging_mm=24.0) is None

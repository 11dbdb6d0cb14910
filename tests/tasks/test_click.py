"""Click to grab and click to place: on the board, and on top of a stack."""

import math

from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.tasks.click import click_grab, click_place

LARGE, SMALL = default_dims("cube", "large"), default_dims("cube", "small")


def test_click_grab_then_place_on_the_board_and_on_a_stack(make_station, run):
    station = make_station([SimObject(1, "cube", "green", "large", -180.0, 220.0, 0.0, 0.4, LARGE),
                            SimObject(2, "cube", "yellow", "small", 160.0, 250.0, 0.0, -0.2, SMALL)])
    world = station.workcell.world
    assert "No block" in run(station, "click_grab", click_grab(station, (0.0, 300.0)))
    assert "Holding the green large" in run(station, "click_grab", click_grab(station, (-175.0, 225.0)))
    status = run(station, "click_place", click_place(station, (120.0, -80.0)))
    assert "Placed the green large" in status, status
    green = world.get(1)
    assert green.upright and green.z == 0.0 and math.hypot(green.x - 120.0, green.y + 80.0) < 12.0, green

    assert "Holding the yellow small" in run(station, "click_grab", click_grab(station, (160.0, 250.0)))
    status = run(station, "click_place", click_place(station, (green.x, green.y)))
    assert "Placed the yellow small" in status, status
    yellow = world.get(2)
    assert yellow.upright and abs(yellow.z - 38.0) < 0.5 and math.hypot(yellow.x - green.x, yellow.y - green.y) < 10.0

"""Planned moves never run the arm into its own base or shoulder: ``move_to`` refuses a goal, or a joint-space
way there, that would, before anything is sent, on the real RX200 driver over the virtual servo chain; the way
between the home and sleep poses stays legal."""

from types import SimpleNamespace

import numpy as np
import pytest

from armlab.errors import UnreachableError
from armlab.hardware.arm import RX200Driver
from armlab.hardware.sim.servos import rx200_chain
from armlab.kinematics import HOME, SLEEP, fk_pox
from armlab.kinematics.collision import self_collision
from armlab.planning.motion import move_to
from armlab.planning.routes import self_collision_on_way
from armlab.sim_clock import SimClock
from armlab.station.arm_control import ArmControl

INSIDE_THE_BASE = np.array([0.0, -1.53622725, 1.40019593, 1.70682764, 0.0])
"""What ``ik 0 0 30`` once answered: the tip on the waist axis 30 mm up, inside the base (rad)."""
FOLDED_OVER = np.radians([0.0, -70.0, 40.0, 120.0, 0.0])
"""The gripper folded back over the shoulder, the tip 161 mm above the waist axis: clear of the column, but the
straight joint-space way there from the sleep pose swings the fingers through the shoulder."""


@pytest.fixture
def station():
    """The real RX200 driver and its command thread on the virtual servo chain (resting in the sleep pose)."""
    clock = SimClock()
    with rx200_chain(clock) as chain:
        arm = RX200Driver(chain.port_name, clock).start()
        control = ArmControl(arm)
        yield SimpleNamespace(arm=arm, control=control, clock=clock)
        control.close()
        arm.stop()
    clock.close()


def test_home_sleep_and_the_way_between_are_clear():
    assert self_collision_on_way(HOME, SLEEP) is None
    assert self_collision_on_way(SLEEP, HOME) is None


def test_the_goal_and_the_way_are_both_checked():
    np.testing.assert_allclose(fk_pox(INSIDE_THE_BASE)[:3, 3], (0.0, 0.0, 30.0), atol=1e-3)
    assert self_collision_on_way(HOME, INSIDE_THE_BASE) == "at the goal, the tip would be inside the arm's base"
    assert self_collision(FOLDED_OVER) is None
    assert self_collision_on_way(SLEEP, FOLDED_OVER) == "on the way, the fingers would hit the arm's shoulder"


def test_from_a_pose_already_in_collision_only_the_goal_counts():
    """An arm left folded into its base by hand can always be moved out, never further in."""
    assert self_collision_on_way(INSIDE_THE_BASE, HOME) is None


@pytest.mark.parametrize(("goal", "says"), [
    (INSIDE_THE_BASE, "at the goal, the tip would be inside the arm's base"),
    (FOLDED_OVER, "on the way, the fingers would hit the arm's shoulder"),
])
def test_a_move_into_the_arm_is_refused_before_anything_moves(station, goal, says):
    start = station.arm.measured_positions()
    np.testing.assert_allclose(start, SLEEP, atol=0.02)
    with pytest.raises(UnreachableError, match=rf"^refused the move to joints \(.*\)°: {says}; nothing moved$"):
        next(move_to(station, goal, 1.0))
    station.clock.sleep(0.5)
    np.testing.assert_allclose(station.arm.measured_positions(), start, atol=0.02)


def test_the_driver_itself_refuses_a_goal_inside_the_arm(station):
    """A goal sent straight to the driver (the direct-control sliders, home and sleep) is checked there too."""
    start = station.arm.measured_positions()
    with pytest.raises(UnreachableError, match="the tip would be inside the arm's base; nothing was moved"):
        station.arm.set_positions(INSIDE_THE_BASE, 5.0, 1.0)
    station.clock.sleep(0.5)
    np.testing.assert_allclose(station.arm.measured_positions(), start, atol=0.02)

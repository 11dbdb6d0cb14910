"""Grasp helper: top-down first, tilt only as needed, fingers across the faces with the least roll."""

import math

import numpy as np
import pytest

from armlab.kinematics import fk_pox
from armlab.kinematics.grasp import face_aligned_roll, plan_grasp


def _finger_angle_mod_90(q):
    finger = fk_pox(q)[:3, 1]
    return math.degrees(math.atan2(finger[1], finger[0])) % 90.0


def test_close_block_is_grasped_top_down():
    plan = plan_grasp(100.0, 200.0, 19.0, yaw=0.0)
    assert plan.ok and plan.top_down
    np.testing.assert_allclose(fk_pox(plan.q)[:3, 0], [0, 0, -1], atol=1e-9)


def test_far_block_tilts_only_as_far_as_needed():
    plan = plan_grasp(300.0, 325.0, 19.0)
    assert plan.ok and not plan.top_down
    steeper = plan_grasp(300.0, 325.0, 19.0, min_pitch=plan.pitch + math.radians(2.0) + 1e-9)
    assert not steeper.ok, "a steeper pitch would have been chosen if it worked"


@pytest.mark.parametrize("yaw_deg", [0.0, 17.0, 45.0, 63.0, -30.0, 89.0])
def test_fingers_line_up_with_the_block_faces(yaw_deg):
    plan = plan_grasp(-150.0, 220.0, 19.0, yaw=math.radians(yaw_deg))
    assert plan.ok and plan.top_down
    got = _finger_angle_mod_90(plan.q)
    want = yaw_deg % 90.0
    assert min(abs(got - want), 90.0 - abs(got - want)) < 1e-6


def test_roll_is_the_smallest_of_the_equivalent_ones():
    for yaw in np.linspace(-math.pi, math.pi, 37):
        roll = face_aligned_roll(math.pi / 2, math.pi / 2, yaw)
        assert abs(roll) <= math.pi / 4 + 1e-9


def test_unreachable_block_says_why():
    plan = plan_grasp(0.0, 650.0, 19.0)
    assert not plan.ok
    assert "no grasp" in plan.reason and "out of reach" in plan.reason


def test_an_arch_is_taken_across_the_given_faces_only():
    """With a 180° period the fingers follow the given yaw exactly (mod 180°), not a quarter turn of it."""
    for yaw_deg in (10.0, 80.0, 100.0):
        plan = plan_grasp(120.0, 230.0, 30.0, yaw=math.radians(yaw_deg), face_period=math.pi)
        finger = fk_pox(plan.q)[:3, 1]
        got = math.degrees(math.atan2(finger[1], finger[0])) % 180.0
        assert min(abs(got - yaw_deg % 180), 180 - abs(got - yaw_deg % 180)) < 1e-6

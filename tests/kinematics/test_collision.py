"""Self-collision: the tip and the folding links are kept out of the arm's base, shoulder and shoulder bracket by
IK and the grasp helper, while the folded sleep pose and the events' workspace stay legal."""

import math

import numpy as np
import pytest

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import UnreachableError
from armlab.kinematics import HOME, SLEEP, ArmGeometry, fk_pox, joint_frames, solve_ik
from armlab.kinematics.arm_plane import arm_plane
from armlab.kinematics.collision import self_collision
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_UPPER, WRIST_TO_TIP
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.ik import check_solution

HELD_BELOW_TIP_MM = 28.0
"""A large block hangs this far below the tip when it is set down (edge − grasp depth + release clearance)."""


def _in_world(plane, point, offset) -> np.ndarray:
    """World coordinates (mm) of a point (s, z) of the arm's plane, for a base at ``offset``."""
    s, z = point
    return np.array([offset[0] + s * math.cos(plane.heading), offset[1] + s * math.sin(plane.heading), z])


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (10.0, -20.0, 5.0)])
def test_the_arm_plane_puts_the_joints_and_tip_where_fk_does(offset):
    geometry = ArmGeometry(base_offset=offset)
    for q in np.random.default_rng(4).uniform(JOINT_LOWER, JOINT_UPPER, size=(200, 5)):
        plane = arm_plane(q, geometry)
        frames = joint_frames(q, geometry)
        for frame, point in ((frames[1], plane.shoulder), (frames[2], plane.elbow), (frames[3], plane.wrist),
                             (frames[5], plane.along_gripper(WRIST_TO_TIP))):
            np.testing.assert_allclose(frame[:3, 3], _in_world(plane, point, offset), atol=1e-9)


def test_a_tip_inside_the_base_has_no_solution_and_says_why():
    """The tester's ``ik 0 0 30``: z 30 mm on the waist axis is inside the base (0–64 mm)."""
    result = solve_ik((0.0, 0.0, 30.0), math.pi / 2)
    assert not result.ok
    assert "the tip would be inside the arm's base" in result.reason
    plan = plan_grasp(0.0, 0.0, 30.0)
    assert not plan.ok and "the tip would be inside the arm's base" in plan.reason


def test_reaching_back_through_the_base_is_dropped():
    """Behind the base, the only solution once found lays the gripper through the base, level with the board."""
    through = np.radians([0.0, 80.1, 79.2, 20.7, -90.0])
    np.testing.assert_allclose(fk_pox(through)[:3, 3], (0.0, -140.0, 19.0), atol=1.0)
    assert self_collision(through) == "the gripper would hit the arm's base"
    assert not plan_grasp(0.0, -140.0, 19.0).ok


@pytest.mark.parametrize(("joints_deg", "says"), [
    ([0.0, 75.0, 95.0, 70.0, 0.0], "the wrist would hit the arm's shoulder"),
    ([0.0, -45.0, 95.0, -70.0, 0.0], "the wrist would hit the arm's shoulder bracket"),
    ([0.0, 35.0, 85.0, 110.0, 0.0], "the forearm would hit the arm's base"),
    ([0.0, 15.0, 80.0, 85.0, 0.0], "the fingers would hit the arm's shoulder"),
    ([90.0, 15.0, 80.0, 85.0, 40.0], "the fingers would hit the arm's shoulder"),
])
def test_what_hits_what_is_named(joints_deg, says):
    assert self_collision(np.radians(joints_deg)) == says


def test_the_sleep_and_home_poses_are_clear():
    """The RX200's own sleep pose folds the arm over its base; it must stay legal."""
    assert self_collision(SLEEP) is None
    assert self_collision(HOME) is None


def test_the_column_moves_with_the_base():
    geometry = ArmGeometry(base_offset=(100.0, 50.0, 0.0))
    result = solve_ik((100.0, 50.0, 30.0), math.pi / 2, geometry=geometry)
    assert not result.ok and "inside the arm's base" in result.reason
    assert plan_grasp(0.0, 0.0, 30.0, geometry=geometry).ok


@pytest.mark.parametrize("radius", [100.0, 150.0, 200.0, 300.0])
def test_blocks_on_the_board_around_the_arm_are_grasped(radius):
    """Everywhere the events put blocks (from 100 mm out, in front and to both sides), for a block's top from a
    small one's up to a stack's."""
    for heading in np.radians(np.arange(-45.0, 226.0, 15.0)):
        for z in (19.0, 57.0, 120.0):
            x, y = radius * math.cos(heading), radius * math.sin(heading)
            plan = plan_grasp(x, y, z)
            assert plan.ok, plan.reason


@pytest.mark.parametrize("spot", [(0.0, 200.0), (-100.0, 180.0), (100.0, 180.0), (-150.0, 150.0), (150.0, 150.0)])
def test_a_tower_can_be_built_to_twelve_blocks(spot):
    for blocks in range(1, 13):
        plan = plan_grasp(*spot, blocks * CUBE_EDGE_MM["large"] + HELD_BELOW_TIP_MM)
        assert plan.ok, plan.reason


def test_an_answer_is_checked_by_fk():
    target = (0.0, 300.0, 100.0)
    q = solve_ik(target, math.pi / 2).best
    check_solution(q, target)
    with pytest.raises(UnreachableError, match=r"puts the tip 5\.0 mm from the target"):
        check_solution(q, (0.0, 305.0, 100.0))

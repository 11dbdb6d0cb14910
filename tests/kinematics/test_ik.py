"""Analytic IK: round trips, the handout's targets, degenerate and unreachable cases."""

import math

import numpy as np
import pytest

from armlab.kinematics import fk_pox, solve_ik
from armlab.kinematics.collision import self_collision
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_UPPER, SHOULDER_HEIGHT
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.pose import approach_angles


def _reproduces(q, position, pitch, roll):
    T = fk_pox(q)
    got_pitch, got_roll = approach_angles(T)
    return (
        np.abs(T[:3, 3] - position).max() < 1e-6
        and abs(math.remainder(got_pitch - pitch, 2 * math.pi)) < 1e-9
        and abs(math.remainder(got_roll - roll, 2 * math.pi)) < 1e-9
    )


def test_round_trip_on_random_configurations():
    """A configuration clear of the arm's own column comes back as the nearest solution; one that runs into it
    never comes back."""
    rng = np.random.default_rng(7)
    for q in rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(10_000, 5)):
        T = fk_pox(q)
        pitch, roll = approach_angles(T)
        result = solve_ik(T[:3, 3], pitch, roll, current=q, floor_z=None)
        if self_collision(q) is None:
            assert result.ok, result.reason
            assert np.abs(result.best - q).max() < 1e-6, "nearest solution must be the configuration itself"
        else:
            assert all(np.abs(solution - q).max() > 1e-6 for solution in result.solutions)
        for solution in result.solutions:
            assert _reproduces(solution, T[:3, 3], pitch, roll)
            assert np.all(solution >= JOINT_LOWER) and np.all(solution <= JOINT_UPPER)


def test_returns_every_branch_ordered_by_distance():
    q = np.array([-0.42, -0.04, -1.32, 1.11, -2.43])
    T = fk_pox(q)
    pitch, roll = approach_angles(T)
    result = solve_ik(T[:3, 3], pitch, roll, current=q, floor_z=None)
    assert len(result.solutions) == 4
    distances = [np.linalg.norm(s - q) for s in result.solutions]
    assert distances == sorted(distances)
    waists = {round(s[0], 6) for s in result.solutions}
    assert len(waists) == 2, "waist and waist + π both appear"


@pytest.mark.parametrize("target", [(0, 175, 100), (-300, -75, 25), (300, -75, 50), (300, 325, 10)])
def test_handout_checkpoint_targets(target):
    """Checkpoint 2 part 2: each target gets a grasp pose; FK confirms the tip."""
    plan = plan_grasp(*target)
    assert plan.ok, plan.reason
    np.testing.assert_allclose(fk_pox(plan.q)[:3, 3], target, atol=1e-6)


def test_target_on_the_waist_axis_keeps_the_current_waist():
    current = np.array([0.4, 0.0, 0.0, 0.0, 0.0])
    result = solve_ik((0.0, 0.0, 150.0), math.pi / 2, 0.3, current=current)
    assert result.ok, result.reason
    assert "waist axis" in result.note
    assert result.best[0] == pytest.approx(0.4)
    np.testing.assert_allclose(fk_pox(result.best)[:3, 3], (0.0, 0.0, 150.0), atol=1e-6)


def test_arm_fully_stretched_has_one_planar_solution():
    """Straight out at home height is the edge of the workspace: elbow up and down coincide."""
    home_tip = fk_pox(np.zeros(5))[:3, 3]
    result = solve_ik(home_tip, 0.0, 0.0, floor_z=None)
    assert result.ok
    np.testing.assert_allclose(fk_pox(result.best)[:3, 3], home_tip, atol=1e-6)
    facing = [s for s in result.solutions if abs(s[0]) < 1e-9]
    assert len(facing) == 1


def test_beyond_reach_names_the_reason():
    result = solve_ik((0.0, 700.0, 50.0), math.pi / 2)
    assert not result.ok
    assert "out of reach" in result.reason
    with pytest.raises(Exception, match="out of reach"):
        _ = result.best


def test_below_the_board_is_refused():
    result = solve_ik((0.0, 250.0, -5.0), math.pi / 2)
    assert not result.ok
    assert "below the board" in result.reason


def test_joint_limits_are_named():
    """Straight down just in front of the shoulder would fold the elbow and wrist past their limits."""
    result = solve_ik((0.0, 10.0, SHOULDER_HEIGHT + 95.0), math.pi / 2, floor_z=None)
    assert not result.ok
    assert "outside the joint limits of" in result.reason and "elbow" in result.reason


def test_non_finite_target_is_a_clear_result():
    result = solve_ik((float("nan"), 200.0, 30.0), math.pi / 2)
    assert not result.ok and "finite" in result.reason

"""Forward kinematics: PoX against DH, against modern_robotics, and the reference home/sleep tips."""

import math

import modern_robotics as mr
import numpy as np
import pytest

from armlab.kinematics import HOME, RX200, SLEEP, ArmGeometry, fk_dh, fk_pox, joint_frames
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_UPPER
from armlab.kinematics.pose import pose_from_T


@pytest.fixture(scope="module")
def random_configs():
    return np.random.default_rng(2).uniform(JOINT_LOWER, JOINT_UPPER, size=(10_000, 5))


def test_dh_equals_pox_on_random_configurations(random_configs):
    worst = max(np.abs(fk_dh(q) - fk_pox(q)).max() for q in random_configs)
    assert worst < 1e-9


def test_pox_agrees_with_modern_robotics(random_configs):
    """Interbotix's M and Slist (metres, base frame) mapped into the world frame (mm) by T_world_base."""
    M_base = np.array([[1, 0, 0, 0.408575], [0, 1, 0, 0], [0, 0, 1, 0.30457], [0, 0, 0, 1]], dtype=float)
    S_base = np.array(
        [
            [0, 0, 1, 0, 0, 0],
            [0, 1, 0, -0.10457, 0, 0],
            [0, 1, 0, -0.30457, 0, 0.05],
            [0, 1, 0, -0.30457, 0, 0.25],
            [1, 0, 0, 0, 0.30457, 0],
        ],
        dtype=float,
    ).T
    scale = np.diag([1000.0, 1000.0, 1000.0, 1.0])
    T_wb = RX200.T_world_base
    for q in random_configs[:2000]:
        expected = T_wb @ scale @ mr.FKinSpace(M_base, S_base, q) @ np.linalg.inv(scale)
        np.testing.assert_allclose(fk_pox(q), expected, atol=1e-9)


def test_home_tip_points_along_plus_y():
    T = fk_pox(HOME)
    np.testing.assert_allclose(T[:3, 3], [0.0, 408.575, 304.57], atol=1e-9)
    np.testing.assert_allclose(T[:3, 0], [0.0, 1.0, 0.0], atol=1e-12)


def test_sleep_tip_matches_reference():
    """rx200.md §1.6: FK of sleep puts ee_gripper_link at about (0.1228, 0, 0.0744) m in base_link."""
    x, y, z, *_ = pose_from_T(fk_pox(SLEEP))
    assert (x, y, z) == pytest.approx((0.0, 122.8, 74.4), abs=0.1)


def test_waist_turns_the_arm_counter_clockwise():
    T = fk_pox([math.pi / 2, 0, 0, 0, 0])
    np.testing.assert_allclose(T[:3, 3], [-408.575, 0.0, 304.57], atol=1e-9)


def test_positive_shoulder_tips_forward_and_down():
    tip_zero = fk_pox(HOME)[:3, 3]
    tip_tilted = fk_pox([0, 0.3, 0, 0, 0])[:3, 3]
    assert tip_tilted[2] < tip_zero[2]


def test_base_offset_shifts_everything():
    offset = (10.0, -20.0, 5.0)
    shifted = ArmGeometry(base_offset=offset)
    q = np.array([0.3, -0.2, 0.4, 0.1, -0.5])
    np.testing.assert_allclose(fk_pox(q, shifted)[:3, 3], fk_pox(q)[:3, 3] + offset, atol=1e-9)
    np.testing.assert_allclose(fk_dh(q, shifted), fk_pox(q, shifted), atol=1e-9)


def test_joint_frames_end_at_the_tip_and_start_at_the_base():
    q = np.array([0.4, -0.3, 0.5, 0.2, 0.7])
    frames = joint_frames(q)
    assert len(frames) == 6
    np.testing.assert_allclose(frames[-1], fk_pox(q), atol=1e-9)
    np.testing.assert_allclose(frames[1][:3, 3], [0.0, 0.0, 104.57], atol=1e-9)
    wrist_to_tip = np.linalg.norm(frames[-1][:3, 3] - frames[3][:3, 3])
    assert wrist_to_tip == pytest.approx(158.575, abs=1e-9)

"""ZYZ Euler angles, roll-pitch-yaw and the IK's approach angles."""

import math

import numpy as np
import pytest

from armlab.kinematics.pose import R_from_rpy, T_from_pose, approach_angles, pose_from_T, rpy_from_R
from armlab.kinematics.transforms import rot_y, rot_z, transform


def test_zyz_round_trip_on_random_rotations():
    rng = np.random.default_rng(0)
    for _ in range(1000):
        phi, psi = rng.uniform(-math.pi, math.pi, 2)
        theta = rng.uniform(0.01, math.pi - 0.01)
        T = T_from_pose(1.0, 2.0, 3.0, phi, theta, psi)
        pose = pose_from_T(T)
        assert pose[:3] == pytest.approx((1.0, 2.0, 3.0))
        np.testing.assert_allclose(T_from_pose(*pose), T, atol=1e-12)
        assert pose[3:] == pytest.approx((phi, theta, psi), abs=1e-9)


@pytest.mark.parametrize("theta", [0.0, math.pi])
def test_zyz_gimbal_lock_keeps_the_rotation(theta):
    T = transform(rot_z(0.7) @ rot_y(theta) @ rot_z(0.2))
    x, y, z, phi, th, psi = pose_from_T(T)
    assert phi == 0.0
    assert th == pytest.approx(theta)
    np.testing.assert_allclose(T_from_pose(x, y, z, phi, th, psi), T, atol=1e-12)


def test_rpy_round_trip_and_gimbal_lock():
    rng = np.random.default_rng(1)
    for _ in range(500):
        roll, yaw = rng.uniform(-math.pi, math.pi, 2)
        pitch = rng.uniform(-1.5, 1.5)
        assert rpy_from_R(R_from_rpy(roll, pitch, yaw)) == pytest.approx((roll, pitch, yaw), abs=1e-9)
    R = R_from_rpy(0.3, math.pi / 2, 0.5)
    np.testing.assert_allclose(R_from_rpy(*rpy_from_R(R)), R, atol=1e-12)


def test_approach_angles_of_a_top_down_tip():
    """Straight down above (0, 200): heading +y, gripper x along −z."""
    T = transform(rot_z(math.pi / 2) @ rot_y(math.pi / 2), (0.0, 200.0, 50.0))
    pitch, roll = approach_angles(T)
    assert pitch == pytest.approx(math.pi / 2)
    assert roll == pytest.approx(0.0, abs=1e-12)

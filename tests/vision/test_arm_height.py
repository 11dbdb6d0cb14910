"""The arm's height error seen by the depth camera: a rendered arm standing lower or higher than its encoders
say, gripper down, across the board's reach; the camera has depth errors and is calibrated from the tags."""

import dataclasses
import math

import pytest

from armlab.hardware.sim.frames import simulated_frame
from armlab.kinematics.ik import solve_ik
from armlab.vision.arm_height import height_error
from armlab.vision.calibration import calibrate

DEPTH_ERRORS = {"depth_bias_mm": 6.0, "depth_tilt_deg": (-1.3, 0.5)}
"""The depth errors of a real station: an offset and the depth cloud tilted against the colour camera."""


@pytest.fixture(scope="module")
def calibration(tag_detector):
    frame, _ = simulated_frame(**DEPTH_ERRORS)
    return calibrate(frame, detector=tag_detector)


@pytest.mark.parametrize("offset_mm", [0.0, -14.0, 6.0])
@pytest.mark.parametrize("tip", [(0.0, 180.0, 60.0), (-250.0, 120.0, 40.0), (150.0, 320.0, 110.0)])
def test_the_camera_sees_how_much_lower_the_arm_stands(tip, offset_mm, calibration):
    x, y, z = tip
    encoders = solve_ik((x, y, z), math.pi / 2).best
    true = solve_ik((x, y, z + offset_mm), math.pi / 2).best
    frame, _ = simulated_frame(joints=true, gripper_mm=54.0, **DEPTH_ERRORS)
    error = height_error(dataclasses.replace(frame, joints=encoders), calibration)
    assert error == pytest.approx(offset_mm, abs=2.0)


def test_without_joint_angles_nothing_is_measured(calibration):
    frame, _ = simulated_frame(**DEPTH_ERRORS)
    assert height_error(dataclasses.replace(frame, joints=None), calibration) is None

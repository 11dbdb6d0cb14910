"""The station's basic behaviours as step routines: initialise, sleep, calibrate (world frame, rad, s)."""

from __future__ import annotations

import math

import numpy as np

from armlab.kinematics.geometry import HOME, SLEEP, VELOCITY_LIMIT
from armlab.station.routines import Routine, Until, move_joints
from armlab.vision.calibration import calibrate

SAFE_SPEED = 0.8
"""Fraction of each joint's speed limit used for the station's own moves (home, sleep)."""
MIN_MOVE_TIME = 0.5


def move_time_for(start, goal, speed_fraction: float = SAFE_SPEED) -> float:
    """Moving time (s) that keeps every joint within ``speed_fraction`` of its limit (largest displacement)."""
    travel = np.abs(np.asarray(goal, float) - np.asarray(start, float))
    return max(MIN_MOVE_TIME, float(np.max(travel / (VELOCITY_LIMIT * speed_fraction))))


def _current(station) -> np.ndarray:
    state = station.arm.state
    return HOME if state is None else state.positions


def initialize(station) -> Routine:
    """Torque on (ending an e-stop), open the gripper, go home."""
    command = station.control.torque(True)
    yield Until(lambda: command.done, 5.0, "turning the torque on")
    if command.error:
        return f"Initialise failed: {command.error}"
    station.control.gripper_open()
    yield from move_joints(station.control, HOME, move_time_for(_current(station), HOME))
    return "Arm initialised at home"


def go_to_sleep(station) -> Routine:
    """Home, then the sleep pose, so the arm rests on its support before the torque goes off."""
    yield from move_joints(station.control, HOME, move_time_for(_current(station), HOME))
    yield from move_joints(station.control, SLEEP, move_time_for(HOME, SLEEP))
    return "Arm asleep"


def calibrate_camera(station, method: str = "pnp") -> Routine:
    """Calibrate from the newest frame in the background; the previous calibration stays if it fails."""
    frame = station.camera.latest()
    if frame is None:
        return "Calibration failed: no camera frame yet — check the camera"
    station.machine.say("Calibrating: finding the AprilTags…")
    job = station.run_job(lambda: calibrate(frame, station.board, method=method))
    yield Until(job.done, 30.0, "calibration")
    error = job.exception()
    if error is not None:
        raise error
    cal = job.result()
    station.adopt_calibration(cal)
    return (
        f"Calibrated ({cal.method}, tags {list(cal.tags_used)}): reprojection {cal.reprojection_error_px:.2f} px, "
        f"tag world error {cal.world_error_mm:.2f} mm, {_grid_note(cal)}; {cal.depth.describe()}"
    )


def _grid_note(cal) -> str:
    """The held-out grid corners' RMS error, or that there was none to measure it."""
    return f"grid {cal.grid_rms_px:.2f} px" if math.isfinite(cal.grid_rms_px) else "grid not found"

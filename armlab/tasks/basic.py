"""The station's basic behaviours as step routines: initialise, sleep, calibrate (world frame, rad, s), and the
failures of their own they raise."""

from __future__ import annotations

import math

from armlab.errors import ArmLabError
from armlab.kinematics.geometry import HOME, SLEEP
from armlab.planning.motion import move_to
from armlab.station.routines import Routine, RoutineError, Say, Until
from armlab.vision.calibration import calibrate

SAFE_SPEED_FRACTION = 0.8
"""Fraction of each joint's speed limit used for the station's own moves (home, sleep)."""
SAFE_MIN_MOVE_S = 0.5
"""Shortest moving time (s) of the station's own moves."""
TORQUE_ON_TIMEOUT = 5.0
"""Longest time (s) the arm may take to turn its torque on."""
CALIBRATION_TIMEOUT = 30.0
"""Longest time (s) a calibration may take."""


class InitializeError(RoutineError):
    """Initialise failed: the arm's torque did not turn on (the command was refused, failed or timed out)."""


class NoCameraFrameError(RoutineError):
    """The camera has given no frame yet, so there is nothing to calibrate from."""


class CalibrationFailedError(RoutineError):
    """The camera calibration failed or took too long; the previous calibration stays in force."""


def initialize(station) -> Routine:
    """Torque on (ending an e-stop), open the gripper, go home. Raises InitializeError when the torque does not
    turn on."""
    command = station.control.torque(True)
    yield Until(lambda: command.done, TORQUE_ON_TIMEOUT, "turning the torque on", InitializeError)
    if command.error:
        raise InitializeError(command.error)
    station.control.gripper_open()
    yield from _safe_move(station, HOME)
    return "Arm initialised at home"


def go_to_sleep(station) -> Routine:
    """Home, then the sleep pose, so the arm rests on its support before the torque goes off."""
    yield from _safe_move(station, HOME)
    yield from _safe_move(station, SLEEP)
    return "Arm asleep"


def _safe_move(station, q) -> Routine:
    """One of the station's own moves to ``q`` (rad): every joint at SAFE_SPEED_FRACTION of its limit, at least
    SAFE_MIN_MOVE_S s."""
    yield from move_to(station, q, speed_fraction=SAFE_SPEED_FRACTION, min_time=SAFE_MIN_MOVE_S)


def calibrate_camera(station, method: str = "pnp") -> Routine:
    """Calibrate from the newest frame in the background; the previous calibration stays if it fails. Raises
    NoCameraFrameError without a frame, CalibrationFailedError when the calibration fails or times out."""
    frame = station.camera.latest()
    if frame is None:
        raise NoCameraFrameError("no camera frame yet — check the camera")
    yield Say("Calibrating: finding the AprilTags…")
    job = station.run_job(lambda: calibrate(frame, station.board, method=method))
    yield Until(job.done, CALIBRATION_TIMEOUT, "calibration", CalibrationFailedError)
    error = job.exception()
    if isinstance(error, ArmLabError):
        raise CalibrationFailedError(str(error)) from error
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

"""The start-up routine every autonomous run begins with: initialise the arm, wait for a camera frame, calibrate
the camera (s of clock time)."""

from __future__ import annotations

from armlab.station.routines import Routine, RoutineError, Until
from armlab.tasks.basic import calibrate_camera, initialize


def start_up(station) -> Routine:
    """Initialise the arm, wait for a camera frame, calibrate the camera; returns a status message."""
    message = yield from initialize(station)
    if "failed" in message:
        raise RoutineError(message)
    yield Until(lambda: station.camera.latest() is not None, 10.0, "the first camera frame")
    message = yield from calibrate_camera(station)
    if station.calibration is None:
        raise RoutineError(message)
    return message

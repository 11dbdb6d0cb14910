"""The start-up routine every autonomous run begins with: initialise the arm, wait for a camera frame, calibrate
the camera (s of clock time)."""

from __future__ import annotations

from armlab.station.routines import Routine, Until
from armlab.tasks.basic import NoCameraFrameError, calibrate_camera, initialize

FIRST_FRAME_TIMEOUT = 10.0
"""Longest time (s) to wait for the camera's first frame."""


def start_up(station) -> Routine:
    """Initialise the arm, wait for a camera frame, calibrate the camera; returns the calibration's status message.
    Raises InitializeError, NoCameraFrameError or CalibrationFailedError (``armlab.tasks.basic``) for the step
    that failed."""
    yield from initialize(station)
    yield Until(lambda: station.camera.latest() is not None, FIRST_FRAME_TIMEOUT, "the first camera frame",
                NoCameraFrameError)
    return (yield from calibrate_camera(station))

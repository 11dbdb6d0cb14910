"""Setting a station up for a run: a simulated station tuned for a fast clock, and the start-up routine
(initialise, first camera frame, calibration) that every autonomous run begins with (s of clock time)."""

from __future__ import annotations

from armlab.routines import Routine, RoutineError, Until
from armlab.station import build_simulated_station
from armlab.tasks.basic import calibrate_camera, initialize

WALL_STATE_HZ = 120.0
"""Joint-state reads per real second the virtual servo bus sustains alongside commands."""
INIT_ATTEMPTS = 3
"""Initialise attempts: on a loaded machine the servo bus can answer late."""
WALL_FPS = 20.0
"""Camera frames per real second rendered (the renderer takes ~15 ms per frame)."""


def simulated_station(data_dir, scene=(), seed: int = 0, speed: float = 1.0, imperfections=None):
    """A simulated station whose camera and joint-state rates are set in real time, so a clock ``speed`` times
    faster than real time neither floods the servo bus nor the renderer (rates fall in clock time instead)."""
    fps = min(30.0, WALL_FPS / speed)
    station = build_simulated_station(data_dir, scene=scene, seed=seed, speed=speed, imperfections=imperfections,
                                      camera_options={"fps": fps})
    station.arm.state_period = max(station.arm.state_period, speed / WALL_STATE_HZ)
    return station


def start_up(station) -> Routine:
    """Initialise the arm, wait for a camera frame, calibrate the camera; returns a status message.

    A simulated clock runs at real speed meanwhile: these steps take real seconds (bus set-up, tag detection)
    whatever the clock's speed, and a loaded machine would otherwise make their timeouts expire."""
    speed = station.clock.speed
    set_speed = getattr(station.clock, "set_speed", None)
    if set_speed is not None:
        set_speed(1.0)
    try:
        for _ in range(INIT_ATTEMPTS):
            message = yield from initialize(station)
            if "failed" not in message:
                break
        else:
            raise RoutineError(message)
        yield Until(lambda: station.camera.latest() is not None, 10.0, "the first camera frame")
        message = yield from calibrate_camera(station)
    finally:
        if set_speed is not None:
            set_speed(speed)
    if station.calibration is None:
        raise RoutineError(message)
    return message

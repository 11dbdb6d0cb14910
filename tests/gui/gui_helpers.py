"""Helpers for the GUI tests: pressing buttons, waiting for the status line, reading the virtual servos."""

import numpy as np
from PyQt6.QtCore import Qt

from armlab.kinematics.geometry import HOME
from armlab.kinematics.transforms import invert
from armlab.vision.camera_model import project_world

TORQUE_ENABLE = 64


def press(qtbot, win, caption):
    """Click the window's button with ``caption``."""
    qtbot.mouseClick(win.buttons[caption], Qt.MouseButton.LeftButton)


def wait_status(qtbot, win, text, timeout=20000):
    """Wait until the status line contains ``text``; returns it."""
    qtbot.waitUntil(lambda: text in win.status_label.text(), timeout=timeout)
    return win.status_label.text()


def wait_idle(qtbot, win, timeout=20000):
    qtbot.waitUntil(lambda: not win.machine.busy, timeout=timeout)


def calibrate(qtbot, win):
    press(qtbot, win, "Calibrate")
    wait_status(qtbot, win, "Calibrated")
    qtbot.waitUntil(lambda: win.result.calibration is not None, timeout=5000)


def initialize(qtbot, win):
    press(qtbot, win, "Initialize")
    wait_status(qtbot, win, "initialised")
    np.testing.assert_allclose(win.station.arm.state.positions, HOME, atol=0.03)


def torques(station):
    """Torque Enable of servos 1–7 as the virtual servos hold it."""
    return [station.workcell.chain.servo(i).read(TORQUE_ENABLE, 1)[1][0] for i in range(1, 8)]


def wait_frames(qtbot, win, n=3):
    """Wait until ``n`` more frames have been shown."""
    start = win.frames_shown
    qtbot.waitUntil(lambda: win.frames_shown >= start + n, timeout=10000)


def true_pixel(station, point):
    """Raw pixel where the true (simulated) camera sees world ``point`` (mm)."""
    truth = station.camera.ground_truth()
    return project_world([point], invert(truth.T_world_camera), truth.K, truth.distortion)[0]

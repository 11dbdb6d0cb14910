"""The window on the simulated workcell: title, views, the hover readout against ground truth, e-stop timing."""

import re

import numpy as np
import pytest
from gui_helpers import calibrate, initialize, press, torques, true_pixel, wait_frames
from PyQt6.QtCore import QPoint, Qt

from armlab.gui.views import BIRDSEYE, VIEWS
from armlab.planning.motion import move_to

NUMBER = r"[-+]?\d+(?:\.\d+)?"
FAST_PNG = 80
"""QImage.save quality for PNG: light compression, ten times faster than the default."""


def hover(qtbot, win, u, v):
    """Move the mouse over image pixel (u, v) of the current view and wait for the next frame's readout."""
    point = win.video.to_widget(u, v)
    qtbot.mouseMove(win.video, QPoint(round(point.x()), round(point.y())))
    wait_frames(qtbot, win, 2)
    return win.pixel_label.text(), win.world_label.text()


def world_of(text):
    values = [float(v) for v in re.findall(NUMBER, text)]
    assert len(values) == 3, text
    return np.array(values)


def test_window_opens_on_the_simulated_workcell(qtbot, window):
    wait_frames(qtbot, window, 2)
    assert "SIMULATION" in window.windowTitle()
    assert "simulated workcell" in window.status_label.text()
    assert (window.result.image.width(), window.result.image.height()) == (1280, 720)
    assert window.buttons["EMERGENCY STOP"].isEnabled()


def test_hover_shows_dashes_without_calibration_and_outside_the_image(qtbot, window):
    pixel, world = hover(qtbot, window, 640, 360)
    assert re.fullmatch(r"\(640, 360, \d+ mm\)", pixel), pixel
    assert world == "(—, —, —)"
    window.resize(1750, 1400)  # letterbox bands above and below the image
    qtbot.waitUntil(lambda: window.video.image_rect()[1] > 10)
    qtbot.mouseMove(window.video, QPoint(window.video.width() // 2, 3))
    assert window.pixel_label.text() == "(—, —, —)" and window.world_label.text() == "(—, —, —)"


def test_hover_reports_the_ground_truth_within_3_mm(qtbot, window):
    calibrate(qtbot, window)
    station = window.station
    cubes = [o for o in station.camera.ground_truth().objects if o.kind == "cube"]
    assert cubes
    for cube in cubes:
        top = np.array([cube.x, cube.y, cube.z + cube.dims[2]])
        _, text = hover(qtbot, window, *true_pixel(station, top))
        assert np.linalg.norm(world_of(text) - top) < 3.0, (cube.color, text, top)

    board_point = np.array([150.0, 375.0, 0.0])
    assert all(np.hypot(o.x - board_point[0], o.y - board_point[1]) > 80 for o in cubes)
    window.set_view(BIRDSEYE)
    wait_frames(qtbot, window, 2)
    view_pixel = window.result.calibration.birdseye.world_to_view @ np.array([*board_point[:2], 1.0])
    _, text = hover(qtbot, window, *(view_pixel[:2] / view_pixel[2]))
    assert np.linalg.norm(world_of(text) - board_point) < 3.0, text


def test_every_view_renders_and_is_saved_as_a_screenshot(qtbot, window, tmp_path):
    calibrate(qtbot, window)
    press(qtbot, window, "Detect blocks")
    qtbot.waitUntil(lambda: window.result.overlays.blocks is not None, timeout=10000)
    cube = next(o for o in window.station.camera.ground_truth().objects if o.kind == "cube")
    hover(qtbot, window, *true_pixel(window.station, [cube.x, cube.y, cube.z + cube.dims[2]]))
    for name in VIEWS:
        window.set_view(name)
        if name == "Tags":
            qtbot.waitUntil(lambda: len(window.result.overlays.tags) == 4, timeout=10000)
        qtbot.waitUntil(lambda n=name: window.result.view == n, timeout=5000)
        image = window.result.image
        assert (image.width(), image.height()) == (1280, 720)
        assert "Not calibrated" not in window.status_label.text()
        slug = name.lower().replace("'", "").replace("-", "")
        assert image.save(str(tmp_path / f"view-{slug}.png"), "PNG", FAST_PNG)
        assert window.grab().save(str(tmp_path / f"window-{slug}.png"), "PNG", FAST_PNG)


@pytest.mark.parametrize("trigger", ["button", "space", "escape"])
def test_estop_during_a_move_turns_every_servo_off_within_50_ms(qtbot, realtime_window, trigger):
    """Within 50 ms of the station's clock (the workcell's simulated time, paced to real time here so the e-stop
    lands mid-move), from the moment the GUI thread hands the e-stop to the arm; the watcher takes part in
    simulated time, so it sees the torque go off to the next 0.5 ms of it however busy the computer. How long it
    takes on the computer's own clock is measured by benchmarks/bus.py."""
    window = realtime_window
    initialize(qtbot, window)
    station = window.station
    clock = station.clock
    window.machine.start("repeat", move_to(station, [1.0, 0.3, -0.2, 0.4, 0.5], 1.0 / 6.0), "moving")  # 6 s
    qtbot.waitUntil(lambda: np.max(np.abs(station.arm.state.velocities)) > 0.1, timeout=5000)
    torque_off_at = []

    def watch_servos():
        while any(torques(station)) and clock.now() - began < 2.0:
            clock.sleep(0.0005)
        torque_off_at.append(clock.now())

    pressed_at = []
    estop = station.control.estop

    def recorded_estop(*args, **kwargs):  # when the GUI thread, however slow, hands the e-stop to the arm
        pressed_at.append(clock.now())
        return estop(*args, **kwargs)

    station.control.estop = recorded_estop
    watcher = clock.thread(watch_servos, "torque-watcher")
    began = clock.now()
    watcher.start()
    if trigger == "button":
        press(qtbot, window, "EMERGENCY STOP")
    else:
        window.activateWindow()
        qtbot.keyClick(window, Qt.Key.Key_Space if trigger == "space" else Qt.Key.Key_Escape)
    watcher.join()
    elapsed = torque_off_at[0] - pressed_at[0]
    assert not any(torques(station))
    assert elapsed < 0.050, f"{elapsed * 1000:.1f} ms of the station's clock"
    assert window.machine.state == "estop"
    qtbot.waitUntil(lambda: "EMERGENCY STOP" in window.status_label.text(), timeout=2000)
    stopped_at = station.arm.state.positions
    qtbot.wait(300)
    assert np.max(np.abs(station.arm.state.positions - stopped_at)) < 0.02

"""Every button of the window does what it says, on the simulated workcell."""

import csv
import dataclasses

import numpy as np
import pytest
from gui_helpers import calibrate, initialize, press, torques, true_pixel, wait_idle, wait_status
from PyQt6.QtCore import QPoint, Qt

from armlab.kinematics.geometry import SLEEP
from armlab.vision.colors import load_colors


def test_arm_buttons_move_the_arm_and_switch_the_torque(qtbot, window):
    station = window.station
    initialize(qtbot, window)
    opening = station.arm.gripper_opening_mm
    press(qtbot, window, "Close gripper")
    qtbot.waitUntil(lambda: station.arm.gripper_status == "closed", timeout=10000)
    closed = station.arm.gripper_opening_mm
    assert closed < opening - 20
    press(qtbot, window, "Open gripper")
    qtbot.waitUntil(lambda: station.arm.gripper_status == "open", timeout=10000)
    assert station.arm.gripper_opening_mm > closed + 20

    press(qtbot, window, "Torque off")
    wait_status(qtbot, window, "Torque off — the arm is limp")
    assert not any(torques(station))
    press(qtbot, window, "Torque on")
    wait_status(qtbot, window, "Torque on")
    assert all(torques(station)[i - 1] for i in (1, 2, 4, 5, 6))

    press(qtbot, window, "Sleep")
    wait_status(qtbot, window, "Arm asleep")
    np.testing.assert_allclose(station.arm.state.positions, SLEEP, atol=0.03)


def test_readouts_show_the_arm_state(qtbot, window):
    qtbot.waitUntil(lambda: window.readouts.joints[1].text() != "—", timeout=5000)
    shoulder = float(window.readouts.joints[1].text().rstrip("°"))
    assert shoulder == pytest.approx(np.degrees(window.station.arm.state.positions[1]), abs=0.5)
    assert window.readouts.pose[2].text().endswith("mm")
    assert window.readouts.gripper.text().split()[1] == "mm"
    assert "waist" in window.readouts.health.text() and "°C" in window.readouts.health.text()


def test_direct_control_sliders_move_the_joint(qtbot, window):
    initialize(qtbot, window)
    window.sliders.enable.setChecked(True)
    assert window.machine.state == "manual"
    window.sliders.move_time.setValue(10)
    window.sliders.joints[0].setValue(30)
    qtbot.waitUntil(lambda: abs(np.degrees(window.station.arm.state.positions[0]) - 30) < 1.0, timeout=10000)
    window.sliders.enable.setChecked(False)
    assert window.machine.state == "idle"


def test_calibrate_reports_errors_and_a_failed_calibration_keeps_the_previous(qtbot, window, monkeypatch):
    station = window.station
    calibrate(qtbot, window)
    status = window.status_label.text()
    assert "px" in status and "mm" in status
    assert station.calibration_path.exists()
    saved, kept = station.calibration_path.read_bytes(), station.calibration

    frame = station.camera.latest()
    blind = dataclasses.replace(frame, depth=np.zeros_like(frame.depth))
    monkeypatch.setattr(station.camera, "latest", lambda: blind)
    press(qtbot, window, "Calibrate")
    status = wait_status(qtbot, window, "failed")
    assert "depth" in status and "previous calibration stays" in status
    assert station.calibration is kept and station.calibration_path.read_bytes() == saved


def test_camera_buttons_write_their_files(qtbot, window):
    station = window.station
    press(qtbot, window, "Save frame")
    status = wait_status(qtbot, window, "Frame saved to")
    folder = station.data_dir / "frames"
    assert [p.name for p in next(folder.iterdir()).iterdir()] and str(folder) in status
    assert (next(folder.iterdir()) / "depth.png").exists()

    press(qtbot, window, "Calibration report")
    wait_status(qtbot, window, "press Calibrate first")
    calibrate(qtbot, window)
    press(qtbot, window, "Calibration report")
    wait_status(qtbot, window, "Calibration report written")
    assert list((station.data_dir / "reports").glob("*/report.json"))

    press(qtbot, window, "Record camera session")
    wait_status(qtbot, window, "Recording the camera session")
    qtbot.waitUntil(lambda: window.worker._recorder is not None and window.worker._recorder.frames_written >= 5,
                    timeout=30000)  # however slow the computer
    press(qtbot, window, "Record camera session")
    status = wait_status(qtbot, window, "Camera session saved")
    recordings = list((station.data_dir / "recordings").glob("*.db3"))
    assert len(recordings) == 1 and recordings[0].stat().st_size > 100_000
    assert int(status.split("(")[-1].split()[0]) >= 5


def test_detect_blocks_lists_the_blocks_of_the_scene(qtbot, window):
    calibrate(qtbot, window)
    truth = [o for o in window.station.camera.ground_truth().objects if o.kind == "cube"]
    press(qtbot, window, "Detect blocks")
    assert window.result.view in ("Blocks", "Video")
    status = wait_status(qtbot, window, "found")
    assert status.startswith(f"{len(truth)} blocks found"), status
    for cube in truth:
        assert cube.color in status


def test_plots_follow_the_arm_and_export_png_and_csv(qtbot, window, tmp_path):
    initialize(qtbot, window)
    window.tabs.setCurrentIndex(1)
    qtbot.wait(300)
    assert window.grab().save(str(tmp_path / "window-plots.png"), "PNG", 80)
    press(qtbot, window, "Export plots (PNG + CSV)")
    wait_status(qtbot, window, "Plots exported")
    folder = window.station.data_dir / "plots"
    assert len(list(folder.glob("*.png"))) == 2
    with next(folder.glob("*.csv")).open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) > 10 and float(rows[-1]["tip_z_mm"]) > 0


def click_at(qtbot, window, u, v):
    point = window.video.to_widget(u, v)
    qtbot.mouseClick(window.video, Qt.MouseButton.LeftButton, pos=QPoint(round(point.x()), round(point.y())))


def test_click_to_grab_and_click_to_place_move_the_block(qtbot, window):
    press(qtbot, window, "Click to grab")
    wait_status(qtbot, window, "click on the video")
    click_at(qtbot, window, 640, 360)
    wait_status(qtbot, window, "No world point there")
    assert window.machine.state == "idle" and window.click_mode == "grab"

    initialize(qtbot, window)
    press(qtbot, window, "Sleep")
    wait_status(qtbot, window, "asleep")
    calibrate(qtbot, window)
    station = window.station
    cube = next(o for o in station.camera.ground_truth().objects if o.kind == "cube")
    click_at(qtbot, window, *true_pixel(station, [cube.x, cube.y, cube.z + cube.dims[2]]))
    assert window.machine.state == "click_grab" and window.click_mode is None
    wait_idle(qtbot, window, timeout=60000)
    assert f"Holding the {cube.color}" in window.status_label.text(), window.status_label.text()

    press(qtbot, window, "Click to place")
    target = np.array([-100.0, 150.0, 0.0])
    click_at(qtbot, window, *true_pixel(station, target))
    assert window.machine.state == "click_place"
    wait_idle(qtbot, window, timeout=60000)
    assert f"Placed the {cube.color}" in window.status_label.text(), window.status_label.text()


def test_event_buttons_start_their_event_at_the_chosen_level(qtbot, window):
    from armlab.gui.main_window import EVENT_BUTTONS

    calibrate(qtbot, window)
    window.confirm = lambda question: True  # each event abandons the one before it
    for caption, name in EVENT_BUTTONS:
        press(qtbot, window, caption)
        assert window.machine.state == name, (caption, window.status_label.text())
        assert "level 1 (time limit" in window.status_label.text()
    press(qtbot, window, "EMERGENCY STOP")
    initialize(qtbot, window)
    window.level.setCurrentIndex(2)
    press(qtbot, window, "To the sky")
    wait_status(qtbot, window, "has level 1 only")
    assert window.machine.state == "idle"
    press(qtbot, window, "Line 'em up")
    assert window.machine.state == "line_em_up" and "level 3" in window.status_label.text()


def test_colour_tuner_opens_on_the_latest_frame_and_saves_through_the_station(qtbot, window):
    press(qtbot, window, "Colour tuner")
    assert window.tuner is not None and window.tuner.isVisible()
    window.tuner.space.setCurrentText("YCrCb")
    window.tuner.save_button.click()
    perception = window.station.perception
    assert perception.colors.space == "YCrCb" and load_colors(perception.colors_path) == perception.colors
    wait_status(qtbot, window, "Colour table saved")
    window.tuner.close()

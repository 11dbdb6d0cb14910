"""Teach and repeat from the window: record waypoints with the gripper state, save, load, repeat; a corrupt
waypoint file is refused and nothing is loaded from it."""

import numpy as np
from gui_helpers import initialize, press, wait_idle, wait_status

POSES = (np.array([0.4, -0.2, 0.3, 0.5, 0.0]), np.array([-0.4, 0.1, 0.0, 0.6, 0.3]))


def move_with_sliders(qtbot, window, q):
    window.sliders.enable.setChecked(True)
    window.sliders.move_time.setValue(10)
    for slider, angle in zip(window.sliders.joints, q, strict=True):
        slider.setValue(round(np.degrees(angle)))
    qtbot.waitUntil(lambda: np.max(np.abs(window.station.arm.state.positions - np.round(np.degrees(q))
                                          * np.pi / 180)) < 0.02, timeout=15000)
    window.sliders.enable.setChecked(False)


def test_teach_save_load_and_repeat(qtbot, window, tmp_path):
    initialize(qtbot, window)
    move_with_sliders(qtbot, window, POSES[0])
    press(qtbot, window, "Record waypoint")
    wait_status(qtbot, window, "Waypoint 1 recorded (gripper open)")
    press(qtbot, window, "Close gripper")
    move_with_sliders(qtbot, window, POSES[1])
    press(qtbot, window, "Record waypoint")
    wait_status(qtbot, window, "Waypoint 2 recorded (gripper closed)")

    path = tmp_path / "taught.json"
    window.save_waypoints(path)
    wait_status(qtbot, window, "2 waypoints saved")
    press(qtbot, window, "Clear waypoints")
    wait_status(qtbot, window, "Waypoints cleared")
    assert window.teacher.waypoints == []
    window.load_waypoints(path)
    wait_status(qtbot, window, "2 waypoints loaded")

    window.repeat_count.setValue(2)
    press(qtbot, window, "Repeat")
    assert window.machine.state == "repeat"
    wait_idle(qtbot, window, timeout=60000)
    assert "Repeated 2 waypoints 2 time(s)" in window.status_label.text()
    np.testing.assert_allclose(window.station.arm.state.positions, np.round(np.degrees(POSES[1])) * np.pi / 180,
                               atol=0.03)


def test_a_corrupt_waypoint_file_is_refused(qtbot, window, tmp_path):
    initialize(qtbot, window)
    press(qtbot, window, "Record waypoint")
    wait_status(qtbot, window, "Waypoint 1 recorded")
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "armlab-waypoints", "version": 1, "waypoints": [{"joints": [0, 0')
    window.load_waypoints(bad)
    status = wait_status(qtbot, window, str(bad))
    assert "cannot read the waypoints" in status
    assert len(window.teacher.waypoints) == 1

"""What a new user meets first, in the window on the simulated workcell: sliders that show the arm, a status line
that follows the gripper, armed toggles that stand out, a detection summary that says when the arm is in the way,
and a replay at the sliders' moving time."""

import numpy as np
from gui_helpers import calibrate, initialize, press, wait_idle, wait_status


def _slider_angles(window):
    return [slider.value() for slider in window.sliders.joints]


def _arm_angles(window):
    return [int(round(np.degrees(a))) for a in window.station.arm.state.positions]


def _median_rgb(widget):
    image = widget.grab().toImage()
    pixels = [image.pixelColor(x, y).getRgb()[:3] for y in range(2, image.height() - 2, 2)
              for x in range(2, image.width() - 2, 2)]
    return np.median(np.array(pixels), axis=0)


def test_the_sliders_follow_the_arm_until_direct_control_takes_over(qtbot, window):
    qtbot.waitUntil(lambda: window.station.arm.state is not None, timeout=5000)
    qtbot.waitUntil(lambda: _slider_angles(window) == _arm_angles(window), timeout=5000)
    assert _slider_angles(window)[1] < -90, "the sliders show the sleeping arm, not zero"
    assert window.sliders.joint_values[1].text() == f"{_arm_angles(window)[1]:+d}°"
    initialize(qtbot, window)
    qtbot.waitUntil(lambda: _slider_angles(window) == [0] * 5, timeout=5000)
    window.sliders.enable.setChecked(True)
    window.sliders.move_time.setValue(10)
    window.sliders.joints[0].setValue(40)
    qtbot.waitUntil(lambda: abs(_arm_angles(window)[0] - 40) <= 1, timeout=10000)
    qtbot.wait(200)
    assert _slider_angles(window)[0] == 40, "while on, the sliders lead the arm"


def test_the_status_says_how_the_gripper_ended(qtbot, window):
    arm = window.station.arm
    initialize(qtbot, window)
    press(qtbot, window, "Close gripper")
    assert window.status_label.text() == "Closing the gripper…"
    wait_status(qtbot, window, "Gripper closed")
    assert arm.gripper_status == "closed"
    qtbot.waitUntil(lambda: "(closed)" in window.readouts.gripper.text(), timeout=2000)
    press(qtbot, window, "Open gripper")
    assert window.status_label.text() == "Opening the gripper…"
    wait_status(qtbot, window, "Gripper open")
    assert arm.gripper_status == "open"


def test_an_armed_toggle_stands_out(qtbot, window):
    armed, idle = window.buttons["Click to grab"], window.buttons["Click to place"]
    before = _median_rgb(armed)
    press(qtbot, window, "Click to grab")
    assert armed.isChecked() and not idle.isChecked()
    qtbot.wait(50)
    colour, plain = _median_rgb(armed), _median_rgb(idle)
    assert np.allclose(before, plain, atol=10), "unchecked, the two look alike"
    assert colour[2] > colour[0] + 100 and np.abs(colour - plain).max() > 100, f"checked is strong blue: {colour}"
    image = armed.grab().toImage()
    brightest = max(sum(image.pixelColor(x, image.height() // 2).getRgb()[:3]) for x in range(image.width()))
    assert brightest > 700, "light text on it"
    for caption in ("Detect blocks", "Record camera session"):
        assert window.buttons[caption].isCheckable()
    press(qtbot, window, "Click to grab")
    qtbot.wait(50)
    assert np.allclose(_median_rgb(armed), plain, atol=10)


def test_detection_says_when_the_arm_hides_part_of_the_board(qtbot, window):
    calibrate(qtbot, window)
    press(qtbot, window, "Detect blocks")
    asleep = wait_status(qtbot, window, "found")
    assert "hides" not in asleep, asleep
    press(qtbot, window, "Detect blocks")
    initialize(qtbot, window)
    press(qtbot, window, "Detect blocks")
    home = wait_status(qtbot, window, "found")
    assert "The arm hides part of the board" in home and "press Sleep or move it aside" in home, home


def test_repeat_takes_the_moving_time_the_slider_shows(qtbot, window):
    clock = window.station.clock
    initialize(qtbot, window)
    press(qtbot, window, "Record waypoint")
    wait_status(qtbot, window, "Waypoint 1 recorded")
    window.sliders.move_time.setValue(30)
    assert window.sliders.move_time_value.text() == "3.0 s"
    started = clock.now()
    press(qtbot, window, "Repeat")
    assert "3.0 s each" in window.status_label.text()
    wait_idle(qtbot, window, timeout=30000)
    assert "Repeated 1 waypoints 1 time(s)" in window.status_label.text()
    assert clock.now() - started >= 3.0

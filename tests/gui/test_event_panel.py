"""The event panel and the routine buttons on the simulated workcell: the clock and the live score while Pick 'n
sort level 1 runs, the result at its end with the result document and the window's picture saved; a second
routine while one runs asks first (No keeps the first, Yes abandons it and the log says so); the window at
1280×800 has the Events group and every button of its right column in view."""

import json
import re

from gui_helpers import calibrate, initialize, press
from PyQt6.QtCore import QPoint, QRect, QSize, QTimer
from PyQt6.QtGui import QImage
from PyQt6.QtWidgets import QApplication, QMessageBox

from armlab.gui.main_window import MAX_SIZE, default_size
from armlab.tasks.events import score

EVENT_TIMEOUT_MS = 240000
"""Upper bound (real ms) for Pick 'n sort level 1 (about 20 simulated s) in the window."""


def clock_s(panel) -> int:
    match = re.fullmatch(r"Time (\d+) of 180 s \(simulated\)", panel.clock_label.text())
    assert match, panel.clock_label.text()
    return int(match[1])


def clipped_buttons(window) -> list[str]:
    """Captions of the window's shown buttons that are not wholly in view."""
    return [caption for caption, button in window.buttons.items()
            if button.isVisible() and button.visibleRegion().boundingRect() != button.rect()]


def test_the_panel_shows_the_clock_and_the_live_score_then_the_result_and_saves_it(qtbot, window):
    initialize(qtbot, window)
    calibrate(qtbot, window)
    panel, clock = window.event_panel, window.station.clock
    assert not panel.isVisible()
    press(qtbot, window, "Pick 'n sort")
    assert panel.isVisible() and panel.running
    heading = panel.heading.text()
    assert "Pick 'n sort!" in heading and "level 1" in heading and "small left, large right" in heading, heading
    started = clock.now()
    qtbot.waitUntil(lambda: clock.now() - started >= 2.0 and clock_s(panel) >= 1, timeout=EVENT_TIMEOUT_MS)
    assert panel.running
    qtbot.waitUntil(lambda: re.fullmatch(r"Score: \d+ of 100 points", panel.score_label.text()) is not None,
                    timeout=EVENT_TIMEOUT_MS)

    qtbot.waitUntil(lambda: window.event_files is not None, timeout=EVENT_TIMEOUT_MS)
    json_path, png_path = window.event_files
    document = json.loads(json_path.read_text())
    assert document == panel.document
    world = window.station.workcell.world
    truth = score("pick_n_sort", 1, world.objects, document["time_s"], world.events)
    assert (document["score"], document["max_score"], document["details"]) == (
        truth.points, truth.max_points, list(truth.details))
    assert (document["event"], document["level"], document["status"], document["failure"]) == (
        "pick_n_sort", 1, "finished", "")
    assert document["last_message"].endswith("slots filled") and 0 < document["time_s"] < 180
    went = "finished" + ("" if truth.full else "; " + "; ".join(truth.details))
    assert panel.result_label.text() == (f"Result: {truth.points} of {truth.max_points} points in "
                                         f"{document['time_s']:.1f} s — {went}")
    assert not panel.running and abs(clock_s(panel) - document["time_s"]) <= 0.55  # both rounded
    if truth.points:
        assert "Placements: +" in panel.placements_label.text()

    assert json_path.parent == window.station.data_dir / "events"
    assert json_path.name.endswith("-pick_n_sort-L1.json") and png_path == json_path.with_suffix(".png")
    picture = QImage(str(png_path))
    assert (picture.width(), picture.height()) == (window.width(), window.height())
    status = window.status_label.text()
    assert f"{truth.points} of {truth.max_points} points" in status
    assert str(json_path) in status and str(png_path) in status


def test_a_second_routine_asks_first_no_keeps_it_and_yes_abandons_it(qtbot, window):
    initialize(qtbot, window)
    calibrate(qtbot, window)
    questions, answers = [], []
    window.confirm = lambda question: questions.append(question) or answers.pop(0)
    press(qtbot, window, "Line 'em up")
    assert window.machine.state == "line_em_up" and not questions

    answers += [False, False]
    press(qtbot, window, "Pick 'n stack")
    press(qtbot, window, "Initialize")
    assert questions == ["Abandon \"Line 'em up!\" and start \"Pick 'n stack!\"?",
                         "Abandon \"Line 'em up!\" and start \"Initialize\"?"]
    assert window.machine.state == "line_em_up" and window.machine.busy and window.event_panel.running
    assert window.status_label.text() == "Line 'em up! goes on"

    answers.append(True)
    press(qtbot, window, "Pick 'n stack")
    assert window.machine.state == "pick_n_stack" and window.event_panel.running
    assert window.event_panel.name == "pick_n_stack"
    qtbot.waitUntil(lambda: "Line 'em up! abandoned: Pick 'n stack! started" in window.log_panel.toPlainText(),
                    timeout=5000)
    qtbot.waitUntil(lambda: window.event_files is not None, timeout=10000)
    abandoned = json.loads(window.event_files[0].read_text())
    assert (abandoned["event"], abandoned["status"]) == ("line_em_up", "stopped: abandoned for Pick 'n stack!")

    press(qtbot, window, "EMERGENCY STOP")
    assert window.machine.state == "estop" and len(questions) == 3
    assert not window.event_panel.running


def test_the_question_is_a_real_message_box(qtbot, window):
    asked = []

    def answer():
        box = QApplication.activeModalWidget()
        asked.append(box.text())
        box.button(QMessageBox.StandardButton.Yes).click()

    QTimer.singleShot(0, answer)
    assert window.confirm('Abandon "Repeat" and start "Sleep"?') is True
    assert asked == ['Abandon "Repeat" and start "Sleep"?']


def test_the_window_fits_1280_by_800_with_the_events_group_and_every_button_in_view(qtbot, window):
    assert default_size(1280, 800)[1] < 800 and default_size(3840, 2160) == MAX_SIZE
    window.resize(1280, 800)
    qtbot.waitUntil(lambda: window.size() == QSize(1280, 800), timeout=5000)
    events = window.events_group
    qtbot.waitUntil(lambda: events.visibleRegion().boundingRect() == events.rect(), timeout=5000)
    assert window.rect().contains(QRect(events.mapTo(window, QPoint(0, 0)), events.size()))

    def all_in_view():
        assert clipped_buttons(window) == []

    qtbot.waitUntil(all_in_view, timeout=5000)  # retried until it holds; the last failure names the buttons
    assert window.minimumSizeHint().height() <= default_size(1280, 800)[1]

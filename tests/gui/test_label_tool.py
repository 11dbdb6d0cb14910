"""The labelling tool's window, offscreen: clicks add and select pieces at the right image pixels, the panel edits
the selected piece, drags move it, the keys undo and save, and the command line reports a bad folder."""

from __future__ import annotations

import math

import pytest
from PyQt6.QtCore import QPoint, Qt, QTimer
from PyQt6.QtWidgets import QApplication, QMessageBox

from armlab.cli.main import main
from armlab.gui.label_tool import LabelTool
from armlab.hardware.frame_folder import save_frame
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.scenes import make_scene
from armlab.vision.apriltags import TagDetector
from armlab.vision.calibration import calibrate
from armlab.vision.labelling import LabellingModel
from armlab.vision.truth import TRUTH_FILE, load_truth

EMPTY_PIXEL = (100.0, 600.0)
"""An image pixel (u, v) far from every block of the scene."""


@pytest.fixture(scope="module")
def scene():
    """Pick 'n sort level 2 (six blocks) and its calibration."""
    frame, _ = simulated_frame(make_scene("pick_n_sort", 2, seed=4), camera_seed=21)
    return frame, calibrate(frame, detector=TagDetector())


@pytest.fixture
def tool(qtbot, scene, tmp_path):
    frame, calibration = scene
    widget = LabelTool(LabellingModel(save_frame(frame, tmp_path / "frame"), frame, calibration))
    widget.resize(1000, 600)
    widget.show()
    qtbot.waitExposed(widget)
    widget.activateWindow()
    qtbot.waitActive(widget)
    yield widget
    if widget.model.dirty:
        _answer_the_question(QMessageBox.StandardButton.Discard)
    assert widget.close()
    widget.deleteLater()


def _widget_position(tool: LabelTool, u: float, v: float) -> QPoint:
    """Where image pixel (u, v) is shown in the image label: the pixmap is scaled to fit and centred."""
    label = tool.image
    shown, rect = label.pixmap(), label.contentsRect()
    scale = shown.width() / tool.model.frame.width
    x0 = rect.x() + (rect.width() - shown.width()) // 2
    y0 = rect.y() + (rect.height() - shown.height()) // 2
    return QPoint(round(x0 + (u + 0.5) * scale - 0.5), round(y0 + (v + 0.5) * scale - 0.5))


def _click(qtbot, tool: LabelTool, u: float, v: float) -> None:
    qtbot.mouseClick(tool.image, Qt.MouseButton.LeftButton, pos=_widget_position(tool, u, v))


def test_the_image_is_scaled_to_fit_and_centred(tool):
    shown, rect = tool.image.pixmap(), tool.image.contentsRect()
    assert shown.width() < tool.model.frame.width, "the frame is shown smaller than it is"
    assert shown.width() == rect.width() or shown.height() == rect.height()
    assert (rect.width() - shown.width()) + (rect.height() - shown.height()) > 20, "there is an offset to undo"


def test_a_click_on_empty_image_adds_a_piece_there_with_the_panels_values(qtbot, tool):
    n = len(tool.model.pieces)
    tool.color.setCurrentText("blue")
    tool.size.setCurrentText("small")
    tool.stack_level.setValue(1)
    _click(qtbot, tool, *EMPTY_PIXEL)
    assert len(tool.model.pieces) == n + 1
    piece = tool.model.pieces[n]
    assert math.hypot(piece.u - EMPTY_PIXEL[0], piece.v - EMPTY_PIXEL[1]) <= 2.0
    assert (piece.kind, piece.color, piece.size, piece.stack_level) == ("cube", "blue", "small", 1)
    assert tool.model.selected == n and "Added" in tool.status.text() and tool.windowTitle().endswith("*")


def test_clicking_a_piece_selects_it_and_the_panel_edits_it_with_undo(qtbot, tool):
    n = len(tool.model.pieces)
    target = tool.model.pieces[2]
    _click(qtbot, tool, target.u, target.v)
    assert tool.model.selected == 2 and len(tool.model.pieces) == n, "a click on a piece adds nothing"
    assert tool.color.currentText() == target.color and tool.pieces.currentRow() == 2
    new_color = "green" if target.color != "green" else "red"
    tool.color.setCurrentText(new_color)
    assert tool.model.pieces[2].color == new_color
    tool.size.setCurrentText("none")
    assert tool.model.pieces[2].size is None
    qtbot.keyClick(tool, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClick(tool, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert tool.model.pieces[2] == target and tool.color.currentText() == target.color


def test_dragging_a_piece_moves_it_in_one_undo_step(qtbot, tool):
    target = tool.model.pieces[0]
    start, end = _widget_position(tool, target.u, target.v), _widget_position(tool, *EMPTY_PIXEL)
    qtbot.mousePress(tool.image, Qt.MouseButton.LeftButton, pos=start)
    for step in range(1, 6):
        qtbot.mouseMove(tool.image, start + (end - start) * (step / 5))
    qtbot.mouseRelease(tool.image, Qt.MouseButton.LeftButton, pos=end)
    moved = tool.model.pieces[0]
    assert math.hypot(moved.u - EMPTY_PIXEL[0], moved.v - EMPTY_PIXEL[1]) <= 2.0
    assert "Moved piece 0" in tool.status.text()
    tool.undo_button.click()
    assert tool.model.pieces[0] == target


def test_the_delete_key_and_button_remove_the_selected_piece(qtbot, tool):
    n = len(tool.model.pieces)
    tool.pieces.setCurrentRow(1)
    assert tool.model.selected == 1
    qtbot.keyClick(tool, Qt.Key.Key_Delete)
    assert len(tool.model.pieces) == n - 1 and tool.model.selected is None
    tool.delete_button.click()
    assert len(tool.model.pieces) == n - 1 and "Select a piece" in tool.status.text()


def test_ctrl_s_writes_truth_json(qtbot, tool):
    _click(qtbot, tool, *EMPTY_PIXEL)
    qtbot.keyClick(tool, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    path = tool.model.folder / TRUTH_FILE
    assert load_truth(tool.model.folder) == tool.model.truth
    assert tool.status.text() == f"Saved {path} ({len(tool.model.pieces)} pieces)"
    assert not tool.model.dirty and not tool.windowTitle().endswith("*")


def _answer_the_question(button: QMessageBox.StandardButton) -> None:
    """Press ``button`` of the message box the window is about to open."""
    def press():
        box = QApplication.activeModalWidget()
        assert isinstance(box, QMessageBox), "closing with unsaved edits asks"
        box.button(button).click()

    QTimer.singleShot(0, press)


def test_closing_with_unsaved_edits_asks_and_can_be_cancelled(qtbot, tool):
    _click(qtbot, tool, *EMPTY_PIXEL)
    _answer_the_question(QMessageBox.StandardButton.Cancel)
    assert not tool.close() and tool.isVisible()
    _answer_the_question(QMessageBox.StandardButton.Save)
    assert tool.close() and load_truth(tool.model.folder) == tool.model.truth


def test_the_command_reports_a_bad_folder_or_truth_json(tmp_path, capsys, scene):
    assert main(["label", str(tmp_path / "missing")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("armlab: ") and "missing" in err
    folder = save_frame(scene[0], tmp_path / "frame")
    (folder / TRUTH_FILE).write_text("{not json")
    assert main(["label", str(folder)]) == 1
    assert TRUTH_FILE in capsys.readouterr().err
    assert (folder / TRUTH_FILE).read_text() == "{not json"

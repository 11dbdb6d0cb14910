"""The labelling tool: a frame folder's colour image with its hand labels drawn, edited with the mouse and a side
panel, saved to ``FRAME_DIR/truth.json`` (``armlab.vision.truth``).

The widget only wires controls to ``vision.labelling.LabellingModel``, which does the work. Mouse: a left click
on empty image adds a piece there (kind, colour, size and level from the panel), a click on a piece selects it,
dragging moves it; Delete removes the selected piece, Ctrl+Z undoes, Ctrl+S saves. From the command line::

    armlab label FRAME_DIR [--calibration FILE]

(without ``--calibration`` the frame's own tags calibrate the camera; the labels start from ``truth.json`` when
there is one, else from the station's detections).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from PyQt6.QtCore import QPointF, Qt, pyqtSignal
from PyQt6.QtGui import QCloseEvent, QImage, QKeySequence, QMouseEvent, QPixmap, QShortcut
from PyQt6.QtWidgets import (
    QApplication,
    QCheckBox,
    QComboBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QListWidget,
    QMessageBox,
    QPushButton,
    QSizePolicy,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from armlab.errors import ArmLabError
from armlab.vision.calibration import load_calibration
from armlab.vision.labelling import LabellingModel
from armlab.vision.truth import COLORS, KINDS, SIZES

NO_SIZE = "none"
MAX_STACK_LEVEL = 9
PANEL_WIDTH = 260


class ImageView(QLabel):
    """An image scaled to fit the label, reporting left-button presses, drags and releases in image pixels
    (u right, v down, px)."""

    pressed = pyqtSignal(float, float)
    dragged = pyqtSignal(float, float)
    released = pyqtSignal()

    def __init__(self, parent=None):
        super().__init__("No frame", parent)
        self.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Ignored)
        self.setMinimumSize(320, 180)
        self.setFocusPolicy(Qt.FocusPolicy.ClickFocus)  # a click ends an edit of the note before it selects
        self._full: QPixmap | None = None
        self._press_at: QPointF | None = None
        self._dragging = False

    def set_image(self, bgr: np.ndarray) -> None:
        """Show a BGR uint8 image, scaled to fit."""
        h, w = bgr.shape[:2]
        image = np.ascontiguousarray(bgr)
        self._full = QPixmap.fromImage(QImage(image.data, w, h, image.strides[0], QImage.Format.Format_BGR888).copy())
        self._fit()

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._fit()

    def _fit(self) -> None:
        if self._full is not None:
            self.setPixmap(self._full.scaled(self.contentsRect().size(), Qt.AspectRatioMode.KeepAspectRatio,
                                             Qt.TransformationMode.SmoothTransformation))

    def _geometry(self) -> tuple[float, float, float]:
        """(x offset, y offset, scale): where the shown pixmap's top-left lies in the label (widget px) and how
        many widget px one image px takes (the pixmap is centred in the contents rectangle)."""
        shown, rect = self.pixmap(), self.contentsRect()
        x0 = rect.x() + (rect.width() - shown.width()) // 2
        y0 = rect.y() + (rect.height() - shown.height()) // 2
        return x0, y0, shown.width() / self._full.width()

    def to_image(self, position: QPointF) -> tuple[float, float]:
        """The image pixel (u, v) under a widget position, clamped to the image."""
        x0, y0, scale = self._geometry()
        u = (position.x() - x0 + 0.5) / scale - 0.5
        v = (position.y() - y0 + 0.5) / scale - 0.5
        return min(max(u, 0.0), self._full.width() - 1.0), min(max(v, 0.0), self._full.height() - 1.0)

    def _on_image(self, position: QPointF) -> bool:
        x0, y0, _ = self._geometry()
        shown = self.pixmap()
        return x0 <= position.x() < x0 + shown.width() and y0 <= position.y() < y0 + shown.height()

    def mousePressEvent(self, event: QMouseEvent) -> None:
        position = event.position()
        if event.button() != Qt.MouseButton.LeftButton or self._full is None or not self._on_image(position):
            return
        self._press_at, self._dragging = position, False
        self.pressed.emit(*self.to_image(position))

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        if self._press_at is None:
            return
        position = event.position()
        if not self._dragging and (position - self._press_at).manhattanLength() < QApplication.startDragDistance():
            return
        self._dragging = True
        self.dragged.emit(*self.to_image(position))

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        if self._press_at is not None and event.button() == Qt.MouseButton.LeftButton:
            self._press_at = None
            self.released.emit()


class LabelTool(QWidget):
    """Label the pieces of one frame folder by hand; every action goes to ``model``."""

    def __init__(self, model: LabellingModel, parent=None):
        super().__init__(parent)
        self.model = model
        self._updating = False
        self._dragging: int | None = None
        self._moved = False
        self.image = ImageView()
        self.kind = _combo(KINDS)
        self.color = _combo(COLORS)
        self.size = _combo((*SIZES, NO_SIZE))
        self.stack_level = QSpinBox()
        self.stack_level.setRange(0, MAX_STACK_LEVEL)
        self.on_board = QCheckBox("on the board")
        self.on_board.setChecked(True)
        self.touching = QCheckBox("touching another piece")
        self.note = QLineEdit()
        self.pieces = QListWidget()
        self.delete_button = QPushButton("Delete")
        self.undo_button = QPushButton("Undo")
        self.save_button = QPushButton("Save")
        self.status = QLabel(model.start_message)
        self.status.setWordWrap(True)
        self._lay_out()
        self._connect()
        self.refresh()

    def _lay_out(self) -> None:
        form = QFormLayout()
        for caption, widget in (("Kind", self.kind), ("Colour", self.color), ("Size", self.size),
                                ("Stack level", self.stack_level), ("", self.on_board), ("", self.touching),
                                ("Note", self.note)):
            form.addRow(caption, widget)
        buttons = QHBoxLayout()
        for button in (self.delete_button, self.undo_button, self.save_button):
            buttons.addWidget(button)
        panel = QVBoxLayout()
        panel.addLayout(form)
        panel.addWidget(QLabel("Pieces"))
        panel.addWidget(self.pieces, 1)
        panel.addLayout(buttons)
        side = QWidget()
        side.setLayout(panel)
        side.setFixedWidth(PANEL_WIDTH)
        row = QHBoxLayout()
        row.addWidget(self.image, 1)
        row.addWidget(side)
        layout = QVBoxLayout(self)
        layout.addLayout(row, 1)
        layout.addWidget(self.status)

    def _connect(self) -> None:
        self.image.pressed.connect(self._pressed)
        self.image.dragged.connect(self._dragged)
        self.image.released.connect(self._released)
        self.kind.currentTextChanged.connect(lambda text: self._edit(kind=text))
        self.color.currentTextChanged.connect(lambda text: self._edit(color=text))
        self.size.currentTextChanged.connect(lambda text: self._edit(size=_size_of(text)))
        self.stack_level.valueChanged.connect(lambda level: self._edit(stack_level=level))
        self.on_board.toggled.connect(lambda checked: self._edit(on_board=checked))
        self.touching.toggled.connect(lambda checked: self._edit(touching=checked))
        self.note.editingFinished.connect(lambda: self._edit(note=self.note.text()))
        self.pieces.currentRowChanged.connect(self._row_selected)
        self.delete_button.clicked.connect(self.delete_selected)
        self.undo_button.clicked.connect(self.undo)
        self.save_button.clicked.connect(self.save)
        for key, action in ((QKeySequence.StandardKey.Delete, self.delete_selected),
                            (QKeySequence.StandardKey.Undo, self.undo), (QKeySequence.StandardKey.Save, self.save)):
            QShortcut(QKeySequence(key), self).activated.connect(action)

    # --- showing ----------------------------------------------------------------------------------------------

    def refresh(self) -> None:
        """Redraw the image, the list of pieces, the panel (from the selected piece) and the title."""
        self.image.set_image(self.model.overlay())
        self._updating = True
        self.pieces.clear()
        self.pieces.addItems([self.model.caption(i) for i in range(len(self.model.pieces))])
        self.pieces.setCurrentRow(-1 if self.model.selected is None else self.model.selected)
        self._show_selected()
        self._updating = False
        self.setWindowTitle(f"Label {self.model.folder}{' *' if self.model.dirty else ''}")

    def _show_selected(self) -> None:
        if self.model.selected is None:
            return
        piece = self.model.pieces[self.model.selected]
        self.kind.setCurrentText(piece.kind)
        self.color.setCurrentText(piece.color)
        self.size.setCurrentText(piece.size or NO_SIZE)
        self.stack_level.setValue(piece.stack_level)
        self.on_board.setChecked(piece.on_board)
        self.touching.setChecked(piece.touching)
        self.note.setText(piece.note)

    # --- editing ----------------------------------------------------------------------------------------------

    def _edit(self, **fields) -> None:
        """Apply a panel change to the selected piece (without one, the panel only sets what new pieces get)."""
        if self._updating or self.model.selected is None:
            return
        try:
            self.model.set(self.model.selected, **fields)
        except ValueError as error:
            self.status.setText(str(error))
        self.refresh()

    def _row_selected(self, row: int) -> None:
        if not self._updating:
            self.model.select(None if row < 0 else row)
            self.refresh()

    def _pressed(self, u: float, v: float) -> None:
        index = self.model.piece_at(u, v)
        if index is None:
            self.model.add(u, v, self.kind.currentText(), self.color.currentText(), _size_of(self.size.currentText()),
                           self.stack_level.value())
            self.status.setText(f"Added piece {self.model.selected} at ({u:.0f}, {v:.0f})")
        else:
            self.model.select(index)
            self.status.setText(f"Selected piece {self.model.caption(index)}")
        self._dragging, self._moved = self.model.selected, False
        self.refresh()

    def _dragged(self, u: float, v: float) -> None:
        if self._dragging is None:
            return
        self.model.move(self._dragging, u, v, merge=self._moved)
        self._moved = True
        self.refresh()

    def _released(self) -> None:
        if self._dragging is not None and self._moved:
            piece = self.model.pieces[self._dragging]
            self.status.setText(f"Moved piece {self._dragging} to ({piece.u:.0f}, {piece.v:.0f})")
        self._dragging = None

    def delete_selected(self) -> None:
        index = self.model.selected
        if index is None:
            self.status.setText("Select a piece to delete first (click it)")
            return
        self.model.delete(index)
        self.status.setText(f"Deleted piece {index}")
        self.refresh()

    def undo(self) -> None:
        if not self.model.can_undo:
            self.status.setText("Nothing to undo")
            return
        self.model.undo()
        self.status.setText("Undid the last edit")
        self.refresh()

    def save(self) -> None:
        try:
            path = self.model.save()
        except OSError as error:
            self.status.setText(f"Could not save {self.model.path}: {error}; the labels are kept — try again")
            return
        self.status.setText(f"Saved {path} ({len(self.model.pieces)} pieces)")
        self.refresh()

    def closeEvent(self, event: QCloseEvent) -> None:
        if self._may_close():
            event.accept()
        else:
            event.ignore()

    def _may_close(self) -> bool:
        """With unsaved labels, ask: save (close if that worked), discard (close) or cancel (stay open)."""
        if not self.model.dirty:
            return True
        buttons = (QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                   | QMessageBox.StandardButton.Cancel)
        answer = QMessageBox.question(self, "Unsaved labels", f"Save the labels of {self.model.folder}?", buttons,
                                      QMessageBox.StandardButton.Save)
        if answer == QMessageBox.StandardButton.Save:
            self.save()
            return not self.model.dirty
        return answer == QMessageBox.StandardButton.Discard


def _combo(items) -> QComboBox:
    combo = QComboBox()
    combo.addItems(items)
    return combo


def _size_of(text: str) -> str | None:
    return None if text == NO_SIZE else text


def run_label(args: argparse.Namespace) -> int:
    """Open the labelling tool on ``args.frame_dir`` (``args.calibration``: an optional calibration file); 1 with
    an ``armlab:`` line on stderr for a bad frame folder, truth.json or calibration file, else the Qt event loop's
    exit code."""
    try:
        calibration = load_calibration(args.calibration) if args.calibration else None
        model = LabellingModel.open(args.frame_dir, calibration)
    except ArmLabError as error:
        print(f"armlab: {error}", file=sys.stderr)
        return 1
    app = QApplication.instance() or QApplication(sys.argv[:1])
    tool = LabelTool(model)
    tool.resize(1280, 760)
    tool.show()
    return app.exec()

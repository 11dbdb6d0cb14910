"""The colour tuner: sliders for each colour's lower and upper bounds in HSV or YCrCb over a frame, with the mask
and the detections shown live, and a Save button that writes the colour file atomically.

The widget only wires controls to ``vision.color_tuning.ColorTuningModel``, which does the work. On a saved frame
folder it is ``armlab tune FRAME_DIR [--calibration FILE] [--colors FILE]`` (``cli/tune.py``). In the station,
``open_tuner`` opens it on the camera's latest frame with the station's colour table, and a saved table goes
through the station's ``Perception``: written to its data folder and used by every block detection from then on.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

from PyQt6.QtCore import Qt, pyqtSignal
from PyQt6.QtGui import QImage, QPixmap
from PyQt6.QtWidgets import (
    QComboBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from armlab.errors import ArmLabError
from armlab.vision.color_tuning import ColorTuningModel, mask_share
from armlab.vision.colors import CHANNEL_MAX, SPACES, ColorTable, save_colors

CHANNELS = {"HSV": ("H", "S", "V"), "YCrCb": ("Y", "Cr", "Cb")}
CHANNEL_UNITS = {
    "HSV": ("hue 0–179 (OpenCV: degrees ÷ 2; 0 red, 30 yellow, 60 green, 120 blue)", "saturation 0–255 (0 grey)",
            "value (brightness) 0–255"),
    "YCrCb": ("luma (brightness) 0–255", "red difference 0–255 (128 neutral)", "blue difference 0–255 (128 neutral)"),
}
"""What each channel's numbers mean, in OpenCV's 8-bit units."""
RANGE_HELP = ("A range is one box of lower–upper bounds on the three channels (inclusive); a colour is every pixel "
              "inside any of its ranges, so red has two, its hue wrapping round from 179 to 0. The sliders edit the "
              "range chosen here.")
PREVIEW_WIDTH = 800


class ColorTuner(QWidget):
    """Tune the colour table on one frame; ``saved`` carries the table written to ``path`` by ``write(table)``
    (default: ``save_colors`` to ``path``)."""

    saved = pyqtSignal(object)

    def __init__(self, table: ColorTable, path: str | Path, frame=None, calibration=None, parent=None,
                 write: Callable[[ColorTable], None] | None = None):
        super().__init__(parent)
        self.setWindowTitle("Colour tuner")
        self.model = ColorTuningModel(table, frame, calibration)
        self.path = Path(path)
        self.write = write or partial(save_colors, self.path)
        self._updating = False
        self.space = QComboBox()
        self.space.addItems(SPACES)
        self.space.setCurrentText(table.space)
        self.color = QComboBox()
        self.color.addItems(table.names)
        self.range_index = QSpinBox()
        self.range_index.setToolTip(RANGE_HELP)
        self.sliders: list[tuple[QLabel, QSlider, QSlider]] = []
        self.values: list[tuple[QLabel, QLabel]] = []
        """Each channel's lower and upper bound as numbers."""
        self.units: list[QLabel] = []
        bounds = QGridLayout()
        bounds.addWidget(QLabel("lower"), 0, 1)
        bounds.addWidget(QLabel("upper"), 0, 3)
        for row in range(3):
            lower, upper = QSlider(Qt.Orientation.Horizontal), QSlider(Qt.Orientation.Horizontal)
            label, units = QLabel(), QLabel()
            label.setMinimumWidth(30)
            shown = (QLabel(), QLabel())
            for slider, value, column in ((lower, shown[0], 1), (upper, shown[1], 3)):
                slider.valueChanged.connect(self._bounds_changed)
                value.setMinimumWidth(30)
                value.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                bounds.addWidget(slider, row + 1, column)
                bounds.addWidget(value, row + 1, column + 1)
            bounds.addWidget(label, row + 1, 0)
            bounds.addWidget(units, row + 1, 5)
            self.sliders.append((label, lower, upper))
            self.values.append(shown)
            self.units.append(units)
        self.image = QLabel("No frame")
        self.image.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.status = QLabel()
        self.save_button = QPushButton("Save")
        self.save_button.clicked.connect(self.save)
        top = QHBoxLayout()
        for caption, widget in (("Space", self.space), ("Colour", self.color), ("Range", self.range_index)):
            label = QLabel(caption)
            label.setToolTip(widget.toolTip())
            top.addWidget(label)
            top.addWidget(widget)
        top.addStretch(1)
        top.addWidget(self.save_button)
        layout = QVBoxLayout(self)
        self.range_help = QLabel(RANGE_HELP)
        self.range_help.setWordWrap(True)
        layout.addLayout(top)
        layout.addWidget(self.range_help)
        layout.addLayout(bounds)
        layout.addWidget(self.image, 1)
        layout.addWidget(self.status)
        self.space.currentTextChanged.connect(self._space_changed)
        self.color.currentTextChanged.connect(self._selection_changed)
        self.range_index.valueChanged.connect(self._selection_changed)
        self._selection_changed()

    def set_frame(self, frame, calibration=None) -> None:
        """Show another frame (a ``Frame``; detections need ``calibration``)."""
        self.model.set_frame(frame, calibration)
        self.refresh()

    def _space_changed(self, space: str) -> None:
        self.model.set_space(space)
        self._selection_changed()

    def _selection_changed(self, *_) -> None:
        """Load the selected range's bounds into the sliders."""
        name = self.color.currentText()
        self._updating = True
        count = self.model.range_count(name)
        self.range_index.setRange(1, count)
        self.range_index.setSuffix(f" of {count}")
        lower, upper = self.model.bounds(name, self._range())
        space = self.model.table.space
        for (label, lo, hi), units, channel, meaning, top, a, b in zip(
                self.sliders, self.units, CHANNELS[space], CHANNEL_UNITS[space], CHANNEL_MAX[space], lower, upper,
                strict=True):
            label.setText(channel)
            label.setToolTip(meaning)
            units.setText(meaning)
            for slider, value in ((lo, a), (hi, b)):
                slider.setRange(0, top)
                slider.setValue(value)
        self._updating = False
        self._show_values()
        self.refresh()

    def _range(self) -> int:
        """Index (from 0) of the range being edited (the box counts from 1)."""
        return self.range_index.value() - 1

    def _show_values(self) -> None:
        """Write the selected range's bounds beside their sliders."""
        lower, upper = self.model.bounds(self.color.currentText(), self._range())
        for (low, high), a, b in zip(self.values, lower, upper, strict=True):
            low.setText(str(a))
            high.setText(str(b))

    def _bounds_changed(self, *_) -> None:
        if self._updating:
            return
        lower = [lo.value() for _, lo, _ in self.sliders]
        upper = [max(hi.value(), lo.value()) for _, lo, hi in self.sliders]
        self.model.set_bounds(self.color.currentText(), self._range(), lower, upper)
        self._show_values()
        self.refresh()

    def refresh(self) -> None:
        """Redraw the mask and detections of the selected colour."""
        name = self.color.currentText()
        if self.model.frame is None:
            return
        try:
            image = self.model.overlay(name)
            found = self.model.detections()
        except ArmLabError as error:
            self.status.setText(str(error))
            return
        h, w = image.shape[:2]
        qimage = QImage(image.data, w, h, image.strides[0], QImage.Format.Format_BGR888).copy()
        self.image.setPixmap(QPixmap.fromImage(qimage).scaledToWidth(min(PREVIEW_WIDTH, w),
                                                                     Qt.TransformationMode.SmoothTransformation))
        share = mask_share(self.model.mask(name))
        self.status.setText(f"{name}: {100 * share:.1f}% of the frame in range; "
                            f"{len(found.blocks)} blocks, {len(found.distractors)} other objects")

    def save(self) -> None:
        try:
            self.write(self.model.table)
        except (OSError, ArmLabError) as error:
            self.status.setText(f"Could not save {self.path}: {error}")
            return
        self.status.setText(f"Saved {self.path}")
        self.saved.emit(self.model.table)


def open_tuner(parent, station) -> ColorTuner:
    """Open the tuner on the station camera's latest frame with the station's colour table; a saved table is
    written to the station's data folder and put in force by its ``Perception``."""
    perception = station.perception
    tuner = ColorTuner(perception.colors, perception.colors_path, parent=parent,
                       write=partial(perception.set_colors, save=True))
    tuner.setWindowFlag(Qt.WindowType.Window)
    frame = station.camera.latest()
    if frame is not None:
        tuner.set_frame(frame, station.calibration)
    tuner.show()
    return tuner


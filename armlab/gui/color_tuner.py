"""The colour tuner: sliders for each colour's lower and upper bounds in HSV or YCrCb over a frame, with the mask
and the detections shown live, and a Save button that writes the colour file atomically.

The widget only wires controls to ``vision.color_tuning.ColorTuningModel``, which does the work. Standalone::

    python -m armlab.gui.color_tuner FRAME_DIR [--calibration FILE] [--colors FILE]

(without ``--calibration`` the frame's own tags calibrate the camera; ``--colors`` is read and saved to, by
default the shipped ``resources/colors.json``). In the station, ``open_tuner`` opens it on the camera's latest
frame with the station's colour table, and a saved table goes through the station's ``Perception``: written to
its data folder and used by every block detection from then on.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from PyQt6.QtCore import Qt, pyqtSignal
from PyQt6.QtGui import QImage, QPixmap
from PyQt6.QtWidgets import (
    QApplication,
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
from armlab.vision.colors import CHANNEL_MAX, DEFAULT_COLORS_PATH, SPACES, ColorTable, load_colors, save_colors

CHANNELS = {"HSV": ("H", "S", "V"), "YCrCb": ("Y", "Cr", "Cb")}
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
        self.sliders: list[tuple[QLabel, QSlider, QSlider]] = []
        bounds = QGridLayout()
        bounds.addWidget(QLabel("lower"), 0, 1)
        bounds.addWidget(QLabel("upper"), 0, 2)
        for row in range(3):
            lower, upper = QSlider(Qt.Orientation.Horizontal), QSlider(Qt.Orientation.Horizontal)
            label = QLabel()
            label.setMinimumWidth(30)
            for slider in (lower, upper):
                slider.valueChanged.connect(self._bounds_changed)
            bounds.addWidget(label, row + 1, 0)
            bounds.addWidget(lower, row + 1, 1)
            bounds.addWidget(upper, row + 1, 2)
            self.sliders.append((label, lower, upper))
        self.image = QLabel("No frame")
        self.image.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.status = QLabel()
        self.save_button = QPushButton("Save")
        self.save_button.clicked.connect(self.save)
        top = QHBoxLayout()
        for caption, widget in (("Space", self.space), ("Colour", self.color), ("Range", self.range_index)):
            top.addWidget(QLabel(caption))
            top.addWidget(widget)
        top.addStretch(1)
        top.addWidget(self.save_button)
        layout = QVBoxLayout(self)
        layout.addLayout(top)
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
        self.range_index.setRange(0, self.model.range_count(name) - 1)
        lower, upper = self.model.bounds(name, self.range_index.value())
        space = self.model.table.space
        for (label, lo, hi), channel, top, a, b in zip(self.sliders, CHANNELS[space], CHANNEL_MAX[space], lower,
                                                      upper, strict=True):
            label.setText(channel)
            for slider, value in ((lo, a), (hi, b)):
                slider.setRange(0, top)
                slider.setValue(value)
        self._updating = False
        self.refresh()

    def _bounds_changed(self, *_) -> None:
        if self._updating:
            return
        lower = [lo.value() for _, lo, _ in self.sliders]
        upper = [max(hi.value(), lo.value()) for _, lo, hi in self.sliders]
        self.model.set_bounds(self.color.currentText(), self.range_index.value(), lower, upper)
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m armlab.gui.color_tuner", description=__doc__.splitlines()[0])
    parser.add_argument("frame_dir")
    parser.add_argument("--calibration", help="calibration record (default: calibrate from the frame's tags)")
    parser.add_argument("--colors", default=str(DEFAULT_COLORS_PATH), help="colour file to edit and save")
    args = parser.parse_args(argv)
    from armlab.cli.detect import calibration_for
    from armlab.hardware.frame_folder import load_frame

    app = QApplication.instance() or QApplication(sys.argv[:1])
    try:
        frame = load_frame(args.frame_dir)
        table = load_colors(args.colors) if Path(args.colors).exists() else load_colors()
        calibration = calibration_for(frame, args.calibration) if np.any(frame.depth) else None
    except ArmLabError as error:
        print(f"armlab: {error}", file=sys.stderr)
        return 1
    tuner = ColorTuner(table, args.colors, frame, calibration)
    tuner.refresh()
    tuner.show()
    return app.exec()


if __name__ == "__main__":
    sys.exit(main())

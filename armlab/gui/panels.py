"""Layout-only widgets of the main window: the readout column and the direct-control sliders. They show the
text ``readouts`` formats and report slider values; they hold no station logic.
"""

from __future__ import annotations

import math

from PyQt6.QtCore import Qt, pyqtSignal
from PyQt6.QtGui import QFont
from PyQt6.QtWidgets import QCheckBox, QFormLayout, QGridLayout, QGroupBox, QLabel, QSlider, QVBoxLayout, QWidget

from armlab.gui import readouts
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_UPPER

JOINT_LABELS = ("Base", "Shoulder", "Elbow", "Wrist angle", "Wrist rotate")
POSE_LABELS = ("X", "Y", "Z", "φ", "θ", "ψ")
MOVE_TIME_SCALE = 10.0
"""Moving-time slider units per second (the lab's: value / 10 s)."""
ACCEL_TIME_SCALE = 20.0
"""Accel-time slider units per second (the lab's: value / 20 s)."""


def _value_label() -> QLabel:
    label = QLabel(readouts.DASH)
    label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    label.setMinimumWidth(110)
    return label


class ReadoutPanel(QWidget):
    """Joint angles, tip pose, gripper opening and servo health."""

    def __init__(self, parent=None):
        super().__init__(parent)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.joints = [_value_label() for _ in JOINT_LABELS]
        self.pose = [_value_label() for _ in POSE_LABELS]
        self.gripper = _value_label()
        layout.addWidget(self._group("Joint angles", JOINT_LABELS, self.joints))
        layout.addWidget(self._group("End effector (world, ZYZ)", POSE_LABELS, self.pose))
        layout.addWidget(self._group("Gripper", ("Opening",), [self.gripper]))
        health = QGroupBox("Servos")
        self.health = QLabel(readouts.DASH)
        self.health.setFont(QFont("DejaVu Sans Mono", 8))
        QVBoxLayout(health).addWidget(self.health)
        layout.addWidget(health)

    @staticmethod
    def _group(title: str, names, values) -> QGroupBox:
        box = QGroupBox(title)
        form = QFormLayout(box)
        for name, value in zip(names, values, strict=True):
            form.addRow(f"{name}:", value)
        return box

    def show_state(self, state, gripper_status: str = "") -> None:
        for label, text in zip(self.joints, readouts.joint_texts(state), strict=True):
            label.setText(text)
        for label, text in zip(self.pose, readouts.pose_texts(state), strict=True):
            label.setText(text)
        self.gripper.setText(readouts.gripper_text(state, gripper_status))
        self.health.setText("\n".join(readouts.health_lines(state)))


class SliderPanel(QGroupBox):
    """Direct control: a checkbox, one slider per joint (deg, within its limits), moving and accel time."""

    moved = pyqtSignal()
    toggled = pyqtSignal(bool)

    def __init__(self, parent=None):
        super().__init__("Direct control", parent)
        grid = QGridLayout(self)
        self.enable = QCheckBox("Direct control (move the arm with the sliders)")
        self.enable.toggled.connect(self.toggled)
        grid.addWidget(self.enable, 0, 0, 1, 3)
        self.joints: list[QSlider] = []
        self.joint_values: list[QLabel] = []
        for row, (name, low, high) in enumerate(zip(JOINT_LABELS, JOINT_LOWER, JOINT_UPPER, strict=True), 1):
            slider = QSlider(Qt.Orientation.Horizontal)
            slider.setRange(math.ceil(math.degrees(low)), math.floor(math.degrees(high)))
            slider.valueChanged.connect(self._changed)
            value = QLabel("+0°")
            value.setMinimumWidth(48)
            grid.addWidget(QLabel(name), row, 0)
            grid.addWidget(slider, row, 1)
            grid.addWidget(value, row, 2)
            self.joints.append(slider)
            self.joint_values.append(value)
        self.move_time = self._time_slider(20)
        self.accel_time = self._time_slider(6)
        self.move_time_value, self.accel_time_value = QLabel(), QLabel()
        rows = len(JOINT_LABELS) + 1
        for offset, (name, slider, value) in enumerate(
            (("Moving time", self.move_time, self.move_time_value), ("Accel time", self.accel_time,
                                                                      self.accel_time_value))
        ):
            grid.addWidget(QLabel(name), rows + offset, 0)
            grid.addWidget(slider, rows + offset, 1)
            grid.addWidget(value, rows + offset, 2)
        self._show_values()
        self.set_sliders_enabled(False)

    def _time_slider(self, value: int) -> QSlider:
        slider = QSlider(Qt.Orientation.Horizontal)
        slider.setRange(1, 100)
        slider.setValue(value)
        slider.valueChanged.connect(self._show_values)
        return slider

    @property
    def moving_time_s(self) -> float:
        return self.move_time.value() / MOVE_TIME_SCALE

    @property
    def accel_time_s(self) -> float:
        return self.accel_time.value() / ACCEL_TIME_SCALE

    def joint_targets(self) -> list[float]:
        """The sliders' joint angles (rad)."""
        return [math.radians(s.value()) for s in self.joints]

    def set_joints(self, q) -> None:
        """Put the sliders at joint angles ``q`` (rad) without emitting ``moved``."""
        for slider, angle in zip(self.joints, q, strict=True):
            slider.blockSignals(True)
            slider.setValue(int(round(math.degrees(angle))))
            slider.blockSignals(False)
        self._show_values()

    def set_sliders_enabled(self, on: bool) -> None:
        for slider in self.joints:
            slider.setEnabled(on)

    def _changed(self) -> None:
        self._show_values()
        self.moved.emit()

    def _show_values(self) -> None:
        for slider, label in zip(self.joints, self.joint_values, strict=True):
            label.setText(f"{slider.value():+d}°")
        self.move_time_value.setText(f"{self.moving_time_s:.1f} s")
        self.accel_time_value.setText(f"{self.accel_time_s:.2f} s")

"""Live plots of the joint angles (deg) and the gripper tip position (world mm) over the last ``SPAN_S``
seconds, exportable as PNG and CSV.

``History`` is the rolling record (no Qt); ``PlotPanel`` draws it with pyqtgraph.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyqtgraph as pg
import pyqtgraph.exporters
from PyQt6.QtWidgets import QHBoxLayout, QWidget

from armlab.files import write_bytes_atomic
from armlab.kinematics.geometry import JOINT_NAMES

SPAN_S = 30.0
CAPACITY = 1200
TIP_NAMES = ("x", "y", "z")
COLUMNS = ("time_s", *(f"{n}_deg" for n in JOINT_NAMES), *(f"tip_{n}_mm" for n in TIP_NAMES))
PENS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4")


class History:
    """The last ``capacity`` samples of (time s, 5 joint angles deg, tip x, y, z mm)."""

    def __init__(self, capacity: int = CAPACITY):
        self._data = np.full((capacity, len(COLUMNS)), np.nan)
        self._count = 0

    def add(self, time_s: float, joints_rad, tip_mm) -> None:
        row = np.concatenate([[time_s], np.degrees(np.asarray(joints_rad, float)), np.asarray(tip_mm, float)])
        self._data = np.roll(self._data, -1, axis=0)
        self._data[-1] = row
        self._count = min(self._count + 1, len(self._data))

    @property
    def rows(self) -> np.ndarray:
        """The samples so far, oldest first (N × len(COLUMNS))."""
        return self._data[len(self._data) - self._count:]

    def csv_bytes(self) -> bytes:
        """The samples as CSV with a header row (COLUMNS)."""
        lines = [",".join(COLUMNS)]
        lines += [",".join("" if math.isnan(v) else f"{v:.4f}" for v in row) for row in self.rows]
        return ("\n".join(lines) + "\n").encode()


class PlotPanel(QWidget):
    """Two rolling plots side by side: joint angles and the tip position against time."""

    def __init__(self, history: History, parent=None):
        super().__init__(parent)
        self.history = history
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.joint_plot = self._plot("Joint angles", "deg")
        self.tip_plot = self._plot("Gripper tip (world)", "mm")
        self.joint_curves = [self.joint_plot.plot(pen=pg.mkPen(c, width=2), name=n)
                             for c, n in zip(PENS, JOINT_NAMES, strict=True)]
        self.tip_curves = [self.tip_plot.plot(pen=pg.mkPen(c, width=2), name=n)
                           for c, n in zip(PENS, TIP_NAMES, strict=False)]
        layout.addWidget(self.joint_plot)
        layout.addWidget(self.tip_plot)

    @staticmethod
    def _plot(title: str, unit: str) -> pg.PlotWidget:
        plot = pg.PlotWidget(title=title)
        plot.setBackground("w")
        plot.addLegend(offset=(5, 5))
        plot.setLabel("left", unit)
        plot.setLabel("bottom", "time", "s")
        plot.showGrid(x=True, y=True, alpha=0.3)
        return plot

    def refresh(self) -> None:
        rows = self.history.rows
        if len(rows) == 0:
            return
        recent = rows[rows[:, 0] >= rows[-1, 0] - SPAN_S]
        t = recent[:, 0]
        for i, curve in enumerate(self.joint_curves):
            curve.setData(t, recent[:, 1 + i])
        for i, curve in enumerate(self.tip_curves):
            curve.setData(t, recent[:, 6 + i])

    def export(self, folder: Path, stem: str) -> list[Path]:
        """Write ``stem``-joints.png, ``stem``-tip.png and ``stem``.csv into ``folder``; returns the paths."""
        folder.mkdir(parents=True, exist_ok=True)
        self.refresh()
        paths = []
        for name, plot in (("joints", self.joint_plot), ("tip", self.tip_plot)):
            path = folder / f"{stem}-{name}.png"
            pyqtgraph.exporters.ImageExporter(plot.plotItem).export(str(path))
            paths.append(path)
        csv_path = folder / f"{stem}.csv"
        write_bytes_atomic(csv_path, self.history.csv_bytes())
        return [*paths, csv_path]

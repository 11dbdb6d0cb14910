"""Live plots of the joint angles (deg) and the gripper tip position (world mm) over the last ``SPAN_S``
seconds, exportable as PNG and CSV.

``History`` is the rolling record (no Qt); ``PlotPanel`` draws it with pyqtgraph. Each plot's legend has its own
column right of the curves, so it never covers them. Exported images are laid out at ``EXPORT_SIZE`` whatever the
window's size, and drawn at ``EXPORT_SCALE`` times that: 1600 × 1000 px.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pyqtgraph as pg
import pyqtgraph.exporters
from PyQt6.QtCore import Qt
from PyQt6.QtWidgets import QGraphicsItem, QHBoxLayout, QSizePolicy, QWidget

from armlab.files import write_bytes_atomic
from armlab.kinematics.geometry import JOINT_NAMES

SPAN_S = 30.0
CAPACITY = 1200
TIP_NAMES = ("x", "y", "z")
COLUMNS = ("time_s", *(f"{n}_deg" for n in JOINT_NAMES), *(f"tip_{n}_mm" for n in TIP_NAMES))
PENS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4")
LEGEND_TEXT = ("10pt", "#202020")
"""Size and colour of the legend's names."""
EXPORT_SIZE = (800, 500)
"""Width and height (px) each plot is laid out at for export."""
EXPORT_SCALE = 2
"""Exported images have EXPORT_SCALE × EXPORT_SIZE pixels (text and lines drawn that much finer)."""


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


class PlotSpec(NamedTuple):
    """One plot: file-name part, title, y-axis unit, curve names, column of its first curve in ``History.rows``."""

    name: str
    title: str
    unit: str
    curves: tuple[str, ...]
    first_column: int


JOINT_PLOT = PlotSpec("joints", "Joint angles", "deg", JOINT_NAMES, COLUMNS.index(f"{JOINT_NAMES[0]}_deg"))
TIP_PLOT = PlotSpec("tip", "Gripper tip (world)", "mm", TIP_NAMES, COLUMNS.index("tip_x_mm"))


class PlotPanel(QWidget):
    """Two rolling plots side by side: joint angles and the tip position against time."""

    def __init__(self, history: History, parent=None):
        super().__init__(parent)
        self.history = history
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        self.joint_plot, self.joint_curves = make_plot(JOINT_PLOT)
        self.tip_plot, self.tip_curves = make_plot(TIP_PLOT)
        layout.addWidget(self.joint_plot)
        layout.addWidget(self.tip_plot)

    def refresh(self) -> None:
        self._draw(self.joint_curves, JOINT_PLOT)
        self._draw(self.tip_curves, TIP_PLOT)

    def export(self, folder: Path, stem: str) -> list[Path]:
        """Write ``stem``-joints.png and ``stem``-tip.png (1600 × 1000 px, the last SPAN_S seconds) and
        ``stem``.csv (every sample kept) into ``folder``; returns the paths."""
        folder.mkdir(parents=True, exist_ok=True)
        paths = []
        for spec in (JOINT_PLOT, TIP_PLOT):
            plot, curves = make_plot(spec)
            self._draw(curves, spec)
            path = folder / f"{stem}-{spec.name}.png"
            export_image(plot, path)
            paths.append(path)
        csv_path = folder / f"{stem}.csv"
        write_bytes_atomic(csv_path, self.history.csv_bytes())
        return [*paths, csv_path]

    def _draw(self, curves: list, spec: PlotSpec) -> None:
        """Set ``curves`` to the last SPAN_S seconds of ``spec``'s columns."""
        rows = self.history.rows
        if len(rows) == 0:
            return
        recent = rows[rows[:, 0] >= rows[-1, 0] - SPAN_S]
        for i, curve in enumerate(curves):
            curve.setData(recent[:, 0], recent[:, spec.first_column + i])


def make_plot(spec: PlotSpec) -> tuple[pg.PlotWidget, list]:
    """A white plot of ``spec``'s curves against time (s), with its legend in a column of its own right of the
    curves, at the top."""
    plot = pg.PlotWidget(title=spec.title)
    plot.setBackground("w")
    plot.setLabel("left", spec.unit)
    plot.setLabel("bottom", "time", "s")
    plot.showGrid(x=True, y=True, alpha=0.3)
    legend = pg.LegendItem(labelTextSize=LEGEND_TEXT[0], labelTextColor=LEGEND_TEXT[1])
    legend.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations, False)  # scaled with the export
    legend.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)
    layout = plot.plotItem.layout
    layout.addItem(legend, 0, 3, 4, 1)  # right of the (hidden) right axis, beside the title, curves and time axis
    layout.setAlignment(legend, Qt.AlignmentFlag.AlignTop)
    curves = []
    for colour, name in zip(PENS, spec.curves, strict=False):
        curve = plot.plot(pen=pg.mkPen(colour, width=2), name=name)
        legend.addItem(curve, name)
        curves.append(curve)
    return plot, curves


def export_image(plot: pg.PlotWidget, path: Path) -> None:
    """Write ``plot`` to the PNG ``path``, laid out at EXPORT_SIZE and drawn at EXPORT_SCALE times that."""
    item = plot.plotItem
    item.resize(*EXPORT_SIZE)
    item.layout.activate()
    exporter = pyqtgraph.exporters.ImageExporter(item)
    exporter.parameters()["width"] = EXPORT_SIZE[0] * EXPORT_SCALE  # the height follows, keeping the aspect
    exporter.export(str(path))

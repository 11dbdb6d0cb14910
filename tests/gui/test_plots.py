"""The plots' legends sit beside the curves with every name whole, live and in the exported images, and
"Export plots" writes images of EXPORT_SCALE × EXPORT_SIZE pixels (real pyqtgraph, offscreen)."""

import numpy as np
import pyqtgraph as pg
import pytest
from PyQt6.QtCore import QRectF
from PyQt6.QtGui import QImage

from armlab.gui.plots import (
    EXPORT_SCALE,
    EXPORT_SIZE,
    JOINT_PLOT,
    LEGEND_TEXT,
    History,
    PlotPanel,
    export_image,
    make_plot,
)
from armlab.kinematics.geometry import JOINT_NAMES


def history(samples: int = 200) -> History:
    """Joint angles sweeping ±60° and a tip moving over the board, at 20 Hz."""
    record = History()
    for i in range(samples):
        t = i / 20
        joints = np.radians(60 * np.sin(t + np.arange(len(JOINT_NAMES))))
        record.add(t, joints, (100 * np.cos(t), 250 + 50 * np.sin(t), 120 + 30 * np.sin(2 * t)))
    return record


def legend_of(plot: pg.PlotWidget) -> pg.LegendItem:
    (legend,) = [item for item in plot.plotItem.childItems() if isinstance(item, pg.LegendItem)]
    return legend


def check_legend_beside_curves(plot: pg.PlotWidget, names, shown_area: QRectF) -> None:
    """The legend (every name whole) is right of the curves, and it and the time axis lie within
    ``shown_area`` (the plot item's coordinates)."""
    legend = legend_of(plot)
    box, view = legend.geometry(), plot.plotItem.vb.geometry()  # both in the plot item's coordinates
    time_axis = plot.plotItem.getAxis("bottom").geometry()
    assert box.left() >= view.right() and time_axis.top() >= view.bottom() - 0.5
    assert shown_area.contains(box) and shown_area.contains(time_axis)
    assert [label.text for _, label in legend.items] == list(names)
    for _, label in legend.items:
        shown = legend.mapRectToParent(label.mapRectToParent(label.rect()))
        assert box.contains(shown)
        assert label.item.boundingRect().width() <= shown.width() + 0.5, f"{label.text} is cut"


def test_export_writes_large_images_and_the_csv(qtbot, tmp_path):
    panel = PlotPanel(history())
    qtbot.addWidget(panel)
    paths = panel.export(tmp_path / "plots", "run")
    assert [p.name for p in paths] == ["run-joints.png", "run-tip.png", "run.csv"]
    for path in paths[:2]:
        image = QImage(str(path))
        assert (image.width(), image.height()) == (EXPORT_SIZE[0] * EXPORT_SCALE, EXPORT_SIZE[1] * EXPORT_SCALE)
        assert image.width() >= 1600
    assert paths[2].read_text().splitlines()[0].startswith("time_s,waist_deg")


def test_exported_legend_is_beside_the_curves_with_every_name_whole(qtbot, tmp_path):
    plot, curves = make_plot(JOINT_PLOT)
    qtbot.addWidget(plot)
    rows = history().rows
    for i, curve in enumerate(curves):
        curve.setData(rows[:, 0], rows[:, JOINT_PLOT.first_column + i])
    export_image(plot, tmp_path / "joints.png")
    check_legend_beside_curves(plot, JOINT_NAMES, QRectF(0, 0, *EXPORT_SIZE))

    # The image: the legend's dark text is drawn beside the view box, and none of it inside.
    image = QImage(str(tmp_path / "joints.png")).convertToFormat(QImage.Format.Format_RGB888)
    pixels = np.frombuffer(image.constBits().asstring(image.sizeInBytes()), np.uint8)
    pixels = pixels.reshape(image.height(), image.bytesPerLine())[:, : 3 * image.width()].reshape(
        image.height(), image.width(), 3)
    text = np.all(np.abs(pixels.astype(int) - pg.mkColor(LEGEND_TEXT[1]).getRgb()[:3]) <= 24, axis=2)

    def region(rect):  # scene rectangle → its pixels in the image, which starts at the plot item's corner
        rect = rect.translated(-plot.plotItem.sceneBoundingRect().topLeft())
        return text[round(rect.top() * EXPORT_SCALE): round(rect.bottom() * EXPORT_SCALE),
                    round(rect.left() * EXPORT_SCALE): round(rect.right() * EXPORT_SCALE)]

    assert region(legend_of(plot).sceneBoundingRect()).sum() > 200
    assert region(plot.plotItem.vb.sceneBoundingRect()).sum() == 0


@pytest.mark.parametrize("size", [(1100, 175), (700, 220)])
def test_live_legends_are_beside_the_curves(qtbot, size):
    panel = PlotPanel(history())
    qtbot.addWidget(panel)
    panel.resize(*size)
    panel.show()
    panel.refresh()
    qtbot.waitUntil(lambda: panel.joint_plot.plotItem.vb.sceneBoundingRect().width() > 50, timeout=5000)
    for plot, names in ((panel.joint_plot, JOINT_NAMES), (panel.tip_plot, ("x", "y", "z"))):
        check_legend_beside_curves(plot, names, QRectF(plot.viewport().rect()))

"""The station window on the simulated workcell, offscreen, for the GUI tests (pytest-qt)."""

import pytest

from armlab.gui.main_window import MainWindow
from armlab.hardware.sim.scenes import make_scene
from armlab.station.station import build_simulated_station

SPEED = 4.0
"""The workcell's simulated time runs at most this many times real time."""


def _window(qtbot, data_dir, speed):
    station = build_simulated_station(data_dir, scene=make_scene("pick_n_sort", 1, 0), pace=speed)
    win = MainWindow(station)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitUntil(lambda: win.result is not None, timeout=10000)
    return win


@pytest.fixture
def window(qtbot, tmp_path):
    """A shown MainWindow on a fresh simulated station (pick 'n sort level 1), with its first frame shown."""
    win = _window(qtbot, tmp_path, SPEED)
    yield win
    win.shutdown()
    win.station.close()


@pytest.fixture
def realtime_window(qtbot, tmp_path):
    """The same with the workcell in real time, as on the hardware (for timing the e-stop)."""
    win = _window(qtbot, tmp_path, 1.0)
    yield win
    win.shutdown()
    win.station.close()

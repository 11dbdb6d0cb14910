"""The station window on the simulated workcell, offscreen, for the GUI tests (pytest-qt)."""

import pytest

from armlab.gui.main_window import MainWindow
from armlab.hardware.sim.scenes import make_scene
from armlab.tasks.session import simulated_station

SPEED = 4.0
"""The workcell clock runs this many times real time (camera and joint-state rates stay at real-time rates)."""


@pytest.fixture
def window(qtbot, tmp_path):
    """A shown MainWindow on a fresh simulated station (pick 'n sort level 1), with its first frame shown."""
    station = simulated_station(tmp_path, scene=make_scene("pick_n_sort", 1, 0), speed=SPEED)
    win = MainWindow(station)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitUntil(lambda: win.result is not None, timeout=10000)
    yield win
    win.shutdown()
    station.close()

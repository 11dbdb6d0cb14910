"""Simulated stations for the task tests: realistic arm imperfections, simulated time as fast as it goes."""

import pytest

from armlab.station.station import build_simulated_station
from armlab.tasks.session import start_up


def _run(station, state, routine, timeout=600.0):
    """Run a routine headless to its end; returns its final status message."""
    status = station.machine.run(state, routine, timeout=timeout)
    assert not station.machine.busy
    return status


@pytest.fixture
def run():
    """``run(station, state, routine)``: a routine run headless to its end, returning its status."""
    return _run


@pytest.fixture
def make_station(tmp_path):
    """Build a started (initialised, calibrated) station on ``scene``; closed after the test."""
    stations = []

    def make(scene, seed=0, calibrate=True, imperfections=None):
        station = build_simulated_station(tmp_path / f"station{len(stations)}", scene=scene, seed=seed,
                                          imperfections=imperfections)
        stations.append(station)
        if calibrate:
            status = _run(station, "initialize", start_up(station))
            assert station.calibration is not None, status
        return station

    yield make
    for station in stations:
        station.close()

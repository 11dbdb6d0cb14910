"""Simulated stations for the task tests: realistic arm imperfections, a clock 20× real time."""

import pytest

from armlab.tasks.session import simulated_station, start_up

SPEED = 10.0


def _run(station, state, routine, timeout=600.0):
    """Run a routine headless to its end; returns its final status message."""
    status = station.machine.run(state, routine, timeout=timeout)
    assert not station.machine.busy
    return status


@pytest.fixture
def speed():
    """The simulated clock's speed for the task tests (× real time)."""
    return SPEED


@pytest.fixture
def run():
    """``run(station, state, routine)``: a routine run headless to its end, returning its status."""
    return _run


@pytest.fixture
def make_station(tmp_path):
    """Build a started (initialised, calibrated) station on ``scene``; closed after the test."""
    stations = []

    def make(scene, seed=0, calibrate=True, imperfections=None):
        station = simulated_station(tmp_path / f"station{len(stations)}", scene=scene, seed=seed, speed=SPEED,
                                    imperfections=imperfections)
        stations.append(station)
        if calibrate:
            status = _run(station, "initialize", start_up(station))
            assert station.calibration is not None, status
        return station

    yield make
    for station in stations:
        station.close()

"""A simulated station for the state-machine and routine tests (virtual servos, world, rendered camera)."""

import pytest

from armlab.hardware.sim.scenes import make_scene
from armlab.station.station import build_simulated_station


@pytest.fixture
def station(tmp_path):
    """A station on the workcell, in simulated time (the test's thread takes part in it)."""
    st = build_simulated_station(tmp_path, scene=make_scene("pick_n_sort", 1, 0))
    yield st
    st.close()

"""A simulated station for the state-machine and routine tests (virtual servos, world, rendered camera)."""

import pytest

from armlab.hardware.sim.scenes import make_scene
from armlab.station import build_simulated_station


@pytest.fixture
def station(tmp_path):
    """A station on the workcell, with its clock running 4× real time."""
    st = build_simulated_station(tmp_path, scene=make_scene("pick_n_sort", 1, 0), speed=4.0)
    yield st
    st.close()

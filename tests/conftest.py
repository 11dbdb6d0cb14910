"""Test configuration shared by the whole suite: Qt runs offscreen, so no display is needed; one simulated frame
folder for the command-line tests."""

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import pytest  # noqa: E402

from armlab.hardware.frame_folder import save_frame  # noqa: E402
from armlab.hardware.sim.frames import simulated_frame  # noqa: E402


@pytest.fixture(scope="module")
def frame_dir(tmp_path_factory):
    """One simulated frame folder of the empty board, shared by the module (only read)."""
    folder = tmp_path_factory.mktemp("frame") / "frame"
    frame, _ = simulated_frame()
    save_frame(frame, folder)
    return folder

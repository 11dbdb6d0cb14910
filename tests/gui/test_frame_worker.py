"""The camera thread's worker: a failing camera or view becomes a status message, never a crash."""

import dataclasses

import pytest

from armlab.errors import HardwareError
from armlab.gui import frame_worker
from armlab.gui.frame_worker import FrameWorker
from armlab.gui.views import Overlays
from armlab.hardware.sim.frames import simulated_frame


class FlakyCamera:
    """Fails twice, then delivers ``n`` frames, then stops the worker."""

    def __init__(self, frame, n):
        self.frame, self.n, self.calls, self.worker = frame, n, 0, None

    def read(self, timeout):
        self.calls += 1
        if self.calls <= 2:
            raise HardwareError("camera unplugged: plug it back into a USB 3 port")
        if self.calls >= 2 + self.n:
            self.worker.stop()
        return dataclasses.replace(self.frame, frame_number=self.calls * 2)


@pytest.fixture(scope="module")
def frame():
    return simulated_frame(noise=False)[0]


def run_worker(camera, view):
    worker = FrameWorker(camera, Overlays, lambda: None)
    worker.view = view
    camera.worker = worker
    results, messages = [], []
    worker.frame_ready.connect(results.append)
    worker.message.connect(messages.append)
    worker.run()
    return results, messages


def test_a_failing_camera_is_reported_once_and_its_return_too(frame, monkeypatch):
    monkeypatch.setattr(frame_worker, "RETRY_S", 0.0)
    results, messages = run_worker(FlakyCamera(frame, 3), "Video")
    assert messages == ["Camera: camera unplugged: plug it back into a USB 3 port", "Camera frames are arriving again"]
    assert [r.frame.frame_number for r in results] == [6, 8, 10]
    assert [r.skipped for r in results] == [0, 1, 1]
    assert (results[0].image.width(), results[0].image.height()) == (1280, 720)
    assert results[0].rendered >= results[0].grabbed


def test_a_failing_view_is_reported_once_and_the_loop_goes_on(frame, monkeypatch):
    def broken(*args):
        raise ZeroDivisionError("bad overlay")

    monkeypatch.setattr(frame_worker, "RETRY_S", 0.0)
    monkeypatch.setattr(frame_worker, "render_view", broken)
    camera = FlakyCamera(frame, 3)
    results, messages = run_worker(camera, view="Grid")
    assert results == [] and camera.calls == 5
    assert messages[-1] == "Drawing the Grid view failed: bad overlay (details in the log)"
    assert messages.count(messages[-1]) == 1

"""RealSense recording and playback through the real pyrealsense2, plus the no-camera and no-libusb errors.

Recordings are written with pyrealsense2's software device (``armlab.hardware.recording``) and read back
through ``RealSensePlayback``. This machine has no camera, so the live path is covered only by its
no-device error.
"""

import builtins
import os

import numpy as np
import pytest

from armlab.errors import BadFileError, HardwareError
from armlab.hardware.camera import Camera, Frame
from armlab.hardware.realsense import (
    BadRecordingError,
    DeviceInfo,
    EndOfRecording,
    RealSenseCamera,
    RealSensePlayback,
    import_pyrealsense2,
    list_devices,
    run_camera_checks,
)
from armlab.hardware.recording import FrameRecorder, record_session

W, H = 1280, 720
K = np.array([[912.5, 0.0, 641.25], [0.0, 911.75, 359.5], [0.0, 0.0, 1.0]])
DISTORTION = np.array([0.125, -0.25, 0.001, -0.002, 0.05])


def make_frames(n=5, width=W, height=H, depth_scale=0.001, first=100):
    """Frames with gradients in every channel and a depth ramp that differs per frame."""
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    frames = []
    for i in range(n):
        color = np.stack([u % 256, v % 256, (u + v + 40 * i) % 256], axis=-1).astype(np.uint8)
        depth = (500 + u + 2 * v + 7 * i).astype(np.uint16)
        depth[: 10 + i, :20] = 0
        frames.append(
            Frame(
                color=color,
                depth=depth,
                K=K,
                distortion=DISTORTION,
                depth_scale=depth_scale,
                timestamp=12.0 + i / 30,
                frame_number=first + i,
            )
        )
    return frames


def read_all(playback: RealSensePlayback) -> list[Frame]:
    frames = []
    with pytest.raises(EndOfRecording, match="ended after"):
        while True:
            frames.append(playback.read(timeout=2.0))
    return frames


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    frames = make_frames()
    path = record_session(frames, tmp_path_factory.mktemp("rec") / "session.db3")
    return path, frames


def test_playback_returns_what_was_recorded_exactly(recording):
    path, frames = recording
    with RealSensePlayback(path) as playback:
        played = read_all(playback)
        assert playback.latest() is played[-1]
    assert [f.frame_number for f in played] == [f.frame_number for f in frames]
    for original, back in zip(frames, played, strict=True):
        assert np.array_equal(back.color, original.color)
        assert np.array_equal(back.depth, original.depth)
        assert np.array_equal(back.K, K) and np.array_equal(back.distortion, DISTORTION)
        assert back.depth_scale == 0.001
        assert back.timestamp == pytest.approx(original.timestamp, abs=1e-6)


def test_repeated_playbacks_deliver_every_frame(recording):
    path, frames = recording
    for _ in range(3):
        with RealSensePlayback(path) as playback:
            assert [f.frame_number for f in read_all(playback)] == [f.frame_number for f in frames]


def test_loop_replays_from_the_start(recording):
    path, frames = recording
    with RealSensePlayback(path, loop=True) as playback:
        numbers = [playback.read(timeout=2.0).frame_number for _ in range(len(frames) + 2)]
    first = [f.frame_number for f in frames]
    assert numbers == first + first[:2]


def test_other_depth_scales_and_sizes_round_trip(tmp_path):
    frames = make_frames(n=3, width=64, height=48, depth_scale=0.0001, first=0)
    with FrameRecorder(tmp_path / "small.db3") as recorder:
        for frame in frames:
            recorder.write(frame)
    with RealSensePlayback(tmp_path / "small.db3") as playback:
        played = read_all(playback)
    assert [f.frame_number for f in played] == [0, 1, 2]
    assert all(f.depth_scale == 0.0001 for f in played)
    assert all(np.array_equal(a.depth, b.depth) for a, b in zip(frames, played, strict=True))


class ListCamera(Camera):
    """A Camera serving prepared frames, standing in for any camera source (the simulated one, say)."""

    name = "list camera"

    def __init__(self, frames):
        self.frames = list(frames)

    def start(self):
        pass

    def stop(self):
        pass

    def read(self, timeout=1.0):
        return self.frames.pop(0)

    def latest(self):
        return None


def test_record_session_reads_count_frames_from_a_camera(tmp_path):
    frames = make_frames(n=4, width=64, height=48)
    path = record_session(ListCamera(frames), tmp_path / "cam.db3", count=3)
    with RealSensePlayback(path) as playback:
        assert [f.frame_number for f in read_all(playback)] == [100, 101, 102]


def test_recording_is_written_atomically(tmp_path):
    with pytest.raises(RuntimeError, match="camera failed"), FrameRecorder(tmp_path / "x.db3") as recorder:
        recorder.write(make_frames(n=1, width=64, height=48)[0])
        raise RuntimeError("camera failed")
    assert list(tmp_path.iterdir()) == []


def test_recording_to_bag_is_refused_with_the_reason(tmp_path):
    for make in (lambda: FrameRecorder(tmp_path / "x.bag"), lambda: RealSenseCamera(record_to=tmp_path / "x.bag")):
        with pytest.raises(BadRecordingError, match=r"x\.bag.*only \.db3.*x\.db3"):
            make()


def test_missing_recording(tmp_path):
    with pytest.raises(BadRecordingError, match="missing.db3 does not exist") as error:
        RealSensePlayback(tmp_path / "missing.db3").start()
    assert isinstance(error.value, HardwareError) and isinstance(error.value, BadFileError)


@pytest.mark.parametrize("content", [os.urandom(4096), b""], ids=["random bytes", "empty"])
def test_corrupt_recording(tmp_path, content):
    path = tmp_path / "broken.db3"
    path.write_bytes(content)
    with pytest.raises(BadRecordingError, match=r"cannot play .*broken\.db3: it is not a readable"):
        RealSensePlayback(path).start()
    assert path.read_bytes() == content


def test_read_before_start_says_so(recording):
    with pytest.raises(HardwareError, match="not started"):
        RealSensePlayback(recording[0]).read()


def test_no_camera_gives_the_clear_error():
    if list_devices():
        pytest.skip("a RealSense camera is connected")
    message = "No RealSense camera found — plug it into a USB 3 port; run `armlab doctor`"
    with pytest.raises(HardwareError, match=message):
        RealSenseCamera().start()
    checks = run_camera_checks()
    assert checks[0].ok and checks[0].name == "pyrealsense2"
    assert not checks[-1].ok and "USB 3" in checks[-1].fix
    assert "armlab doctor" not in checks[-1].detail


def test_device_info_usb_flag():
    d435 = DeviceInfo("Intel RealSense D435", "123", "5.16.0.1", "3.2", "D400")
    assert d435.usb_ok and not d435.is_l515
    l515 = DeviceInfo("Intel RealSense L515", "f0", "1.5.8.1", "2.1", "L500")
    assert not l515.usb_ok and l515.is_l515


@pytest.fixture
def libusb_missing(monkeypatch):
    """Make ``import pyrealsense2`` fail as it does where libusb-1.0-0 is absent.

    This is simulated by patching the import function: a missing libusb cannot exist here alongside the
    working install the other tests use.
    """
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "pyrealsense2":
            raise ImportError("libusb-1.0.so.0: cannot open shared object file: No such file or directory")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)


def test_missing_libusb_says_what_to_install(libusb_missing):
    message = r"install libusb-1.0-0 \(sudo apt-get install libusb-1.0-0\)"
    with pytest.raises(HardwareError, match=message):
        import_pyrealsense2()
    with pytest.raises(HardwareError, match=message):
        RealSenseCamera().start()
    [check] = run_camera_checks()
    assert not check.ok and check.fix == "sudo apt-get install libusb-1.0-0"

"""The live ``RealSenseCamera``: stream set-up, options, filters, unplug and reconnect, device checks.

A live RealSense and its unplugging cannot exist on this machine, so these tests run the camera against
``FakeRealSense``, a stand-in for the part of pyrealsense2's live-device API the camera uses (context,
pipeline, config, align, filters, options). Recording and playback are tested with the real pyrealsense2 in
``test_realsense.py``.
"""

import time
from types import SimpleNamespace as NS

import numpy as np
import pytest

from armlab.errors import HardwareError
from armlab.hardware import realsense
from armlab.hardware.realsense import RealSenseCamera, list_devices, run_camera_checks

INFO = NS(
    name="name", serial_number="serial", firmware_version="firmware", usb_type_descriptor="usb", product_line="line"
)
OPTION = NS(emitter_enabled="emitter", laser_power="laser", filter_smooth_alpha="alpha", filter_smooth_delta="delta")


class FakeDevice:
    def __init__(self, serial, name="Intel RealSense D435", line="D400", usb="3.2"):
        self.info = {"name": name, "serial": serial, "firmware": "5.16.0.1", "usb": usb, "line": line}
        self.options = {"emitter": 0.0, "laser": 150.0}

    def supports(self, key):  # the fake is its own depth sensor: camera info keys and options
        return key in self.info or key in self.options

    def get_info(self, key):
        return self.info[key]

    def first_depth_sensor(self):
        return self

    def get_option_range(self, option):
        return NS(min=0.0, max=360.0)

    def set_option(self, option, value):
        self.options[option] = value


class FakeFrame:
    def __init__(self, data, number, units=0.001):
        self.data, self.number, self.units = data, number, units

    def get_data(self):
        return self.data

    def get_frame_number(self):
        return self.number

    def get_timestamp(self):
        return 1000.0 * self.number / 30

    def get_units(self):
        return self.units


class FakeFrameset:
    def __init__(self, number, size):
        w, h = size
        self.color = FakeFrame(np.full((720, 1280, 3), number % 256, np.uint8), number)
        self.depth = FakeFrame(np.full((h, w), 800 + number, np.uint16), number)
        self.filtered_by = []

    def get_color_frame(self):
        return self.color

    def get_depth_frame(self):
        return self.depth

    def as_frameset(self):
        return self


class FakeFilter:
    def __init__(self, kind):
        self.kind, self.options = kind, {}

    def set_option(self, option, value):
        self.options[option] = value

    def process(self, frames):
        frames.filtered_by.append(self.kind)
        return frames


class FakeAlign:
    def __init__(self, stream):
        assert stream == "color"

    def process(self, frames):  # aligned depth has the colour frame's size
        frames.depth.data = np.resize(frames.depth.data, (720, 1280))
        return frames


class FakeConfig:
    def __init__(self):
        self.streams, self.serial, self.record = {}, None, None

    def enable_device(self, serial):
        self.serial = serial

    def enable_stream(self, stream, width, height, fmt, fps):
        self.streams[stream] = (width, height, fmt, fps)

    def enable_record_to_file(self, path):
        self.record = path


class FakeRealSense:
    """The pyrealsense2 names the live camera uses, over a set of devices a test can plug and unplug."""

    __version__ = "2.59.1"
    camera_info = INFO
    option = OPTION
    stream = NS(color="color", depth="depth")
    format = NS(bgr8="bgr8", z16="z16")
    config = FakeConfig
    align = FakeAlign

    def __init__(self, *devices):
        self.plugged = list(devices)
        self.configs, self.filters = [], []

    def context(self):
        return NS(query_devices=lambda: list(self.plugged))

    def pipeline(self):
        return FakePipeline(self)

    def temporal_filter(self):
        self.filters.append(FakeFilter("temporal"))
        return self.filters[-1]

    def hole_filling_filter(self):
        self.filters.append(FakeFilter("hole_filling"))
        return self.filters[-1]


class FakePipeline:
    def __init__(self, rs):
        self.rs, self.number, self.device = rs, 0, None

    def start(self, config):
        self.rs.configs.append(config)
        self.device = next((d for d in self.rs.plugged if d.info["serial"] == config.serial), None)
        if self.device is None:
            raise RuntimeError("No device connected")
        self.depth_size = config.streams["depth"][:2]
        intrinsics = NS(fx=900.5, fy=901.25, ppx=640.0, ppy=360.5, coeffs=[0.1, -0.2, 0.0, 0.0, 0.05])
        color = NS(as_video_stream_profile=lambda: NS(get_intrinsics=lambda: intrinsics))
        return NS(get_stream=lambda stream: color, get_device=lambda: self.device)

    def try_wait_for_frames(self, timeout_ms):
        time.sleep(0.005)
        if self.device not in self.rs.plugged:
            return False, None
        self.number += 1
        return True, FakeFrameset(self.number, self.depth_size)

    def stop(self):
        if self.device not in self.rs.plugged:
            raise RuntimeError("device disconnected")


@pytest.fixture
def fake(monkeypatch):
    rs = FakeRealSense(FakeDevice("111"), FakeDevice("222", name="Intel RealSense L515", line="L500", usb="2.1"))
    monkeypatch.setattr(realsense, "import_pyrealsense2", lambda: rs)
    return rs


def wait_until(condition, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.01)


def test_streams_aligned_frames_with_the_lab_settings(fake):
    with RealSenseCamera(laser_power=1000) as camera:
        frame = camera.read(timeout=2.0)
        later = camera.read(timeout=2.0)
        assert camera.connected and camera.status.startswith("streaming from RealSense Intel RealSense D435 (111)")
    config = fake.configs[0]
    assert config.serial == "111"
    assert config.streams == {"color": (1280, 720, "bgr8", 30), "depth": (1280, 720, "z16", 30)}
    assert fake.plugged[0].options == {"emitter": 1.0, "laser": 360.0}
    [temporal] = fake.filters
    assert temporal.options == {"alpha": 0.2, "delta": 80}
    assert frame.color.shape == (720, 1280, 3) and frame.depth.shape == (720, 1280)
    assert later.frame_number > frame.frame_number
    assert np.array_equal(frame.K, [[900.5, 0, 640.0], [0, 901.25, 360.5], [0, 0, 1]])
    assert np.array_equal(frame.distortion, [0.1, -0.2, 0.0, 0.0, 0.05])
    assert frame.depth_scale == 0.001 and camera.status == "stopped"


def test_l515_by_serial_uses_1024x768_depth_and_warns_about_usb2(fake):
    with RealSenseCamera(serial="222", filters=("temporal", "hole_filling"), emitter=None) as camera:
        frame = camera.read(timeout=2.0)
        assert "USB 2.1, use a USB 3 port" in camera.status
    assert fake.configs[0].streams["depth"] == (1024, 768, "z16", 30)
    assert fake.plugged[1].options == {"emitter": 0.0, "laser": 150.0}  # left as the device had them
    assert frame.depth.shape == (720, 1280)
    assert [f.kind for f in fake.filters] == ["temporal", "hole_filling"]


def test_unknown_serial_lists_the_connected_ones(fake):
    with pytest.raises(HardwareError, match="serial 333 .*connected: 111, 222"):
        RealSenseCamera(serial="333").start()


def test_unknown_filter_is_refused():
    with pytest.raises(ValueError, match="spatial"):
        RealSenseCamera(filters=("spatial",))


def test_unplug_is_reported_then_the_camera_reconnects_on_its_own(fake):
    device = fake.plugged[0]
    with RealSenseCamera(reconnect_s=0.1) as camera:
        camera.read(timeout=2.0)
        fake.plugged.remove(device)
        wait_until(lambda: not camera.connected)
        assert "RealSense Intel RealSense D435 (111) was unplugged" in camera.status
        assert "reconnecting every 0.1 s" in camera.status
        with pytest.raises(HardwareError, match="was unplugged — plug it back into a USB 3 port"):
            camera.read(timeout=0.2)
        fake.plugged.append(device)
        wait_until(lambda: camera.connected)
        assert camera.read(timeout=2.0).color.shape == (720, 1280, 3)
        assert camera.status.startswith("streaming")
    assert len(fake.configs) >= 2 and fake.configs[-1].serial == "111"


def test_read_times_out_with_a_clear_message(fake, monkeypatch):
    monkeypatch.setattr(FakePipeline, "try_wait_for_frames", lambda self, ms: (time.sleep(0.01), (False, None))[1])
    with RealSenseCamera() as camera, pytest.raises(HardwareError, match=r"no frame from .*111.* within 0.2 s"):
        camera.read(timeout=0.2)


def test_latest_does_not_wait(fake):
    camera = RealSenseCamera()
    assert camera.latest() is None
    with camera:
        frame = camera.read(timeout=2.0)
        assert camera.latest() is not None and camera.latest().frame_number >= frame.frame_number


def test_device_list_and_doctor_checks(fake):
    devices = list_devices()
    assert [(d.serial, d.usb_ok, d.is_l515) for d in devices] == [("111", True, False), ("222", False, True)]
    checks = run_camera_checks()
    usb = [c for c in checks if c.name == "RealSense USB 3"]
    assert [c.ok for c in usb] == [True, False]
    assert "USB 2.1" in usb[1].detail and "USB 3 port" in usb[1].fix

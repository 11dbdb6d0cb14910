"""Intel RealSense cameras through pyrealsense2: the live camera, playback of recordings, device checks.

pyrealsense2 is imported inside functions (``import_pyrealsense2``) so the rest of the station runs where
libusb or the package is missing. Every frame produced here is colour 1280×720 BGR with depth aligned to it
(raw depth units, ``depth_scale`` m per unit), K and distortion from the colour stream's factory calibration
(px; k1 k2 p1 p2 k3), and the timestamp in seconds on the camera's clock.

Recordings are rosbag2 ``.db3`` files (pyrealsense2 2.59 writes nothing else). A recording made by
``armlab.hardware.recording`` is marked with product line ``RECORDING_PRODUCT_LINE``: its depth is already
aligned, its colour and depth frames share frame numbers, and its first pair is a throwaway primer.
"""

from __future__ import annotations

import contextlib
import datetime
import logging
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armlab.clock import Clock, WallClock
from armlab.errors import BadFileError, HardwareError
from armlab.hardware.camera import Camera, Frame
from armlab.hardware.checks import Check, status_of

log = logging.getLogger(__name__)

LIBUSB_MESSAGE = "pyrealsense2 cannot load libusb; install libusb-1.0-0 (sudo apt-get install libusb-1.0-0)"
NO_CAMERA_FOUND = "No RealSense camera found — plug it into a USB 3 port"
NO_CAMERA_MESSAGE = f"{NO_CAMERA_FOUND}; run `armlab doctor`"
L515_NOTE = "an L515 is only supported by pyrealsense2 ≤ 2.54 (pip install 'pyrealsense2<2.55')"
RECORDING_PRODUCT_LINE = "ArmLab recording"
PRIMER_FRAME_NUMBER = 2**31 - 1
COLOR_SIZE = (1280, 720)
D400_DEPTH_SIZE = (1280, 720)
L515_DEPTH_SIZE = (1024, 768)
FPS = 30
FILTERS = ("temporal", "hole_filling")
TEMPORAL_ALPHA = 0.2
TEMPORAL_DELTA = 80
POLL_S = 0.05


class BadRecordingError(HardwareError, BadFileError):
    """A recording is missing, not a .db3 file, or unreadable; nothing was played from it."""


class EndOfRecording(HardwareError):
    """``RealSensePlayback.read`` reached the end of a recording played without ``loop``."""


def import_pyrealsense2():
    """The ``pyrealsense2`` module, or ``HardwareError`` saying what to install."""
    try:
        import pyrealsense2 as rs
    except ImportError as e:
        if "libusb" in str(e):
            raise HardwareError(LIBUSB_MESSAGE) from e
        raise HardwareError(f"pyrealsense2 is not importable ({e}); install it: pip install pyrealsense2") from e
    return rs


def check_db3_path(path: str | Path) -> Path:
    """``path`` as a Path if it names a .db3 file, else ``BadRecordingError`` (2.59 cannot write .bag)."""
    path = Path(path)
    if path.suffix != ".db3":
        raise BadRecordingError(
            f"cannot record to {path}: pyrealsense2 2.59 writes only .db3 (rosbag2) recordings, not "
            f"{path.suffix or 'extensionless'} files; name it {path.with_suffix('.db3').name}"
        )
    return path


def float32_value(x: float) -> float:
    """A float32 from librealsense as the shortest decimal that names it (0.0010000000474974513 → 0.001)."""
    return float(str(np.float32(x)))


def intrinsics_arrays(intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """K (3×3, px) and distortion (k1 k2 p1 p2 k3) from an ``rs.intrinsics``."""
    fx, fy, cx, cy = (float32_value(v) for v in (intrinsics.fx, intrinsics.fy, intrinsics.ppx, intrinsics.ppy))
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    distortion = np.array([float32_value(c) for c in intrinsics.coeffs[:5]])
    K.setflags(write=False)
    distortion.setflags(write=False)
    return K, distortion


def frame_from_frameset(frames, K: np.ndarray, distortion: np.ndarray) -> Frame | None:
    """A ``Frame`` copied out of an aligned ``rs.composite_frame``, or None if colour or depth is missing."""
    color_frame, depth_frame = frames.get_color_frame(), frames.get_depth_frame()
    if not color_frame or not depth_frame:
        return None
    color = np.array(color_frame.get_data(), dtype=np.uint8, copy=True)
    depth = np.array(depth_frame.get_data(), dtype=np.uint16, copy=True)
    color.setflags(write=False)
    depth.setflags(write=False)
    return Frame(
        color=color,
        depth=depth,
        K=K,
        distortion=distortion,
        depth_scale=float32_value(depth_frame.get_units()),
        timestamp=color_frame.get_timestamp() / 1000.0,
        frame_number=int(color_frame.get_frame_number()),
    )


def _info(device, key) -> str:
    return device.get_info(key) if device.supports(key) else ""


# ---------------------------------------------------------------------------------------------------- devices


@dataclass(frozen=True)
class DeviceInfo:
    """One connected RealSense: name, serial, firmware, USB type ("3.2", "2.1"…), product line ("D400", "L500")."""

    name: str
    serial: str
    firmware: str
    usb_type: str
    product_line: str

    @property
    def usb_ok(self) -> bool:
        """True when the camera runs over USB 3 (1280×720 colour + depth at 30 fps needs it)."""
        return self.usb_type.startswith("3")

    @property
    def is_l515(self) -> bool:
        return self.product_line == "L500" or "L515" in self.name


def list_devices() -> list[DeviceInfo]:
    """The RealSense cameras connected now (``HardwareError`` if pyrealsense2 cannot load)."""
    rs = import_pyrealsense2()
    return [_device_info(d, rs) for d in rs.context().query_devices()]


def _device_info(device, rs) -> DeviceInfo:
    ci = rs.camera_info
    return DeviceInfo(
        name=_info(device, ci.name),
        serial=_info(device, ci.serial_number),
        firmware=_info(device, ci.firmware_version),
        usb_type=_info(device, ci.usb_type_descriptor),
        product_line=_info(device, ci.product_line),
    )


def run_camera_checks() -> list[Check]:
    """Checks for ``armlab doctor``: pyrealsense2 loads, a camera is connected, each camera is on USB 3."""
    try:
        rs = import_pyrealsense2()
    except HardwareError as e:
        fix = "sudo apt-get install libusb-1.0-0" if "libusb" in str(e) else "pip install pyrealsense2"
        return [Check("pyrealsense2", "problem", str(e), fix)]
    checks = [Check("pyrealsense2", "ok", f"pyrealsense2 {rs.__version__} loaded")]
    devices = list_devices()
    if not devices:
        fix = f"plug the camera into a USB 3 port with its own cable; {L515_NOTE}"
        return [*checks, Check("RealSense camera", "problem", NO_CAMERA_FOUND, fix)]
    for d in devices:
        found = f"{d.name} (serial {d.serial}, firmware {d.firmware})"
        checks.append(Check("RealSense camera", "ok", f"found {found}"))
        usb = f"{d.name} {d.serial} is on USB {d.usb_type or 'of unknown type'}"
        fix = "" if d.usb_ok else "plug it into a USB 3 port (blue or SS-marked) with a USB 3 cable"
        checks.append(Check("RealSense USB 3", status_of(d.usb_ok), usb, fix))
    return checks


# ---------------------------------------------------------------------------------------------------- live camera


class RealSenseCamera(Camera):
    """A live D400 or L515: colour 1280×720 @ 30 fps bgr8, depth aligned to colour by ``rs.align``.

    The D400 streams depth 1280×720 z16; the L515 streams depth 1024×768 z16 (the lab's setting) and needs
    pyrealsense2 ≤ 2.54 — newer releases do not list it at all. ``filters`` picks from "temporal"
    (alpha 0.2, delta 80, persistence left at its default 3 — the lab's settings) and "hole_filling"
    (default mode, farthest from around), applied to depth before alignment. ``emitter`` switches the
    projector on/off and ``laser_power`` sets it (device units, clipped to the device's range) where the
    device supports them; None leaves the device's setting. ``record_to`` records the raw streams to a .db3.

    A capture thread keeps the newest frame. If the camera is unplugged, ``status`` says so and the thread
    tries to reopen it every ``reconnect_s`` seconds until it returns; ``connected`` is False meanwhile and
    ``read`` raises ``HardwareError`` with the status. A recording ends when the camera is unplugged.
    """

    name = "RealSense"

    def __init__(
        self,
        serial: str | None = None,
        filters: Iterable[str] = ("temporal",),
        emitter: bool | None = True,
        laser_power: float | None = None,
        record_to: str | Path | None = None,
        clock: Clock | None = None,
        reconnect_s: float = 1.0,
    ):
        self.filters = tuple(filters)
        unknown = set(self.filters) - set(FILTERS)
        if unknown:
            raise ValueError(f"unknown RealSense filters {sorted(unknown)}; choose from {FILTERS}")
        self.serial = serial
        self.emitter = emitter
        self.laser_power = laser_power
        self.record_to = None if record_to is None else check_db3_path(record_to)
        self.clock = clock or WallClock()
        self.reconnect_s = reconnect_s
        self._cond = threading.Condition()
        self._latest: Frame | None = None
        self._sequence = 0
        self._returned = 0
        self._status = "stopped"
        self._connected = False
        self._running = False
        self._thread: threading.Thread | None = None
        self._pipeline = None
        self._rs = None

    @property
    def status(self) -> str:
        """A one-line, human-readable state: streaming, unplugged and reconnecting, stopped…"""
        with self._cond:
            return self._status

    @property
    def connected(self) -> bool:
        """True while the device is open and streaming."""
        with self._cond:
            return self._connected

    def start(self) -> None:
        if self._running:
            return
        rs = import_pyrealsense2()
        self._rs = rs
        device = self._find_device(rs)
        self.serial = _info(device, rs.camera_info.serial_number)
        self.name = f"RealSense {_info(device, rs.camera_info.name)} ({self.serial})"
        self._open(device, self.record_to)
        self._running = True
        self._thread = threading.Thread(target=self._run, name="realsense-capture", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self._close()
        self._set_status("stopped", connected=False)

    def read(self, timeout: float = 1.0) -> Frame:
        deadline = self.clock.now() + timeout
        with self._cond:
            while self._sequence == self._returned:
                if not self._running:
                    raise HardwareError(f"{self.name} is not started; call start() first")
                remaining = deadline - self.clock.now()
                if remaining <= 0:
                    if not self._connected:
                        raise HardwareError(self._status)
                    raise HardwareError(
                        f"no frame from {self.name} within {timeout:g} s; check its USB 3 cable, run `armlab doctor`"
                    )
                self._cond.wait(min(remaining, POLL_S))
            self._returned = self._sequence
            return self._latest

    def latest(self) -> Frame | None:
        with self._cond:
            return self._latest

    def _find_device(self, rs):
        devices = list(rs.context().query_devices())
        if not devices:
            raise HardwareError(f"{NO_CAMERA_MESSAGE}. Note: {L515_NOTE}")
        if self.serial is None:
            return devices[0]
        for device in devices:
            if _info(device, rs.camera_info.serial_number) == self.serial:
                return device
        found = ", ".join(_info(d, rs.camera_info.serial_number) for d in devices)
        raise HardwareError(f"No RealSense camera with serial {self.serial} (connected: {found}); check --serial")

    def _open(self, device, record_to: Path | None) -> None:
        """Start the pipeline on ``device`` and read its calibration; raises ``HardwareError``."""
        rs = self._rs
        info = _device_info(device, rs)
        depth_w, depth_h = L515_DEPTH_SIZE if info.is_l515 else D400_DEPTH_SIZE
        config = rs.config()
        config.enable_device(self.serial)
        config.enable_stream(rs.stream.color, *COLOR_SIZE, rs.format.bgr8, FPS)
        config.enable_stream(rs.stream.depth, depth_w, depth_h, rs.format.z16, FPS)
        if record_to is not None:
            config.enable_record_to_file(str(record_to))
        pipeline = rs.pipeline()
        try:
            profile = pipeline.start(config)
        except RuntimeError as e:
            raise HardwareError(
                f"{self.name} would not stream colour {COLOR_SIZE[0]}×{COLOR_SIZE[1]} and depth "
                f"{depth_w}×{depth_h} at {FPS} fps ({e}); check it is on USB 3, run `armlab doctor`"
            ) from e
        try:
            color_profile = profile.get_stream(rs.stream.color).as_video_stream_profile()
            self._K, self._distortion = intrinsics_arrays(color_profile.get_intrinsics())
            self._configure_depth_sensor(profile.get_device().first_depth_sensor())
        except RuntimeError as e:
            with contextlib.suppress(RuntimeError):
                pipeline.stop()
            raise HardwareError(f"{self.name} started but could not be configured ({e}); replug it") from e
        self._align = rs.align(rs.stream.color)
        self._filter_chain = self._make_filters()
        self._pipeline = pipeline
        usb = "" if info.usb_ok else f" — warning: on USB {info.usb_type or '?'}, use a USB 3 port"
        self._set_status(f"streaming from {self.name}{usb}", connected=True)

    def _configure_depth_sensor(self, sensor) -> None:
        rs = self._rs
        if self.emitter is not None and sensor.supports(rs.option.emitter_enabled):
            sensor.set_option(rs.option.emitter_enabled, 1.0 if self.emitter else 0.0)
        if self.laser_power is not None and sensor.supports(rs.option.laser_power):
            r = sensor.get_option_range(rs.option.laser_power)
            sensor.set_option(rs.option.laser_power, float(np.clip(self.laser_power, r.min, r.max)))

    def _make_filters(self) -> list:
        rs = self._rs
        chain = []
        if "temporal" in self.filters:
            temporal = rs.temporal_filter()
            temporal.set_option(rs.option.filter_smooth_alpha, TEMPORAL_ALPHA)
            temporal.set_option(rs.option.filter_smooth_delta, TEMPORAL_DELTA)
            chain.append(temporal)
        if "hole_filling" in self.filters:
            chain.append(rs.hole_filling_filter())
        return chain

    def _process(self, frames) -> Frame | None:
        for f in self._filter_chain:
            frames = f.process(frames).as_frameset()
        return frame_from_frameset(self._align.process(frames), self._K, self._distortion)

    def _run(self) -> None:
        while self._running:
            try:
                if self._pipeline is None:
                    self._reconnect()
                    continue
                try:
                    ok, frames = self._pipeline.try_wait_for_frames(1000)
                except RuntimeError:  # librealsense raises as well as times out when the device goes
                    ok = False
                if ok:
                    frame = self._process(frames)
                    if frame is not None:
                        self._publish(frame)
                elif not self._device_present():
                    self._lost()
            except Exception as e:  # a worker must never die: report and keep trying
                log.exception("RealSense capture failed")
                if self._device_present():
                    self._set_status(f"{self.name}: frame processing failed ({e})", connected=self._connected)
                else:
                    self._lost()

    def _publish(self, frame: Frame) -> None:
        with self._cond:
            self._latest = frame
            self._sequence += 1
            self._cond.notify_all()

    def _device_present(self) -> bool:
        rs = self._rs
        try:
            serials = [_info(d, rs.camera_info.serial_number) for d in rs.context().query_devices()]
        except RuntimeError:
            return False
        return self.serial in serials

    def _lost(self) -> None:
        self._close()
        ended = f"; recording to {self.record_to} ended" if self.record_to else ""
        self._set_status(
            f"{self.name} was unplugged{ended} — plug it back into a USB 3 port; reconnecting every "
            f"{self.reconnect_s:g} s",
            connected=False,
        )
        log.warning(self.status)

    def _reconnect(self) -> None:
        waited = 0.0
        while self._running and waited < self.reconnect_s:
            self.clock.sleep(POLL_S)
            waited += POLL_S
        if not self._running:
            return
        try:
            device = self._find_device(self._rs)
            self._open(device, None)
            log.info("%s reconnected", self.name)
        except HardwareError:
            pass

    def _close(self) -> None:
        if self._pipeline is not None:
            with contextlib.suppress(RuntimeError):  # already stopped by the unplug
                self._pipeline.stop()
            self._pipeline = None

    def _set_status(self, status: str, connected: bool) -> None:
        with self._cond:
            self._status, self._connected = status, connected
            self._cond.notify_all()


# ---------------------------------------------------------------------------------------------------- playback


class RealSensePlayback(Camera):
    """Frames from a .db3 recording through pyrealsense2's playback device.

    With ``real_time=False`` (the default) every frame is delivered in order, as fast as ``read`` asks;
    ``real_time=True`` paces them as recorded and may drop frames. ``loop`` replays from the start at the end.
    Frames are pulled: ``read`` fetches the next one and ``latest`` returns the last one ``read`` returned.
    At the end of a recording played without ``loop``, ``read`` raises ``EndOfRecording``.

    A frameset repeating the last colour frame number is skipped. Recordings from ``armlab.hardware.recording``
    are used as stored (already aligned) and pairs are matched by frame number, so the primer pair and pairs
    with unequal numbers are skipped. Others, such as a live camera's, go through ``rs.align``; their first
    frame may be lost to the player's real-time start.
    A missing or unreadable recording raises ``BadRecordingError`` naming the file.
    """

    def __init__(self, path: str | Path, real_time: bool = False, loop: bool = False):
        self.path = Path(path)
        self.real_time = real_time
        self.loop = loop
        self.name = f"recording {self.path.name}"
        self._pipeline = None
        self._latest: Frame | None = None
        self._last_number: int | None = None
        self.frames_read = 0

    def start(self) -> None:
        if self._pipeline is not None:
            return
        rs = import_pyrealsense2()
        if not self.path.is_file():
            raise BadRecordingError(f"recording {self.path} does not exist; check the path")
        config = rs.config()
        config.enable_device_from_file(str(self.path), repeat_playback=self.loop)
        pipeline = rs.pipeline()
        try:
            profile = pipeline.start(config)
        except RuntimeError as e:
            raise BadRecordingError(
                f"cannot play {self.path}: it is not a readable RealSense .db3 recording ({_reason(e)})"
            ) from e
        device = profile.get_device()
        playback = device.as_playback()
        playback.set_real_time(self.real_time)
        if not self.real_time:
            # Frames may already have gone by between the start and the switch out of real time; start over.
            playback.seek(datetime.timedelta(0))
        streams = {s.stream_type() for s in profile.get_streams()}
        missing = [n for n, s in (("colour", rs.stream.color), ("depth", rs.stream.depth)) if s not in streams]
        if missing:
            pipeline.stop()
            raise BadRecordingError(f"recording {self.path} has no {' or '.join(missing)} stream")
        color_profile = profile.get_stream(rs.stream.color).as_video_stream_profile()
        self._K, self._distortion = intrinsics_arrays(color_profile.get_intrinsics())
        self._ours = _info(device, rs.camera_info.product_line) == RECORDING_PRODUCT_LINE
        self._align = None if self._ours else rs.align(rs.stream.color)
        self._playback = playback
        self._stopped = rs.playback_status.stopped
        self._pipeline = pipeline

    def stop(self) -> None:
        if self._pipeline is not None:
            self._pipeline.stop()
            self._pipeline = None

    def read(self, timeout: float = 1.0) -> Frame:
        if self._pipeline is None:
            raise HardwareError(f"{self.name} is not started; call start() first")
        waited = 0.0
        while True:
            ok, frames = self._pipeline.try_wait_for_frames(int(POLL_S * 1000))
            if ok:
                frame = self._convert(frames)
                if frame is not None:
                    self._latest = frame
                    self.frames_read += 1
                    return frame
                continue
            if not self.loop and self._playback.current_status() == self._stopped:
                raise EndOfRecording(f"{self.path} ended after {self.frames_read} frames")
            waited += POLL_S
            if waited >= timeout:
                raise HardwareError(f"no frame from {self.path} within {timeout:g} s")

    def latest(self) -> Frame | None:
        return self._latest

    def _convert(self, frames) -> Frame | None:
        """The frame in ``frames``, or None for an incomplete set, a repeat, or (ours) the primer or a mismatch."""
        color, depth = frames.get_color_frame(), frames.get_depth_frame()
        if not color or not depth:
            return None
        number = color.get_frame_number()
        if number == self._last_number:
            return None
        if self._ours and (number == PRIMER_FRAME_NUMBER or number != depth.get_frame_number()):
            return None
        self._last_number = number
        if self._align is not None:
            frames = self._align.process(frames)
        return frame_from_frameset(frames, self._K, self._distortion)


def _reason(error: RuntimeError) -> str:
    """The part of a librealsense message after "Reason: ", which says what was wrong with the file."""
    text = str(error)
    return text.split("Reason: ", 1)[-1]

"""Write ``Frame``s from any camera to a RealSense .db3 recording through pyrealsense2's software device.

The device has a "Stereo Module" with a z16 depth stream (``depth_units`` = the frame's depth scale) and an
"RGB Camera" with a bgr8 colour stream; both streams carry the first frame's colour intrinsics and identity
extrinsics, because the depth is already aligned to colour. Each frame becomes a depth + colour pair with its
frame number and timestamp (ms). A throwaway primer pair goes first, followed by a short pause, so the pair
playback may lose while it is still starting in real time is not one of yours. The device's product line is
``RECORDING_PRODUCT_LINE``, which tells ``RealSensePlayback`` how to read the file.

The file is written under a temporary name and moved into place when the recorder closes; if writing fails,
no recording is left. Joint angles are not recorded.

Size: pyrealsense2's recorder compresses every frame with LZ4 (its ``compression`` argument, on by default and
left on here), and that is all the .db3 offers: RealSensePlayback and the RealSense viewer read the colour as raw
bgr8 (a compressed colour format such as mjpeg plays back undecoded). Measured on the simulated camera's
1280×720 frames: 1.66 MB per recorded frame (5.08 MB uncompressed), nearly all of it the colour's sensor noise.
So a recording is kept small by keeping fewer frames: ``max_fps`` keeps the first frame of every 1/max_fps s of
camera time. At ``DEFAULT_MAX_FPS`` (2) a session grows by about 3.3 MB/s, 12 GB an hour, so a team's term of
sessions (14 labs with 15 min of recording each, 42 GB) fits on a lab PC; every frame at 30 fps would grow by
50 MB/s, 180 GB an hour. Writing stops (``LowDiskSpaceError``) once the disk has less than ``min_free_bytes``
free, keeping what was written.
"""

from __future__ import annotations

import math
import os
import shutil
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armlab.errors import ArmLabError
from armlab.hardware.camera import Camera, Frame
from armlab.hardware.realsense import (
    PRIMER_FRAME_NUMBER,
    RECORDING_PRODUCT_LINE,
    BadRecordingError,
    check_db3_path,
    import_pyrealsense2,
)

PRIMER_GAP_S = 0.1
DEFAULT_MAX_FPS = 2.0
"""Frames a camera-session recording keeps per second of camera time unless told otherwise (see above)."""
MIN_FREE_BYTES = 2 * 10**9
"""Free space a recording leaves on its disk: writing stops below it."""


class LowDiskSpaceError(ArmLabError):
    """The recording's disk has less free space than its margin; the frame just written was kept, and closing
    the recorder keeps the file."""


@dataclass(frozen=True)
class RecordingProgress:
    """A recording so far: frames written, the file's size and the free space on its disk (bytes)."""

    frames: int
    size_bytes: int
    free_bytes: int


def size_text(n_bytes: int) -> str:
    """``n_bytes`` for people: "820 kB", "96.3 MB", "41.2 GB" (powers of 1000)."""
    for unit, scale in (("GB", 10**9), ("MB", 10**6)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.1f} {unit}"
    return f"{n_bytes / 1000:.0f} kB"


class FrameRecorder:
    """Records frames to ``path`` (.db3); use as a context manager or call ``close()``.

    The first frame fixes the size and intrinsics; later frames must have the same size. ``max_fps`` (frames
    per second of frame time; None: every frame) thins them out, ``min_free_bytes`` is the free space writing
    leaves on the disk, ``fps`` the rate the streams declare (at most ``max_fps``).
    """

    def __init__(self, path: str | Path, name: str = "ArmLab camera", serial: str = "0", fps: int = 30,
                 max_fps: float | None = None, min_free_bytes: int = MIN_FREE_BYTES):
        self.path = check_db3_path(path)
        self.name = name
        self.serial = serial
        self.fps = fps if max_fps is None else max(1, min(fps, round(max_fps)))
        self.max_fps = max_fps
        self.min_free_bytes = min_free_bytes
        self.frames_written = 0
        self._partial = self.path.with_name(f".{self.path.stem}.{os.getpid()}.partial.db3")
        self._device = None
        self._last_slot: int | None = None

    def write(self, frame: Frame) -> bool:
        """Append one frame (colour H×W×3 uint8 BGR, depth H×W uint16 aligned to it, frame number < 2**31 − 1),
        unless ``max_fps`` leaves it out: True if it was written.

        Then raises ``LowDiskSpaceError`` if the disk has less than ``min_free_bytes`` free.
        """
        _check_frame(frame)
        slot = None if self.max_fps is None else math.floor(frame.timestamp * self.max_fps)
        if self._device is None:
            self._open(frame)
        elif (frame.width, frame.height) != self._size:
            raise ValueError(
                f"frame {frame.width}×{frame.height} does not match the recording's "
                f"{self._size[0]}×{self._size[1]} ({self.path})"
            )
        elif slot is not None and slot == self._last_slot:
            return False
        self._push(frame.depth, frame.color, frame.frame_number, frame.timestamp * 1000.0, frame.depth_scale)
        self.frames_written += 1
        self._last_slot = slot
        free = self._free_bytes()
        if free < self.min_free_bytes:
            raise LowDiskSpaceError(
                f"only {size_text(free)} free on the disk of {self.path.parent}, less than the "
                f"{size_text(self.min_free_bytes)} a recording leaves; free some space to record again"
            )
        return True

    def progress(self) -> RecordingProgress:
        """The frames written, the size of the file so far and the free space on its disk."""
        size = self._partial.stat().st_size if self._partial.exists() else 0
        return RecordingProgress(self.frames_written, size, self._free_bytes())

    def close(self) -> Path | None:
        """Finish the file and move it into place; returns its path (None if no frame was written)."""
        if self._device is None:
            return None
        self._finish()
        os.replace(self._partial, self.path)
        return self.path

    def discard(self) -> None:
        """Stop and delete what was written so far."""
        if self._device is not None:
            self._finish()
        self._partial.unlink(missing_ok=True)

    def __enter__(self) -> FrameRecorder:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.discard()

    def _free_bytes(self) -> int:
        return shutil.disk_usage(self.path.parent).free

    def _open(self, frame: Frame) -> None:
        rs = import_pyrealsense2()
        self._rs = rs
        self._size = (frame.width, frame.height)
        device = rs.software_device()
        device.register_info(rs.camera_info.name, self.name)
        device.register_info(rs.camera_info.serial_number, self.serial)
        device.register_info(rs.camera_info.product_line, RECORDING_PRODUCT_LINE)
        depth_sensor = device.add_sensor("Stereo Module")
        color_sensor = device.add_sensor("RGB Camera")
        intrinsics = _intrinsics(rs, frame)
        depth_profile = depth_sensor.add_video_stream(
            self._stream(rs.stream.depth, 0, rs.format.z16, 2, intrinsics), True
        ).as_video_stream_profile()
        color_profile = color_sensor.add_video_stream(
            self._stream(rs.stream.color, 1, rs.format.bgr8, 3, intrinsics), True
        ).as_video_stream_profile()
        depth_sensor.add_read_only_option(rs.option.depth_units, float(frame.depth_scale))
        identity = rs.extrinsics()
        identity.rotation = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        identity.translation = [0.0, 0.0, 0.0]
        depth_profile.register_extrinsics_to(color_profile, identity)
        device.create_matcher(rs.matchers.dlr_c)
        try:
            self._recorder = rs.recorder(str(self._partial), device)
        except RuntimeError as e:
            raise BadRecordingError(f"cannot record to {self.path}: {e}") from e
        self._sensors = [(depth_sensor, depth_profile, 2), (color_sensor, color_profile, 3)]
        for sensor, profile, _ in self._sensors:
            sensor.open(profile)
            sensor.start(lambda f: None)
        self._device = device
        self._push(np.zeros_like(frame.depth), np.zeros_like(frame.color), PRIMER_FRAME_NUMBER, 0.0, frame.depth_scale)
        time.sleep(PRIMER_GAP_S)  # wall-clock gap: the recording is timed by arrival, not by timestamps

    def _stream(self, kind, uid: int, fmt, bpp: int, intrinsics):
        stream = self._rs.video_stream()
        stream.type, stream.index, stream.uid = kind, 0, uid
        stream.width, stream.height = self._size
        stream.fps, stream.bpp, stream.fmt, stream.intrinsics = self.fps, bpp, fmt, intrinsics
        return stream

    def _push(self, depth: np.ndarray, color: np.ndarray, number: int, timestamp_ms: float, units: float) -> None:
        rs = self._rs
        for (sensor, profile, bpp), pixels in zip(self._sensors, (depth, color), strict=True):
            f = rs.software_video_frame()
            f.pixels = np.ascontiguousarray(pixels)
            f.bpp, f.stride = bpp, self._size[0] * bpp
            f.timestamp, f.domain = timestamp_ms, rs.timestamp_domain.hardware_clock
            f.frame_number, f.profile = int(number), profile
            if bpp == 2:
                f.depth_units = float(units)
            sensor.on_video_frame(f)

    def _finish(self) -> None:
        for sensor, _, _ in self._sensors:
            sensor.stop()
            sensor.close()
        self._sensors = []
        self._recorder = None  # releasing the recorder completes the file
        self._device = None


def record_session(
    source: Camera | Iterable[Frame], path: str | Path, count: int | None = None, timeout: float = 1.0
) -> Path:
    """Record frames to the .db3 ``path`` and return it.

    ``source`` is an iterable of frames (all are recorded) or a started ``Camera``, from which ``count``
    frames are read, each within ``timeout`` seconds.
    """
    if isinstance(source, Camera):
        if count is None:
            raise ValueError("record_session from a camera needs count, the number of frames to record")
        frames: Iterable[Frame] = (source.read(timeout) for _ in range(count))
        name = source.name
    else:
        frames, name = source, "ArmLab camera"
    with FrameRecorder(path, name=name) as recorder:
        for frame in frames:
            recorder.write(frame)
    if recorder.frames_written == 0:
        raise ValueError(f"no frames to record to {path}")
    return recorder.path


def _check_frame(frame: Frame) -> None:
    color, depth = np.asarray(frame.color), np.asarray(frame.depth)
    if color.dtype != np.uint8 or color.ndim != 3 or color.shape[2] != 3 or depth.dtype != np.uint16:
        raise ValueError(f"frames need H×W×3 uint8 colour and uint16 depth, got {color.dtype}, {depth.dtype}")
    if depth.shape != color.shape[:2]:
        raise ValueError(f"frame depth {depth.shape} does not match colour {color.shape[:2]}")


def _intrinsics(rs, frame: Frame):
    K = np.asarray(frame.K, dtype=float)
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height = frame.width, frame.height
    intrinsics.fx, intrinsics.fy, intrinsics.ppx, intrinsics.ppy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    intrinsics.model = rs.distortion.brown_conrady
    coeffs = np.zeros(5)
    distortion = np.asarray(frame.distortion, dtype=float).ravel()[:5]
    coeffs[: distortion.size] = distortion
    intrinsics.coeffs = coeffs.tolist()
    return intrinsics

"""The camera thread: a ``FrameWorker`` (QObject) in a QThread grabs each frame, renders the chosen view with
the latest detections into a QImage, optionally writes the frame to a camera-session recording, and emits an
immutable ``FrameResult``. The GUI thread only paints what arrives.

While it records, the worker reports the file's size and the free space on its disk about once a second
(``recording_progress``), and it stops the recording, keeping what was written, when the disk runs low.

Every exception is caught: a camera failure becomes one status message (repeated only when it changes) and the
loop keeps trying, so an unplugged camera never takes the station down.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from PyQt6.QtCore import QObject, QThread, pyqtSignal
from PyQt6.QtGui import QImage

from armlab.errors import ArmLabError
from armlab.gui.views import VIEWS, BirdseyeWarp, Overlays, render_view
from armlab.hardware.camera import Frame
from armlab.hardware.recording import FrameRecorder, LowDiskSpaceError, size_text

log = logging.getLogger(__name__)

READ_TIMEOUT_S = 5.0
"""How long (camera clock s) a frame may take before the status line says the camera is silent."""
RETRY_S = 0.5
PROGRESS_S = 1.0
"""How often (s) a recording's size and free space are reported."""
RECORDING_RATES = (("Record every frame", None), ("Record 10 frames/s", 10.0), ("Record 2 frames/s", 2.0),
                   ("Record 1 frame/s", 1.0))
"""The choices for a camera-session recording: (caption, frames kept per second of camera time or None)."""


def to_qimage(bgr: np.ndarray) -> QImage:
    """A QImage owning a copy of a BGR uint8 image, in the 32-bit format the screen paints without converting
    (safe to hand to another thread)."""
    bgra = cv2.cvtColor(bgr, cv2.COLOR_BGR2BGRA)
    h, w = bgra.shape[:2]
    return QImage(bgra.data, w, h, bgra.strides[0], QImage.Format.Format_RGB32).copy()


@dataclass(frozen=True)
class FrameResult:
    """One displayed frame: the view image, the view's name, the Frame (its depth serves the hover readout),
    the calibration and detections it was drawn with, ``grabbed``/``rendered`` (time.perf_counter s) and
    ``skipped``: camera frames missed since the previous result."""

    image: QImage
    view: str
    frame: Frame
    calibration: object | None
    overlays: Overlays
    grabbed: float
    rendered: float
    skipped: int


class FrameWorker(QObject):
    """Grab → overlay → QImage, in its own thread. ``view`` may be set from any thread."""

    frame_ready = pyqtSignal(object)
    message = pyqtSignal(str)
    recording_progress = pyqtSignal(str, str)
    """(path, text) while recording to path, every ``progress_s`` seconds: frames, size so far and free space;
    (path, "") once it has ended."""

    def __init__(self, camera, overlays: Callable[[], Overlays], calibration: Callable[[], object],
                 progress_s: float = PROGRESS_S):
        super().__init__()
        self.camera = camera
        self.overlays = overlays
        self.calibration = calibration
        self.progress_s = progress_s
        self.view = VIEWS[0]
        self._warp = BirdseyeWarp()
        self._stopped = threading.Event()
        self._lock = threading.Lock()
        self._record_request: tuple[Path, float | None] | None = None
        self._stop_recording = False
        self._recorder: FrameRecorder | None = None
        self._progress_at = -math.inf
        self._last_problem = ""
        self._camera_failing = False

    # --- requests from the GUI thread ------------------------------------------------------------------------

    def stop(self) -> None:
        self._stopped.set()

    def start_recording(self, path: Path, max_fps: float | None) -> None:
        """Begin writing grabbed frames to the .db3 file ``path``: at most ``max_fps`` per second of camera time
        (None: every frame), until its disk has less than ``recording.MIN_FREE_BYTES`` free."""
        with self._lock:
            self._record_request, self._stop_recording = (Path(path), max_fps), False

    def stop_recording(self) -> None:
        with self._lock:
            self._record_request, self._stop_recording = None, True

    @property
    def recording(self) -> bool:
        return self._recorder is not None

    # --- the thread ------------------------------------------------------------------------------------------

    def run(self) -> None:
        last_number = None
        while not self._stopped.is_set():
            try:
                frame = self.camera.read(timeout=READ_TIMEOUT_S)
            except Exception as error:
                if not isinstance(error, ArmLabError):
                    log.exception("camera read failed")
                self._camera_failing = True
                self._problem(f"Camera: {error}")
                time.sleep(RETRY_S)
                continue
            grabbed = time.perf_counter()
            if self._camera_failing:
                self._camera_failing, self._last_problem = False, ""
                self.message.emit("Camera frames are arriving again")
            skipped = 0 if last_number is None else max(0, frame.frame_number - last_number - 1)
            last_number = frame.frame_number
            self._record(frame)
            try:
                self.frame_ready.emit(self.process(frame, grabbed, skipped))
            except Exception as error:
                log.exception("drawing the %s view failed", self.view)
                self._problem(f"Drawing the {self.view} view failed: {error} (details in the log)")
        self._finish_recording()

    def process(self, frame: Frame, grabbed: float, skipped: int = 0) -> FrameResult:
        """Render the current view of ``frame`` into a FrameResult."""
        view, cal, found = self.view, self.calibration(), self.overlays()
        image = to_qimage(render_view(view, frame, cal, found, self._warp))
        return FrameResult(image, view, frame, cal, found, grabbed, time.perf_counter(), skipped)

    def _problem(self, text: str) -> None:
        if text != self._last_problem:
            self._last_problem = text
            self.message.emit(text)

    def _record(self, frame: Frame) -> None:
        with self._lock:
            request, stop = self._record_request, self._stop_recording
            self._record_request, self._stop_recording = None, False
        if stop:
            self._finish_recording()
        if request is not None:
            self._finish_recording()
            path, max_fps = request
            try:
                self._recorder = FrameRecorder(path, max_fps=max_fps)
            except ArmLabError as error:
                self.message.emit(f"Cannot record the camera session: {error}")
                self.recording_progress.emit(str(path), "")
            else:
                self._progress_at = -math.inf
                self.message.emit(f"Recording the camera session to {path}…")
        if self._recorder is None:
            return
        try:
            self._recorder.write(frame)
        except LowDiskSpaceError as error:
            self._finish_recording(f"Recording stopped: {error}. ")
            return
        except Exception as error:
            log.exception("recording a frame failed")
            self._recorder.discard()
            self.recording_progress.emit(str(self._recorder.path), "")
            self._recorder = None
            self.message.emit(f"Recording stopped: writing a frame failed ({error}); nothing was kept")
            return
        self._report_progress()

    def _report_progress(self) -> None:
        now = time.monotonic()
        if now - self._progress_at < self.progress_s:
            return
        self._progress_at = now
        progress = self._recorder.progress()
        self.recording_progress.emit(str(self._recorder.path), f"Recording: {progress.frames} frames, "
                                     f"{size_text(progress.size_bytes)}; {size_text(progress.free_bytes)} free")

    def _finish_recording(self, reason: str = "") -> None:
        """Close the recording, if any, and say where it went, after ``reason`` (why it stopped by itself)."""
        recorder, self._recorder = self._recorder, None
        if recorder is None:
            return
        self.recording_progress.emit(str(recorder.path), "")
        try:
            path = recorder.close()
        except Exception as error:
            log.exception("finishing the recording failed")
            self.message.emit(f"{reason}Recording could not be finished: {error}")
            return
        self.message.emit(f"{reason}Camera session saved: {path} ({recorder.frames_written} frames)")


class CameraThread:
    """Owns the QThread the FrameWorker runs in."""

    def __init__(self, worker: FrameWorker):
        self.worker = worker
        self.thread = QThread()
        self.thread.setObjectName("camera")
        worker.moveToThread(self.thread)
        self.thread.started.connect(worker.run)

    def start(self) -> None:
        self.thread.start()

    def stop(self) -> None:
        self.worker.stop()
        self.thread.quit()
        self.thread.wait(5000)

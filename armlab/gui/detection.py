"""The detection thread: AprilTags and blocks on the camera's newest frame, only when asked, at most
``max_rate_hz`` times a second, so the video keeps its frame rate on two cores (tags take ~25 ms and blocks
~25 ms of 1280×720).

Results are published as one immutable ``Overlays`` value that the frame worker reads for its overlays. Blocks
come from the station's ``Perception`` (its colour table, smoothed over successive frames so their outlines and
readouts hold still; the tracks start afresh with every new calibration).
Exceptions are caught: the message goes into ``Overlays.error`` and the log, and the thread goes on.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import replace

from armlab.errors import ArmLabError
from armlab.gui.views import Overlays
from armlab.station.perception import Perception
from armlab.vision.apriltags import TagDetector

log = logging.getLogger(__name__)

IDLE_POLL_S = 0.01


class DetectionLoop:
    """Detects in a background thread; set ``want_tags``/``want_blocks`` to choose what runs. Blocks are
    tracked by ``perception``."""

    def __init__(self, camera, perception: Perception, max_rate_hz: float = 10.0):
        self.camera = camera
        self.perception = perception
        self.period = 1.0 / max_rate_hz
        self.want_tags = False
        self.want_blocks = False
        self._latest = Overlays()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._detector: TagDetector | None = None

    @property
    def latest(self) -> Overlays:
        return self._latest

    def start(self) -> DetectionLoop:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="detection", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def detect_now(self, frame) -> Overlays:
        """Run what is wanted on ``frame`` and publish the result (also what the thread does)."""
        found = self._latest
        if self.want_tags:
            found = self._tags(frame, found)
        if self.want_blocks:
            found = self._blocks(frame, found)
        self._latest = found
        return found

    def _tags(self, frame, found: Overlays) -> Overlays:
        if self._detector is None:
            self._detector = TagDetector()
        try:
            return replace(found, tags=tuple(self._detector.detect(frame.color)), tags_frame=frame.frame_number)
        except Exception as error:  # a detector failure must not stop the video
            log.exception("AprilTag detection failed")
            return replace(found, error=f"AprilTag detection failed: {error}")

    def _blocks(self, frame, found: Overlays) -> Overlays:
        try:
            tracked = self.perception.track(frame)
            return replace(found, blocks=tracked.detections, blocks_frame=tracked.frame_number,
                           colors=tracked.colors, error="")
        except ArmLabError as error:
            return replace(found, blocks=None, error=f"Block detection: {error}")
        except Exception as error:
            log.exception("block detection failed")
            return replace(found, blocks=None, error=f"Block detection failed: {error} (details in the log)")

    def _run(self) -> None:
        last = -1
        while not self._stop.is_set():
            frame = self.camera.latest()
            if frame is None or frame.frame_number == last or not (self.want_tags or self.want_blocks):
                self._stop.wait(IDLE_POLL_S)
                continue
            last = frame.frame_number
            began = time.monotonic()
            self.detect_now(frame)
            self._stop.wait(max(0.0, self.period - (time.monotonic() - began)))

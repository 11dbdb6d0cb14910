"""AprilTag detection (tagStandard41h12 by default) with pupil-apriltags, and drawing of the detections.

Pixel coordinates follow OpenCV (pixel centres at integers): pupil-apriltags reports corners and centres
+0.5 px off that convention, which is removed here. Corners come in the tag's own frame order (−1, +1),
(+1, +1), (+1, −1), (−1, −1) with tag x right and y down — for an upright tag that is bottom-left, bottom-right,
top-right, top-left, the order ``cv2.SOLVEPNP_IPPE_SQUARE`` expects.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import cv2
import numpy as np

PUPIL_PIXEL_OFFSET = 0.5
DEFAULT_FAMILY = "tagStandard41h12"


@dataclass(frozen=True)
class TagDetection:
    """One detected tag: id, centre (2,) and corners (4, 2) in px, decision margin, corrected bits."""

    id: int
    center: np.ndarray
    corners: np.ndarray
    decision_margin: float
    hamming: int


class TagDetector:
    """A pupil-apriltags detector for one family (the wrapper loads only one family per detector), shared by
    every TagDetector with the same settings.

    ``quad_decimate`` 2 is four times faster than 1 with the same corner accuracy (edges are refined at full
    resolution). The wrapper truncates ``decode_sharpening`` to an integer; it is set again after creation.
    """

    def __init__(
        self,
        family: str = DEFAULT_FAMILY,
        threads: int = 1,
        quad_decimate: float = 2.0,
        decode_sharpening: float = 0.25,
        max_hamming: int = 0,
    ):
        self.family = family
        self.max_hamming = max_hamming
        self._detector, self._lock = _shared_detector(family, threads, quad_decimate, decode_sharpening)

    def detect(self, image: np.ndarray, ids=None) -> list[TagDetection]:
        """Tags in a BGR or grey uint8 image, sorted by id; only ``ids`` when given."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        wanted = None if ids is None else set(ids)
        found = []
        with self._lock:
            raws = self._detector.detect(np.ascontiguousarray(gray, dtype=np.uint8))
        for raw in raws:
            if raw.hamming > self.max_hamming or (wanted is not None and raw.tag_id not in wanted):
                continue
            found.append(
                TagDetection(
                    id=int(raw.tag_id),
                    center=np.asarray(raw.center, dtype=float) - PUPIL_PIXEL_OFFSET,
                    corners=np.asarray(raw.corners, dtype=float) - PUPIL_PIXEL_OFFSET,
                    decision_margin=float(raw.decision_margin),
                    hamming=int(raw.hamming),
                )
            )
        return sorted(found, key=lambda d: d.id)


_SHARED: dict[tuple, tuple] = {}
_SHARED_LOCK = threading.Lock()


def _shared_detector(family: str, threads: int, quad_decimate: float, decode_sharpening: float):
    """The process's one pupil-apriltags detector for these settings and the lock that serialises its use.

    Detectors are made once and never destroyed: one costs ~0.1 s and ~160 MB to build, and the library's
    destructor has crashed the process (a segmentation fault freeing a detector after use)."""
    key = (family, threads, quad_decimate, decode_sharpening)
    with _SHARED_LOCK:
        if key not in _SHARED:
            from pupil_apriltags import Detector

            class KeptDetector(Detector):
                def __del__(self):  # never freed (see above); the process's exit returns its memory
                    pass

            detector = KeptDetector(families=family, nthreads=threads, quad_decimate=quad_decimate, refine_edges=1)
            detector.tag_detector_ptr.contents.decode_sharpening = decode_sharpening
            _SHARED[key] = (detector, threading.Lock())
        return _SHARED[key]


def draw_tags(image: np.ndarray, detections, color=(0, 255, 0)) -> np.ndarray:
    """A copy of ``image`` (BGR) with each tag's edges, centre and ID drawn."""
    out = image.copy()
    for det in detections:
        pts = np.round(det.corners).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, color, 2, cv2.LINE_AA)
        cx, cy = (int(round(v)) for v in det.center)
        cv2.circle(out, (cx, cy), 4, (0, 0, 255), -1, cv2.LINE_AA)
        cv2.putText(out, f"ID {det.id}", (cx + 10, cy - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 0, 0), 2,
                    cv2.LINE_AA)
    return out

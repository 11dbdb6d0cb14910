"""AprilTag detection (tagStandard41h12 by default) with pupil-apriltags, and drawing of the detections.

Pixel coordinates follow OpenCV (pixel centres at integers): pupil-apriltags reports corners and centres
+0.5 px off that convention, which is removed here. Corners come in the tag's own frame order (−1, +1),
(+1, +1), (+1, −1), (−1, −1) with tag x right and y down — for an upright tag that is bottom-left, bottom-right,
top-right, top-left, the order ``cv2.SOLVEPNP_IPPE_SQUARE`` expects.
"""

from __future__ import annotations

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
    """One pupil-apriltags detector for one family (the wrapper loads only one family per detector).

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
        from pupil_apriltags import Detector

        self.family = family
        self.max_hamming = max_hamming
        self._detector = Detector(
            families=family, nthreads=threads, quad_decimate=quad_decimate, refine_edges=1
        )
        self._detector.tag_detector_ptr.contents.decode_sharpening = decode_sharpening

    def detect(self, image: np.ndarray, ids=None) -> list[TagDetection]:
        """Tags in a BGR or grey uint8 image, sorted by id; only ``ids`` when given."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        wanted = None if ids is None else set(ids)
        found = []
        for raw in self._detector.detect(np.ascontiguousarray(gray, dtype=np.uint8)):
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

"""Drawing block detections on a raw camera image (BGR uint8; world → pixels through the calibration).

A block gets its top face's outline in its colour, a centre dot and a label "colour size angle° [level]"; a
distractor gets its outline in white with a cross at its centre and its kind.
"""

from __future__ import annotations

import cv2
import numpy as np

from armlab.vision.blocks import Detections
from armlab.vision.calibration import Calibration
from armlab.vision.colors import ColorTable, default_colors

FONT = cv2.FONT_HERSHEY_SIMPLEX
DISTRACTOR_BGR = (255, 255, 255)
SHADOW_BGR = (0, 0, 0)


def _label(image: np.ndarray, text: str, at: tuple[int, int], color) -> None:
    cv2.putText(image, text, at, FONT, 0.5, SHADOW_BGR, 3, cv2.LINE_AA)
    cv2.putText(image, text, at, FONT, 0.5, color, 1, cv2.LINE_AA)


def draw_detections(image: np.ndarray, detections: Detections, calibration: Calibration,
                    colors: ColorTable | None = None) -> np.ndarray:
    """A copy of ``image`` with every block and distractor drawn."""
    colors = colors or default_colors()
    out = np.ascontiguousarray(image).copy()
    for block in detections.blocks:
        corners = np.round(calibration.world_to_pixel(block.corners())).astype(np.int32)
        bgr = tuple(int(v) for v in colors.get(block.color).bgr)
        cv2.polylines(out, [corners.reshape(-1, 1, 2)], True, SHADOW_BGR, 4, cv2.LINE_AA)
        cv2.polylines(out, [corners.reshape(-1, 1, 2)], True, bgr, 2, cv2.LINE_AA)
        cx, cy = (int(v) for v in np.round(calibration.world_to_pixel([[block.x, block.y, block.z]])[0]))
        cv2.circle(out, (cx, cy), 3, (255, 255, 255), -1, cv2.LINE_AA)
        level = f" L{block.stack_level}" if block.stack_level else ""
        _label(out, f"{block.color} {block.size} {block.yaw_deg:.0f}°{level}", (cx + 8, cy - 8), bgr)
    for thing in detections.distractors:
        outline = np.array(thing.outline, float).reshape(-1, 2)
        cx, cy = (int(v) for v in np.round(calibration.world_to_pixel([[thing.x, thing.y, thing.z]])[0]))
        if len(outline) >= 3:
            pixels = calibration.world_to_pixel(np.column_stack([outline, np.full(len(outline), thing.z)]))
            cv2.polylines(out, [np.round(pixels).astype(np.int32).reshape(-1, 1, 2)], True, DISTRACTOR_BGR, 1,
                          cv2.LINE_AA)
        cv2.drawMarker(out, (cx, cy), DISTRACTOR_BGR, cv2.MARKER_TILTED_CROSS, 12, 2, cv2.LINE_AA)
        _label(out, thing.kind, (cx + 8, cy - 8), DISTRACTOR_BGR)
    return out

"""Drawing block detections on a raw camera image (BGR uint8; world → pixels through the calibration).

A block gets its top face's outline in its colour, a centre dot and a label "colour size angle° [level]"; a
distractor gets its outline in white with a cross at its centre and its kind. A label is light text in a dark box
edged in the thing's colour, drawn over everything else beside the thing's outline (right, else left, below,
above: the first place inside the image clear of every outline and label, else of its own outline), so it never
hides the face it names.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from armlab.vision.blocks import Detections
from armlab.vision.calibration import Calibration
from armlab.vision.colors import ColorTable, default_colors

FONT = cv2.FONT_HERSHEY_SIMPLEX
DISTRACTOR_BGR = (255, 255, 255)
SHADOW_BGR = (0, 0, 0)
LABEL_SCALE = 0.5
LABEL_TEXT_BGR = (255, 255, 255)
LABEL_BOX_BGR = (25, 25, 25)
LABEL_PAD_PX = 3
"""Space between a label's text and its box (px)."""
LABEL_GAP_PX = 6
"""Space between an outline's bounding box and the label box beside it (px)."""
MARKER_PX = 12


def _label(labels: list, text: str, outline: np.ndarray, accent) -> None:
    """Add a label: ``text`` for the thing with ``outline`` (N×2 pixels), its box edged in ``accent`` (BGR)."""
    labels.append((text, cv2.boundingRect(np.asarray(outline, np.int32).reshape(-1, 2)), accent))


def _draw_labels(image: np.ndarray, labels: list) -> None:
    """Draw every label in a dark box beside its thing, inside the image, clear of every thing's outline and of
    the labels drawn before it where there is room, else clear of its own thing."""
    height, width = image.shape[:2]
    things = [rect for _, rect, _ in labels]
    placed: list[tuple[int, int, int, int]] = []
    for text, rect, accent in labels:
        (text_w, text_h), baseline = cv2.getTextSize(text, FONT, LABEL_SCALE, 1)
        size = (text_w + 2 * LABEL_PAD_PX, text_h + baseline + 2 * LABEL_PAD_PX)
        left, top = _beside(rect, size, (width, height), [*things, *placed])
        right, bottom = left + size[0] - 1, top + size[1] - 1
        cv2.rectangle(image, (left, top), (right, bottom), LABEL_BOX_BGR, -1)
        cv2.rectangle(image, (left, top), (right, bottom), accent, 1)
        cv2.putText(image, text, (left + LABEL_PAD_PX, top + LABEL_PAD_PX + text_h), FONT, LABEL_SCALE,
                    LABEL_TEXT_BGR, 1, cv2.LINE_AA)
        placed.append((left, top, *size))


def _beside(rect, size, image_size, others) -> tuple[int, int]:
    """Top-left corner (px) of a box of ``size`` (w, h) beside ``rect`` (x, y, w, h): to its right, else left,
    below or above, each moved inside the image (``image_size`` w, h); the first clear of ``rect`` and all
    ``others`` (rects), else the first clear of ``rect``, else the first. Clear: ``LABEL_GAP_PX // 2`` apart (the
    outline's width)."""
    x, y, w, h = rect
    box_w, box_h = size
    middle_x, middle_y = x + (w - box_w) // 2, y + (h - box_h) // 2
    places = ((x + w + LABEL_GAP_PX, middle_y), (x - LABEL_GAP_PX - box_w, middle_y),
              (middle_x, y + h + LABEL_GAP_PX), (middle_x, y - LABEL_GAP_PX - box_h))
    inside = [(min(max(left, 0), image_size[0] - box_w), min(max(top, 0), image_size[1] - box_h))
              for left, top in places]
    for keep_clear in ([rect, *others], [rect]):
        for left, top in inside:
            if not any(_overlap((left, top, box_w, box_h), other) for other in keep_clear):
                return left, top
    return inside[0]


def _overlap(a, b) -> bool:
    """Whether rects ``a`` and ``b`` (x, y, w, h px) come nearer than ``LABEL_GAP_PX // 2``."""
    margin = LABEL_GAP_PX // 2
    return (a[0] < b[0] + b[2] + margin and b[0] < a[0] + a[2] + margin and a[1] < b[1] + b[3] + margin
            and b[1] < a[1] + a[3] + margin)


def draw_detections(image: np.ndarray, detections: Detections, calibration: Calibration,
                    colors: ColorTable | None = None) -> np.ndarray:
    """A copy of ``image`` with every block and distractor drawn."""
    colors = colors or default_colors()
    out = np.ascontiguousarray(image).copy()
    labels: list = []
    for block in detections.blocks:
        corners = np.round(calibration.world_to_pixel(block.corners())).astype(np.int32)
        bgr = tuple(int(v) for v in colors.get(block.color).bgr)
        cv2.polylines(out, [corners.reshape(-1, 1, 2)], True, SHADOW_BGR, 4, cv2.LINE_AA)
        cv2.polylines(out, [corners.reshape(-1, 1, 2)], True, bgr, 2, cv2.LINE_AA)
        cx, cy = (int(v) for v in np.round(calibration.world_to_pixel([[block.x, block.y, block.z]])[0]))
        cv2.circle(out, (cx, cy), 3, (255, 255, 255), -1, cv2.LINE_AA)
        level = f" L{block.stack_level}" if block.stack_level else ""
        _label(labels, f"{block.color} {block.size} {math.degrees(block.yaw):.0f}°{level}", corners, bgr)
    for thing in detections.distractors:
        outline = np.array(thing.outline, float).reshape(-1, 2)
        cx, cy = (int(v) for v in np.round(calibration.world_to_pixel([[thing.x, thing.y, thing.z]])[0]))
        footprint = np.array([(cx - MARKER_PX // 2, cy - MARKER_PX // 2), (cx + MARKER_PX // 2, cy + MARKER_PX // 2)])
        if len(outline) >= 3:
            pixels = calibration.world_to_pixel(np.column_stack([outline, np.full(len(outline), thing.z)]))
            pixels = np.round(pixels).astype(np.int32)
            cv2.polylines(out, [pixels.reshape(-1, 1, 2)], True, DISTRACTOR_BGR, 1, cv2.LINE_AA)
            footprint = np.vstack([footprint, pixels])
        cv2.drawMarker(out, (cx, cy), DISTRACTOR_BGR, cv2.MARKER_TILTED_CROSS, MARKER_PX, 2, cv2.LINE_AA)
        _label(labels, thing.kind, footprint, DISTRACTOR_BGR)
    _draw_labels(out, labels)
    return out

"""The colour tuner's logic, without Qt: one frame, the colour table being edited, masks and detections.

Bounds are edited in the table's active colour space (HSV: H 0–179, S, V 0–255; YCrCb 0–255); switching the
space keeps both sets of ranges, so either can be tuned and saved.
"""

from __future__ import annotations

import cv2
import numpy as np

from armlab.board import DEFAULT_BOARD
from armlab.vision.block_drawing import draw_detections
from armlab.vision.blocks import DetectionConfig, Detections, detect_blocks
from armlab.vision.calibration import Calibration
from armlab.vision.color_balance import frame_balance
from armlab.vision.colors import ColorTable

MASK_TINT = np.array([255, 0, 255], np.float32)
"""BGR of the highlight laid over the pixels in range."""


class ColorTuningModel:
    """A frame (BGR image, optionally with depth and a calibration for detections) and an editable table."""

    def __init__(self, table: ColorTable, frame=None, calibration: Calibration | None = None):
        self.table = table
        self.frame, self.calibration = None, None
        self._converted: dict[str, np.ndarray] = {}
        if frame is not None:
            self.set_frame(frame, calibration)

    def set_frame(self, frame, calibration: Calibration | None = None) -> None:
        """Show ``frame`` (a ``Frame``); detections need ``calibration``."""
        self.frame, self.calibration = frame, calibration
        self._converted = {}

    def set_space(self, space: str) -> None:
        self.table = self.table.with_space(space)

    def range_count(self, name: str) -> int:
        return len(self.table.get(name).ranges(self.table.space))

    def bounds(self, name: str, index: int = 0):
        """(lower, upper) of range ``index`` of colour ``name`` in the active space."""
        return self.table.get(name).ranges(self.table.space)[index]

    def set_bounds(self, name: str, index: int, lower, upper) -> None:
        """Replace a range; raises ValueError for bounds outside the space or lower > upper."""
        self.table = self.table.with_range(name, index, lower, upper)

    def converted(self) -> np.ndarray:
        """The frame's colour image in the active space (cached per space), white-balanced by its board when the
        table's ranges are for balanced pixels and a calibration places the board."""
        space = self.table.space
        if space not in self._converted:
            self._converted[space] = self.table.convert(self.balanced())
        return self._converted[space]

    def balanced(self) -> np.ndarray:
        """The frame's colour image as the table's ranges see it (BGR)."""
        if self.table.balance != "board" or self.calibration is None or not np.any(self.frame.depth):
            return self.frame.color
        return frame_balance(self.frame, self.calibration, DEFAULT_BOARD).apply(self.frame.color)

    def mask(self, name: str) -> np.ndarray:
        """uint8 mask (255 = in range) of colour ``name`` over the whole frame."""
        return self.table.mask(self.converted(), name)

    def detections(self) -> Detections:
        """Blocks found with the current table (none without a calibration or depth)."""
        if self.calibration is None or not np.any(self.frame.depth):
            return Detections()
        return detect_blocks(self.frame, self.calibration, DetectionConfig(colors=self.table))

    def overlay(self, name: str) -> np.ndarray:
        """The frame with colour ``name``'s mask tinted and the detections drawn (BGR uint8)."""
        mask = self.mask(name) > 0
        image = self.frame.color.astype(np.float32)
        image[mask] = 0.45 * image[mask] + 0.55 * MASK_TINT
        image = image.astype(np.uint8)
        if self.calibration is not None:
            image = draw_detections(image, self.detections(), self.calibration, self.table)
        return np.ascontiguousarray(image)


def mask_share(mask: np.ndarray) -> float:
    """Share of a mask's pixels that are set."""
    return float(cv2.countNonZero(mask)) / mask.size

"""White balance from the board: the bare board is a known grey, so every frame carries its own colour reference.

The board's cells (the brighter half of the bare-board pixels: not its black grid lines) are scaled to the
neutral grey ``BOARD_GREY`` channel by channel (a von Kries gain). Colour classes are defined on balanced pixels,
so one colour table carries over between stations, cameras and the room's light. Gains are limited to
``MAX_GAIN`` either way: a board that far from grey is not the board (too little of it seen, a bad calibration).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

BOARD_GREY = 120.0
"""The balanced board's grey level (0–255): about what the lab's mid-grey boards read on their own."""
MAX_GAIN = 2.5
MIN_SAMPLES = 200
"""Bare-board pixels needed to trust a balance; with fewer, no balance is applied."""
CELL_SHARE = 0.5
"""The brighter share of the bare-board pixels taken as the board's cells (the rest is its grid lines)."""


@dataclass(frozen=True)
class Balance:
    """Per-channel gains (B, G, R) that turn the board into neutral grey, and the board's measured colour."""

    gains: tuple[float, float, float] = (1.0, 1.0, 1.0)
    board_bgr: tuple[float, float, float] = (BOARD_GREY, BOARD_GREY, BOARD_GREY)

    def apply(self, bgr: np.ndarray) -> np.ndarray:
        """Balanced uint8 BGR pixels (any shape ending in 3)."""
        pixels = np.ascontiguousarray(bgr, dtype=np.uint8)
        if self.gains == (1.0, 1.0, 1.0):
            return pixels
        shape = pixels.shape
        image = pixels.reshape(-1, 1, 3) if pixels.ndim != 3 else pixels
        return cv2.LUT(image, self._table).reshape(shape)

    @cached_property
    def _table(self) -> np.ndarray:
        """1×256×3 uint8 lookup table of the gains."""
        levels = np.arange(256, dtype=np.float32)[:, None] * np.asarray(self.gains, np.float32)
        return np.clip(np.rint(levels), 0, 255).astype(np.uint8).reshape(1, 256, 3)


NO_BALANCE = Balance()
BARE_BOARD_MM = 4.0
"""How close to the board (mm) a pixel must read to be bare board."""
SAMPLE_STEP = 6
"""Every how many half-resolution pixels the bare board is sampled."""


def bare_board_pixels(color: np.ndarray, points: np.ndarray, raw_half: np.ndarray, extent_x, extent_y) -> np.ndarray:
    """BGR samples (N×3) of the bare board: half-resolution pixels (``points``: their world x, y, z in mm,
    H/2×W/2×3, from ``raw_half``, the depth at every second pixel and row) that read as the board's surface
    inside its extent."""
    step = SAMPLE_STEP
    sampled = np.ascontiguousarray(points[::step, ::step])
    bare = cv2.inRange(sampled, (extent_x[0], extent_y[0], -BARE_BOARD_MM), (extent_x[1], extent_y[1], BARE_BOARD_MM))
    rows, cols = np.nonzero((bare > 0) & (raw_half[::step, ::step] > 0))
    return color[rows * 2 * step, cols * 2 * step]


def frame_balance(frame, calibration, board) -> Balance:
    """The balance of a ``Frame`` whose board a calibration places (``board``: its ``BoardLayout``)."""
    from armlab.vision.heightmap import world_maps

    raw = np.asarray(frame.depth)[::2, ::2]
    points = world_maps(calibration).coarse_points(raw.astype(np.float32) * np.float32(frame.depth_scale * 1000.0))
    return board_balance(bare_board_pixels(frame.color, points, raw, board.extent_x, board.extent_y))


def board_balance(board_pixels_bgr: np.ndarray) -> Balance:
    """The balance of a frame from BGR samples of its bare board (N×3 uint8): its cells' median made grey."""
    pixels = np.asarray(board_pixels_bgr, np.float32).reshape(-1, 3)
    if len(pixels) < MIN_SAMPLES:
        return NO_BALANCE
    brightness = pixels.sum(axis=1)
    cells = pixels[brightness >= np.quantile(brightness, 1.0 - CELL_SHARE)]
    board = np.median(cells, axis=0)
    if np.any(board < 1.0):
        return NO_BALANCE
    gains = np.clip(BOARD_GREY / board, 1.0 / MAX_GAIN, MAX_GAIN)
    return Balance(tuple(float(g) for g in gains), tuple(float(b) for b in board))

"""The board's grid seen in the image: sub-pixel grid corners near where a calibration projects them (px, mm).

Each projected grid corner is refined to the crossing of the two dark grid lines around it (the crossing is the
point where the image gradients in a small window are balanced, ``cv2.cornerSubPix``). A corner is kept only if
the refinement stays close, the window shows dark lines on a light board and — when depth is given — the board
is visible there (not hidden by a block or the arm). Corners next to an AprilTag are hidden by the tag.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SEARCH_PX = 5
MAX_SHIFT_PX = 3.0
MIN_CONTRAST = 40.0
TAG_KEEP_OUT_MM = 30.0
BOARD_DEPTH_TOLERANCE_MM = 15.0


@dataclass(frozen=True)
class GridCorners:
    """Grid corners found in an image: world points (N×3, mm), predicted and measured pixels (N×2)."""

    world: np.ndarray
    predicted: np.ndarray
    measured: np.ndarray

    @property
    def errors_px(self) -> np.ndarray:
        return np.linalg.norm(self.measured - self.predicted, axis=1)

    @property
    def rms_px(self) -> float:
        return float(np.sqrt(np.mean(self.errors_px**2))) if len(self.world) else float("nan")


def visible_grid_points(board, tags_xy=None) -> np.ndarray:
    """The board's grid corners (N×3) that no AprilTag covers."""
    points = board.grid_points()
    if tags_xy is None:
        tags_xy = [(t.x, t.y) for t in board.tags]
    keep = np.ones(len(points), bool)
    for x, y in tags_xy:
        keep &= np.hypot(points[:, 0] - x, points[:, 1] - y) > TAG_KEEP_OUT_MM
    return points[keep]


def find_grid_corners(gray: np.ndarray, world: np.ndarray, predicted: np.ndarray,
                      board_depth_ok: np.ndarray | None = None) -> GridCorners:
    """Refine predicted grid-corner pixels (N×2) in a grey image; returns the corners that pass the checks.

    ``board_depth_ok`` (N,, bool) marks corners where the depth shows the bare board; None skips that check.
    """
    h, w = gray.shape
    margin = SEARCH_PX + 2
    inside = (
        (predicted[:, 0] >= margin) & (predicted[:, 0] < w - margin)
        & (predicted[:, 1] >= margin) & (predicted[:, 1] < h - margin)
    )
    if board_depth_ok is not None:
        inside &= board_depth_ok
    world, predicted = world[inside], predicted[inside]
    if not len(world):
        return GridCorners(np.zeros((0, 3)), np.zeros((0, 2)), np.zeros((0, 2)))
    image = gray.astype(np.float32)
    refined = cv2.cornerSubPix(
        image, predicted.astype(np.float32).reshape(-1, 1, 2).copy(), (SEARCH_PX, SEARCH_PX), (-1, -1),
        (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 40, 0.001),
    ).reshape(-1, 2).astype(np.float64)
    keep = np.linalg.norm(refined - predicted, axis=1) <= MAX_SHIFT_PX
    for i in np.flatnonzero(keep):
        u, v = (int(round(c)) for c in refined[i])
        patch = image[v - SEARCH_PX : v + SEARCH_PX + 1, u - SEARCH_PX : u + SEARCH_PX + 1]
        if patch.size == 0 or float(patch.max() - patch.min()) < MIN_CONTRAST:
            keep[i] = False
            continue
        centre = float(image[v, u])
        keep[i] = centre < float(np.percentile(patch, 50))
    return GridCorners(world[keep], predicted[keep], refined[keep])

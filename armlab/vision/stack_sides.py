"""The colours of the blocks under a stack's top, read from the sides of the stack the camera sees (image px).

From above only a stack's top face shows, but a camera looking down at an angle (every station: the camera sits
off the stack's vertical) also sees the sides that face it, one band per block, in order: walking in the image
from the top face toward where the stack's foot projects, one passes the top's own side, then the side of each
block under it, the bottom block's last. Along that walk the hues of a strip of pixels are read (sides are
shaded, so only their hue counts); the runs of one colour class are the bands. Counted from the foot — where the
stack stands on the board, which fixes the bottom band however the blocks above are turned or set off — the
runs are the blocks from the bottom up. A block whose band shows no colour class (a black piece, a side in deep
shadow, a stack right under the camera whose sides are not seen) is ``UNKNOWN``.
"""

from __future__ import annotations

import numpy as np

from armlab.vision.colors import UNKNOWN

STRIP_SHARE = 0.3
"""Half-width of the sampled strip as a share of the top face's edge in the image."""
BEYOND_FOOT = 1.2
"""How far past the foot's centre (in the foot's half edges) the walk reaches: to its far edge, not beyond."""
MIN_RUN_PX = 2
"""Shortest run (px along the walk) that is a band."""
MAX_GAP_PX = 2
"""Longest break inside one band (a seam, noise) that does not split it."""
MIN_WALK_PX = 2.0
"""Walk length per block below which the sides are not seen."""
STRIP_MAJORITY = 0.5
"""Share of a strip's pixels one class must hold for the walk to be of that class there."""


def _walk(crop, table, start: np.ndarray, direction: np.ndarray, length: int, half_width: float) -> np.ndarray:
    """The colour class (−1: none) at each pixel step along the walk: the majority of a strip across it."""
    r0, c0 = crop.origin
    h, w = crop.hsv.shape[:2]
    across = np.array([-direction[1], direction[0]])
    offsets = np.arange(-np.floor(half_width), np.floor(half_width) + 1.0)
    steps = np.arange(length, dtype=float)
    points = start + steps[:, None, None] * direction + offsets[None, :, None] * across
    cols = np.clip(np.rint(points[..., 0] - c0).astype(int), 0, w - 1)
    rows = np.clip(np.rint(points[..., 1] - r0).astype(int), 0, h - 1)
    labels = table.shade_labels(crop.hsv[rows, cols])
    counts = (labels[..., None] == np.arange(len(table.names))).sum(axis=1)
    best = np.argmax(counts, axis=1)
    return np.where(counts[np.arange(length), best] >= STRIP_MAJORITY * labels.shape[1], best, -1)


def _runs(walk: np.ndarray) -> list[int]:
    """The classes of the walk's bands in order: runs of one class at least MIN_RUN_PX long, breaks of up to
    MAX_GAP_PX inside a run bridged."""
    runs: list[list[int]] = []
    gap = 0
    for label in walk:
        if label < 0:
            gap += 1
            continue
        if runs and runs[-1][0] == label and gap <= MAX_GAP_PX:
            runs[-1][1] += 1 + gap
        else:
            runs.append([int(label), 1])
        gap = 0
    return [label for label, length in runs if length >= MIN_RUN_PX]


def below_colors(top, level_count: int, calibration, crop, table) -> list[str]:
    """The colour of each of the ``level_count`` blocks under ``top`` (a ``Block``), bottom first, from the
    balanced HSV of ``crop`` (a ``face_candidates.Crop``) classed by hue with ``table`` (a ``ColorTable``)."""
    head, foot = calibration.world_to_pixel([(top.x, top.y, top.z), (top.x, top.y, 0.0)])
    span = float(np.linalg.norm(foot - head))
    if span < MIN_WALK_PX * level_count:
        return [UNKNOWN] * level_count
    direction = (foot - head) / span
    corner = calibration.world_to_pixel([(top.x + top.edge_mm / 2.0, top.y, top.z)])[0]
    half_edge_px = float(np.linalg.norm(corner - head))
    length = int(span + BEYOND_FOOT * half_edge_px)
    runs = _runs(_walk(crop, table, head, direction, length, max(1.0, STRIP_SHARE * 2.0 * half_edge_px)))
    if runs and table.names[runs[0]] == top.color:
        runs = runs[1:]
    colors = [table.names[label] for label in reversed(runs[-level_count:])]
    return colors + [UNKNOWN] * (level_count - len(colors))

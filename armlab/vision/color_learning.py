"""A colour table learned from labelled frames: the balanced colours of real top faces (``truth.json``).

For every labelled cube whose top face is seen (the top of its stack), the pixels of a disc in the middle of the
face are taken, white-balanced by the frame's board (``color_balance``) and converted to HSV. Each colour's hue
range spans its pixels (1st to 99th percentile) widened by ``HUE_MARGIN`` toward each neighbouring colour, but
never past the middle of the gap between two neighbours, so colours the six do not use (cyan between green and
blue, magenta between violet and red) stay outside every range — except between yellow and green, where
nothing else lies: yellow (a narrow band) reaches ``HUE_MARGIN`` past its pixels and green takes the rest, so a
yellowish green is green. The saturation floor is the colour's 1st
percentile less ``SATURATION_MARGIN`` (never below ``MIN_SATURATION``, where the grey board lies); brightness only
has to clear ``MIN_VALUE`` (black), because shading and light vary far more than hue. YCrCb ranges are boxes over
the same pixels (one per third of the colour's hues), widened by ``YCRCB_MARGIN``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import ArmLabError
from armlab.vision.color_balance import board_balance
from armlab.vision.colors import COLOR_NAMES, COLORS_FORMAT, COLORS_VERSION, ColorTable, colors_from_dict
from armlab.vision.truth import Truth

HUE_MARGIN = 6.0
"""How far (OpenCV hue units, 0–179) a colour's range reaches beyond its labelled pixels toward a neighbour."""
OPEN_GAPS = (("yellow", "green"),)
"""Neighbours with nothing between them: the second reaches down to meet the first's margin."""
SATURATION_MARGIN = 20.0
MIN_SATURATION = 45.0
MIN_VALUE = 40.0
YCRCB_MARGIN = 18.0
YCRCB_PARTS = 3
MIN_LUMA = 16.0
"""Darkest luma (YCrCb Y) of any colour: like brightness in HSV, luma varies with shading far more than chroma."""
DISC_SHARE = 0.3
"""Radius of the sampled disc as a share of the face's edge in the image."""
MIN_PIXELS = 20


@dataclass(frozen=True)
class Samples:
    """Balanced BGR pixels (N×3 uint8) of labelled top faces, per colour (the station's names)."""

    pixels: dict[str, np.ndarray]

    def count(self, name: str) -> int:
        return len(self.pixels.get(name, ()))


def face_pixels(frame, calibration, truth: Truth, bare_board_bgr: np.ndarray) -> dict[str, list[np.ndarray]]:
    """Balanced BGR pixels of the middle of every visible labelled top face of one frame, per station colour."""
    balance = board_balance(bare_board_bgr)
    depth = frame.depth_mm()
    out: dict[str, list[np.ndarray]] = {}
    for piece in truth.pieces:
        if not piece.scored_cube or piece.size is None:
            continue
        same_column = [p for p in truth.pieces if abs(p.u - piece.u) < 1.0 and abs(p.v - piece.v) < 1.0]
        if piece.stack_level != max(p.stack_level for p in same_column):
            continue
        point = calibration.world_at_pixel(depth, (piece.u, piece.v))
        if point is None:
            continue
        distance = float(calibration.camera_depth(point)[0])
        radius = max(2, int(DISC_SHARE * CUBE_EDGE_MM[piece.size] * calibration.K[0, 0] / distance))
        u, v = int(round(piece.u)), int(round(piece.v))
        rows, cols = np.mgrid[-radius : radius + 1, -radius : radius + 1]
        disc = rows**2 + cols**2 <= radius**2
        patch = frame.color[v - radius : v + radius + 1, u - radius : u + radius + 1]
        if patch.shape[:2] != disc.shape:
            continue
        out.setdefault(piece.station_color, []).append(balance.apply(patch[disc]))
    return out


def _hue_extent(hues: np.ndarray, name: str) -> tuple[float, float]:
    """(low, high) hue of a colour's pixels, 1st–99th percentile; red's range is unwrapped around 0 (may be < 0)."""
    h = hues.astype(np.float64)
    if name == "red":
        h = np.where(h > 90.0, h - 180.0, h)
    return float(np.percentile(h, 1)), float(np.percentile(h, 99))


def _hue_ranges(extents: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """Each colour's hue range: its extent widened by HUE_MARGIN toward each neighbour, stopping at the middle of
    the gap; across an open gap the upper colour reaches down to the lower one's margin (unwrapped; red may
    start below 0)."""
    order = [n for n in COLOR_NAMES if n in extents]
    ranges = {}
    for i, name in enumerate(order):
        low, high = extents[name]
        before, after = order[i - 1], order[(i + 1) % len(order)]
        prev_high = extents[before][1] - (180.0 if i == 0 else 0.0)
        next_low = extents[after][0] + (180.0 if i == len(order) - 1 else 0.0)
        start = max(low - HUE_MARGIN, (low + prev_high) / 2.0 + 0.5)
        if (before, name) in OPEN_GAPS:
            start = min(low, prev_high + HUE_MARGIN + 1.0)
        ranges[name] = (start, min(high + HUE_MARGIN, (high + next_low) / 2.0 - 0.5))
    return ranges


def _hsv_ranges(low: float, high: float, saturation: float) -> list:
    """HSV ranges (OpenCV 8-bit) of an unwrapped hue interval, split where it crosses 0."""
    s = int(round(max(MIN_SATURATION, saturation)))
    lo, hi = int(np.ceil(low)), int(np.floor(high))
    if lo < 0:
        return [[[0, s, int(MIN_VALUE)], [min(hi, 179), 255, 255]], [[180 + lo, s, int(MIN_VALUE)], [179, 255, 255]]]
    return [[[lo, s, int(MIN_VALUE)], [min(hi, 179), 255, 255]]]


def _ycrcb_ranges(bgr: np.ndarray, hues: np.ndarray, name: str) -> list:
    """YCrCb boxes of a colour's pixels: one per third of its hue range (a wide colour such as violet would
    otherwise box in its neighbours), each its pixels' 1st–99th percentile widened by ``YCRCB_MARGIN``, any
    luma from ``MIN_LUMA``."""
    ycc = cv2.cvtColor(bgr.reshape(-1, 1, 3), cv2.COLOR_BGR2YCrCb).reshape(-1, 3).astype(np.float64)
    h = np.where(hues > 90, hues.astype(float) - 180.0, hues.astype(float)) if name == "red" else hues.astype(float)
    edges = np.percentile(h, [0.0, 100 / 3, 200 / 3, 100.0])
    boxes = []
    for k in range(YCRCB_PARTS):
        part = ycc[(h >= edges[k]) & (h <= edges[k + 1])]
        if len(part) < MIN_PIXELS // YCRCB_PARTS:
            continue
        low = np.clip(np.percentile(part, 1, axis=0) - YCRCB_MARGIN, 0, 255)
        high = np.clip(np.percentile(part, 99, axis=0) + YCRCB_MARGIN, 0, 255)
        low[0], high[0] = MIN_LUMA, 255
        boxes.append([[int(v) for v in low], [int(v) for v in high]])
    return boxes


def learn_colors(samples: Samples, reference: ColorTable) -> ColorTable:
    """The colour table the samples imply; colours with fewer than MIN_PIXELS keep ``reference``'s ranges."""
    hsv = {n: cv2.cvtColor(p.reshape(-1, 1, 3), cv2.COLOR_BGR2HSV).reshape(-1, 3)
           for n, p in samples.pixels.items() if len(p) >= MIN_PIXELS}
    if len(hsv) < 2:
        raise ArmLabError(f"learning colours needs labelled top faces of at least two colours; found {sorted(hsv)}")
    extents = {n: _hue_extent(px[:, 0], n) for n, px in hsv.items()}
    hue = _hue_ranges(extents)
    for name, (low, high) in hue.items():
        if low > high:
            a, b = extents[name]
            raise ArmLabError(
                f"the faces labelled {name} have hues {a % 180:.0f}–{b % 180:.0f} (OpenCV 0–179), which overlap "
                "their neighbouring colours' in the rainbow; check those labels (armlab label) and learn again")
    colors = {}
    for cls in reference.classes:
        entry = {"bgr": list(cls.bgr), "HSV": [[list(lo), list(hi)] for lo, hi in cls.hsv],
                 "YCrCb": [[list(lo), list(hi)] for lo, hi in cls.ycrcb]}
        if cls.name in hsv:
            px = hsv[cls.name]
            entry["HSV"] = _hsv_ranges(*hue[cls.name], float(np.percentile(px[:, 1], 1)) - SATURATION_MARGIN)
            entry["YCrCb"] = _ycrcb_ranges(samples.pixels[cls.name], px[:, 0], cls.name)
            entry["bgr"] = [int(v) for v in np.median(samples.pixels[cls.name], axis=0)]
        colors[cls.name] = entry
    return colors_from_dict({"format": COLORS_FORMAT, "version": COLORS_VERSION, "space": "HSV",
                             "balance": "board", "colors": colors})

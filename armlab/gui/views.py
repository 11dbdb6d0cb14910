"""The images behind the station's video views, as plain numpy/OpenCV functions (BGR uint8, camera pixels).

Video is the colour frame; Depth the depth colourised (near = red, far = blue, no data = black); Tags the
detected AprilTags drawn; Grid the board's 50 mm grid projected through the calibration; Bird's-eye the board
seen from above through the calibration's homography (world +x right, +y up); Blocks the detected blocks
drawn. Views that need something the station does not have yet show the colour frame with a note saying what
is missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.vision.apriltags import draw_tags
from armlab.vision.block_drawing import draw_detections
from armlab.vision.calibration import Calibration

VIEWS = ("Video", "Depth", "Tags", "Grid", "Bird's-eye", "Blocks")
BIRDSEYE = "Bird's-eye"
MAP_STEP_PX = 8
"""Spacing of the bird's-eye map's exactly computed points (px)."""
DEPTH_SAMPLE_STEP = 8
"""Every how many pixels (in u and v) the depth is sampled to choose the colour scale."""


@dataclass(frozen=True)
class Overlays:
    """What the detection thread last found: AprilTags (TagDetections) and blocks (a Detections, classified
    with the ColorTable ``colors``), each with the frame number it came from (-1: never), and the last error in
    plain words."""

    tags: tuple = ()
    tags_frame: int = -1
    blocks: object | None = None
    blocks_frame: int = -1
    colors: object | None = None
    error: str = ""


def with_note(image: np.ndarray, note: str) -> np.ndarray:
    """A copy of ``image`` with ``note`` written on a dark band across its top."""
    out = image.copy()
    cv2.rectangle(out, (0, 0), (out.shape[1], 44), (30, 30, 30), -1)
    cv2.putText(out, note, (14, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 2, cv2.LINE_AA)
    return out


def colorize_depth(depth: np.ndarray) -> np.ndarray:
    """Depth (H×W uint16, any units) as a BGR image, the colour scale spanning the frame's 1st to 99th
    percentile (near = red, far = blue); 0 (no data) is black."""
    sample = depth[::DEPTH_SAMPLE_STEP, ::DEPTH_SAMPLE_STEP]
    valid = sample[sample > 0]
    if valid.size == 0:
        return np.zeros((*depth.shape, 3), np.uint8)
    near, far = np.percentile(valid, (1, 99))
    scale = -255.0 / max(float(far - near), 1.0)
    index = cv2.convertScaleAbs(depth, alpha=scale, beta=255.0 - scale * near)
    image = cv2.applyColorMap(index, cv2.COLORMAP_JET)
    image[depth == 0] = 0
    return image


def grid_view(color: np.ndarray, cal: Calibration, board: BoardLayout = DEFAULT_BOARD) -> np.ndarray:
    """The board's grid corners (z = 0) and tag centres projected into the image through ``cal``."""
    out = color.copy()
    points = board.grid_points()
    pixels = cal.world_to_pixel(points)
    for (u, v), x in zip(pixels, points[:, 0], strict=True):
        if not (math.isfinite(u) and math.isfinite(v)):
            continue
        on_axis = abs(x) < 1e-6
        cv2.circle(out, (int(round(u)), int(round(v))), 4 if on_axis else 3,
                   (0, 255, 255) if on_axis else (255, 255, 0), -1, cv2.LINE_AA)
    tags = np.array([[t.x, t.y, t.z] for t in board.tags])
    for (u, v), tag in zip(cal.world_to_pixel(tags), board.tags, strict=True):
        cv2.drawMarker(out, (int(round(u)), int(round(v))), (0, 0, 255), cv2.MARKER_CROSS, 22, 2)
        cv2.putText(out, str(tag.id), (int(u) + 8, int(v) + 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 255), 2)
    return out


class BirdseyeWarp:
    """Remaps a raw camera image to the bird's-eye view in one step (lens distortion and homography together).

    The maps are computed once per calibration: exactly on a grid every ``MAP_STEP_PX`` bird's-eye pixels and
    bilinearly in between (the map is smooth: well under 0.1 px from the exact one), ~20 ms instead of ~1 s.
    """

    def __init__(self):
        self._cal: Calibration | None = None
        self._maps: tuple[np.ndarray, np.ndarray] | None = None

    def maps(self, cal: Calibration) -> tuple[np.ndarray, np.ndarray]:
        """(map_x, map_y): for every bird's-eye pixel, the raw camera pixel it shows (float32)."""
        if cal is not self._cal:
            w, h = cal.birdseye.size
            nx, ny = math.ceil((w - 1) / MAP_STEP_PX) + 1, math.ceil((h - 1) / MAP_STEP_PX) + 1
            gx, gy = np.meshgrid(np.linspace(0, w - 1, nx), np.linspace(0, h - 1, ny))
            coarse = cal.birdseye_to_pixel(np.column_stack([gx.ravel(), gy.ravel()])).astype(np.float32)
            at_x = np.tile((np.arange(w) * ((nx - 1) / (w - 1))).astype(np.float32), (h, 1))
            at_y = np.tile((np.arange(h) * ((ny - 1) / (h - 1))).astype(np.float32)[:, None], (1, w))
            self._maps = tuple(cv2.remap(np.ascontiguousarray(coarse[:, i].reshape(ny, nx)), at_x, at_y,
                                         cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE) for i in (0, 1))
            self._cal = cal
        return self._maps

    def __call__(self, color: np.ndarray, cal: Calibration) -> np.ndarray:
        map_x, map_y = self.maps(cal)
        return cv2.remap(color, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)


def render_view(view: str, frame, cal: Calibration | None, found: Overlays, warp: BirdseyeWarp) -> np.ndarray:
    """The BGR image of ``view`` for ``frame`` (a Frame) with the calibration and detections at hand."""
    color = frame.color
    if view == "Video":
        return color
    if view == "Depth":
        return colorize_depth(frame.depth)
    if view == "Tags":
        image = draw_tags(color, found.tags)
        return image if found.tags_frame >= 0 else with_note(image, "Looking for AprilTags…")
    if cal is None:
        return with_note(color, "Not calibrated yet: press Calibrate")
    if view == "Grid":
        return grid_view(color, cal)
    if view == BIRDSEYE:
        if cal.birdseye is None:
            return with_note(color, "This calibration has no bird's-eye view: calibrate again")
        return warp(color, cal)
    if view == "Blocks":
        if found.blocks is None:
            return with_note(color, found.error or "Detecting blocks…")
        return draw_detections(color, found.blocks, cal, found.colors)
    raise ValueError(f"unknown view {view!r}; choose one of {VIEWS}")

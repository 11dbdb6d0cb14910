"""Flat top faces in a world height map, measured in world millimetres (world frame, mm, rad).

Within each connected patch of pixels standing above the board, a pixel is *flat* when its 3×3-smoothed
height varies by less than ``flat_range_mm`` over 5×5 pixels: the tops of blocks are flat, the sides of towers
(seen obliquely, their height changes by ≥ 1.5 mm per pixel) and sloped surfaces are not, so a tower's sides never
merge with its top and touching blocks of different heights fall apart. Each flat core is grown back to the face's
edge within ``band_mm`` of its median height, and the face's outline is placed in the world where its pixel rays
meet the plane of that height. Size, centre and yaw come from that outline, not from pixel areas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.vision.heightmap import WorldMaps

SENTINEL_MM = -1000.0
"""Height given to pixels outside the patch so that the flatness test rejects their neighbours."""
EDGE_STEP = 3
"""Contour points between the ends of an edge segment used for the yaw estimate."""
EDGE_TOLERANCE = math.radians(20.0)
"""Segments further than this from the rough edge direction (modulo 90°) are corners, not edges."""


@dataclass(frozen=True, eq=False)
class Face:
    """A flat face: height z (mm), its outline (N×2 world mm), the image pixels of the face and of its flat
    interior (rows, cols arrays, full-image coordinates), and its bounding rectangle in the world: centre (2,),
    extents (2,) along the axes at ``yaw`` and ``yaw`` + 90° (``yaw`` modulo 90°, in (−45°, 45°], rad), and
    ``fill``, the share of the rectangle the outline covers."""

    z: float
    outline: np.ndarray
    pixels: tuple[np.ndarray, np.ndarray]
    core: tuple[np.ndarray, np.ndarray]
    centre: np.ndarray
    extent: np.ndarray
    yaw: float
    fill: float

    @property
    def width(self) -> float:
        return float(self.extent.min())

    @property
    def length(self) -> float:
        return float(self.extent.max())

    @property
    def area(self) -> float:
        return self.fill * self.width * self.length

    @property
    def long_axis(self) -> np.ndarray:
        """Unit vector (2,) along the rectangle's longer side."""
        angle = self.yaw + (math.pi / 2 if self.extent[1] > self.extent[0] else 0.0)
        return np.array([math.cos(angle), math.sin(angle)])


def smoothed_height(z: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """3×3 mean of ``z`` over ``valid`` pixels only (float32), SENTINEL_MM where none is valid."""
    weight = valid.astype(np.float32)
    total = cv2.boxFilter(np.where(valid, z, 0.0).astype(np.float32), -1, (3, 3), normalize=False)
    count = cv2.boxFilter(weight, -1, (3, 3), normalize=False)
    out = np.full(z.shape, SENTINEL_MM, np.float32)
    np.divide(total, count, out=out, where=count > 0)
    out[~valid] = SENTINEL_MM
    return out


def flat_pixels(smooth: np.ndarray, flat_range_mm: float) -> np.ndarray:
    """uint8 mask of pixels whose smoothed height varies less than ``flat_range_mm`` over their 5×5 window."""
    kernel = np.ones((5, 5), np.uint8)
    spread = cv2.subtract(cv2.dilate(smooth, kernel), cv2.erode(smooth, kernel))
    return ((spread < flat_range_mm) & (smooth > SENTINEL_MM)).astype(np.uint8)


def grow_face(core: np.ndarray, smooth: np.ndarray, holes: np.ndarray, z: float, band_mm: float) -> np.ndarray:
    """The face around a core (uint8 0/1): within 3 px of it, at its height (or without depth), holes filled."""
    near = cv2.dilate(core, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7)))
    grown = near & ((np.abs(smooth - z) < band_mm) | holes).astype(np.uint8)
    grown |= core
    contours, _ = cv2.findContours(grown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return grown
    filled = np.zeros_like(grown)
    cv2.drawContours(filled, [max(contours, key=cv2.contourArea)], -1, 1, cv2.FILLED)
    return filled


def wrap_quarter(angle):
    """``angle`` (rad, scalar or array) modulo 90° into (−45°, 45°]."""
    return -((-angle + math.pi / 4) % (math.pi / 2) - math.pi / 4)


def edge_yaw(outline: np.ndarray, rough: float) -> float:
    """Yaw (rad, modulo 90°) of a square-ish outline (N×2, in contour order): the length-weighted mean direction
    of its edge segments near ``rough``."""
    d = np.roll(outline, -EDGE_STEP, axis=0) - outline
    length = np.hypot(d[:, 0], d[:, 1])
    deviation = wrap_quarter(np.arctan2(d[:, 1], d[:, 0]) - rough)
    keep = (np.abs(deviation) < EDGE_TOLERANCE) & (length > 0)
    if not np.any(keep):
        return wrap_quarter(rough)
    return float(wrap_quarter(rough + float(np.average(deviation[keep], weights=length[keep]))))


def measure_face(mask: np.ndarray, core: np.ndarray, origin: tuple[int, int], z_face: float,
                 maps: WorldMaps) -> Face | None:
    """The world rectangle of a face mask (uint8, a crop whose top-left pixel is ``origin`` (row, col))."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    contour = max(contours, key=len).reshape(-1, 2)
    if len(contour) < 8:
        return None
    r0, c0 = origin
    outline = maps.on_plane(contour[:, 1] + r0, contour[:, 0] + c0, z_face).astype(np.float64)
    (_, _), (_, _), angle = cv2.minAreaRect(outline.astype(np.float32))
    yaw = edge_yaw(outline, math.radians(angle))
    axes = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    local = outline @ axes.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    extent = hi - lo
    centre = ((lo + hi) / 2.0) @ axes
    area = abs(cv2.contourArea(outline.astype(np.float32)))
    rows, cols = np.nonzero(mask)
    core_rows, core_cols = np.nonzero(core)
    return Face(
        z=z_face, outline=outline, pixels=(rows + r0, cols + c0), core=(core_rows + r0, core_cols + c0),
        centre=centre, extent=extent, yaw=yaw, fill=float(area / max(extent[0] * extent[1], 1e-6)),
    )

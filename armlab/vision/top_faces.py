"""Flat top faces in a world height map, measured in world millimetres (world frame, mm, rad).

Within each connected patch of pixels standing above the board, a pixel is *flat* when its 3×3-smoothed
height varies by less than ``flat_range_mm`` over 5×5 pixels: the tops of blocks are flat, the sides of towers
(seen obliquely, their height changes by ≥ 1.5 mm per pixel) and sloped surfaces are not, so a tower's sides never
merge with its top and touching blocks of different heights fall apart. Each flat core is grown back to the face's
edge within ``band_mm`` of its mean height, and the face's outline is placed in the world where its pixel rays
meet the plane of that height. Size, centre and yaw come from that outline, not from pixel areas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from armlab.vision.heightmap import WorldMaps

FLAT_WINDOW = np.ones((5, 5), np.uint8)
GROWTH = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
"""How far (3 px) a flat core grows back toward its face's edge."""
SENTINEL_MM = -1000.0
"""Height given to pixels outside the patch so that the flatness test rejects their neighbours."""
EDGE_STEP = 3
"""Contour points between the ends of an edge segment used for the yaw estimate."""
SQUARE_CORNERS = 1.15
"""A corner ratio an outline that has it is square by (no other measure asked for)."""
CORNER_SIN, EDGE_SIN = math.sin(math.radians(70.0)), math.sin(math.radians(20.0))
"""|sin 2φ| beyond which a bearing φ from a rectangle's axis points to a corner (within 10° of the diagonal),
and below which it points to an edge (within 10° of the axis)."""


@dataclass(frozen=True, eq=False)
class Face:
    """A flat face: height z (mm), its outline (N×2 world mm), its pixels and those of its flat interior (bool
    masks over a crop whose top-left pixel is ``origin`` (row, col)), and its bounding rectangle in the world:
    centre (2,), extents (2,) along the axes at ``yaw`` and ``yaw`` + 90° (``yaw`` modulo 90°, in (−45°, 45°],
    rad), ``fill`` (``core_fill``) and ``corners`` (``corner_ratio``), its outline in the crop's pixels
    (``contour``, N×2 column, row); ``width``/``length`` are the shorter and longer extents (mm)."""

    z: float
    outline: np.ndarray
    mask: np.ndarray
    core: np.ndarray
    origin: tuple[int, int]
    centre: np.ndarray
    extent: np.ndarray
    yaw: float
    fill: float
    corners: float
    contour: np.ndarray
    width: float = field(init=False)
    length: float = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "width", float(min(self.extent[0], self.extent[1])))
        object.__setattr__(self, "length", float(max(self.extent[0], self.extent[1])))

    @property
    def area(self) -> float:
        """Area of the bounding rectangle times the fill (mm²)."""
        return self.fill * self.width * self.length

    @property
    def axes(self) -> np.ndarray:
        """2×2 rotation whose columns are the rectangle's axes (at ``yaw`` and ``yaw`` + 90°) in the world."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def local(self, xy) -> np.ndarray:
        """World points (…×2, mm) in the rectangle's own axes about its centre."""
        return (np.asarray(xy) - self.centre) @ self.axes

    @property
    def long_axis(self) -> np.ndarray:
        """Unit vector (2,) along the rectangle's longer side."""
        angle = self.yaw + (math.pi / 2 if self.extent[1] > self.extent[0] else 0.0)
        return np.array([math.cos(angle), math.sin(angle)])


def smoothed_height(z: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """3×3 mean of ``z`` over ``valid`` pixels only (float32), SENTINEL_MM where none is valid: a pixel without
    depth inside a face (a dropout, a seam) takes its neighbours' height instead of breaking the face apart."""
    weight = valid.view(np.uint8).astype(np.float32)
    total = cv2.boxFilter(cv2.multiply(z, weight), -1, (3, 3), normalize=False)
    count = cv2.boxFilter(weight, -1, (3, 3), normalize=False)
    out = cv2.divide(total, count)
    out[count < 0.5] = SENTINEL_MM
    return out


def flat_pixels(smooth: np.ndarray, flat_range_mm: float) -> np.ndarray:
    """uint8 mask of pixels whose smoothed height varies less than ``flat_range_mm`` over their 5×5 window."""
    spread = cv2.subtract(cv2.dilate(smooth, FLAT_WINDOW), cv2.erode(smooth, FLAT_WINDOW))
    return ((spread < flat_range_mm) & (smooth > SENTINEL_MM)).astype(np.uint8)


def grow_face(core: np.ndarray, smooth: np.ndarray, valid: np.ndarray, holes: np.ndarray, z: float,
              band_mm: float) -> np.ndarray:
    """The face around a core (uint8 0/1): within 3 px of it, valid pixels at its height and pixels without
    depth, holes filled (worked out in the core's neighbourhood only)."""
    x, y, w, h = cv2.boundingRect(core)
    reach = GROWTH.shape[0] // 2
    box = (slice(max(y - reach, 0), y + h + reach), slice(max(x - reach, 0), x + w + reach))
    near = cv2.dilate(core[box], GROWTH)
    grown = near & (((np.abs(smooth[box] - z) < band_mm) & valid[box]) | holes[box]).view(np.uint8)
    grown |= core[box]
    contours, _ = cv2.findContours(grown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = np.zeros_like(core)
    if contours:
        grown[:] = 0
        cv2.drawContours(grown, [max(contours, key=cv2.contourArea)], -1, 1, cv2.FILLED)
        filled[box] = grown
    return filled


def wrap_quarter(angle):
    """``angle`` (rad, scalar or array) modulo 90° into (−45°, 45°]."""
    return -((-angle + math.pi / 4) % (math.pi / 2) - math.pi / 4)


def edge_yaw(outline: np.ndarray) -> float:
    """Yaw (rad, modulo 90°, in (−45°, 45°]) of a square-ish outline (N×2, in contour order): the directions θ
    of its edge segments, taken as 4θ so that all four edges agree, averaged weighted by length (the corners'
    segments, 45° off, cancel in pairs)."""
    d = outline[EDGE_STEP:] - outline[:-EDGE_STEP]
    quad = 4.0 * np.arctan2(d[:, 1], d[:, 0])
    length = np.hypot(d[:, 0], d[:, 1])
    return float(wrap_quarter(math.atan2(float(length @ np.sin(quad)), float(length @ np.cos(quad))) / 4.0))


def core_fill(core: np.ndarray) -> float:
    """Share of its minimum-area rectangle (image px) the flat core's convex hull covers: ≈ 1 for a square top,
    π/4 for a disc, ½ for a triangle. The core keeps the face's corners (growing it back rounds them)."""
    contours, _ = cv2.findContours(core, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours or sum(len(c) for c in contours) < 3:
        return 0.0
    return _hull_fill(cv2.convexHull(np.vstack(contours)))


def _hull_fill(hull: np.ndarray) -> float:
    (_, _), (w, h), _ = cv2.minAreaRect(hull)
    return float(cv2.contourArea(hull) / max((w + 1.0) * (h + 1.0), 1e-6))


def corner_ratio(local: np.ndarray) -> float:
    """Mean distance from the centre to the outline toward the rectangle's corners over that toward its edges,
    for an outline in the rectangle's own axes about its centre (N×2): ≈ 1.3 for a square (√2 less the
    rounding), 1 for a disc. |sin 2φ| = 2|u·v| / r² tells a bearing's nearness to the diagonal."""
    u, v = local[:, 0], local[:, 1]
    r2 = u * u + v * v
    sin2 = 2.0 * np.abs(u * v) / np.maximum(r2, 1e-12)
    r = np.sqrt(r2)
    corner, edge = r[sin2 > CORNER_SIN], r[sin2 < EDGE_SIN]
    return float(corner.sum() * len(edge) / (edge.sum() * len(corner))) if len(corner) and len(edge) else 1.0


@dataclass(frozen=True)
class Outline:
    """How square an outline is: ``fill`` (``core_fill``) and ``corners`` (``corner_ratio``)."""

    fill: float
    corners: float


def _centred_ratio(points: np.ndarray) -> float:
    """``corner_ratio`` of an outline (N×2 px, in order) about the middle of its own rectangle."""
    yaw = edge_yaw(points)
    axes = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    local = points @ axes.T
    return corner_ratio(local - (local.min(axis=0) + local.max(axis=0)) / 2.0)


def _dense_hull(hull: np.ndarray) -> np.ndarray:
    """A convex hull (N×2 px, in order) as points one pixel apart along its sides."""
    sides = np.roll(hull, -1, axis=0) - hull
    counts = np.maximum(1, np.hypot(sides[:, 0], sides[:, 1]).astype(int))
    side = np.repeat(np.arange(len(hull)), counts)
    step = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    return hull[side] + sides[side] * (step / counts[side])[:, None]


def _largest_contour(mask: np.ndarray) -> np.ndarray | None:
    """The longest outer contour (N×2 px, column, row) of a uint8 0/1 mask; None without one of 8 points."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    contour = max(contours, key=len).reshape(-1, 2)
    return contour if len(contour) >= 8 else None


def outline_shape(mask: np.ndarray) -> Outline | None:
    """The shape of a mask's largest outline measured in image pixels (uint8 0/1): near a top-down camera a
    face's image has its world shape to a few percent; None when there is no outline to measure. Its corners are
    the squarer of the outline's and (when the outline's alone are below ``SQUARE_CORNERS``) its convex hull's: a
    shadow or a seam that notches a square's edge lowers the first, not the second; a disc's hull is a disc."""
    contour = _largest_contour(mask)
    if contour is None:
        return None
    hull = cv2.convexHull(contour)
    corners = _centred_ratio(contour.astype(np.float64))
    if corners < SQUARE_CORNERS:
        corners = max(corners, _centred_ratio(_dense_hull(hull.reshape(-1, 2).astype(np.float64))))
    return Outline(_hull_fill(hull), corners)


def measure_face(mask: np.ndarray, core: np.ndarray, origin: tuple[int, int], z_face: float,
                 maps: WorldMaps) -> Face | None:
    """The world rectangle of a face (``mask``, ``core``: uint8 0/1 crops whose top-left pixel is ``origin``;
    the Face keeps them as bool views)."""
    contour = _largest_contour(mask)
    if contour is None:
        return None
    r0, c0 = origin
    outline = maps.on_plane(contour[:, 1] + r0, contour[:, 0] + c0, z_face).astype(np.float64)
    yaw = edge_yaw(outline)
    axes = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
    local = outline @ axes.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    middle = (lo + hi) / 2.0
    centre = middle @ axes
    return Face(z=z_face, outline=outline, mask=mask.view(bool), core=core.view(bool), origin=origin,
                centre=centre, extent=hi - lo, yaw=yaw, fill=core_fill(core), corners=corner_ratio(local - middle),
                contour=contour)

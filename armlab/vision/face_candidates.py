"""The measured top faces of one patch standing on the board: what each face looks like before it is called a
block or a distractor (world frame, mm).

Within a patch, flat cores (``top_faces``) are taken highest first; each is split where it holds two colours
(touching blocks of equal height), grown back to its face's edge and measured; a face that is a row of n equal
block-sized squares is split into n. Each face then gets its colour (from its interior's white-balanced pixels),
its outline as the colour image shows it (depth edges are blurred on real cameras: a cube's corners come out
round there), whether it is rounded (a semicircle's crown; then its body's centre) and the rim of a larger block
around it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING

import cv2
import numpy as np

from armlab.vision.colors import OTHER, ColorTable
from armlab.vision.heightmap import WorldMaps
from armlab.vision.top_faces import Face, Outline, flat_pixels, grow_face, measure_face, outline_shape, smoothed_height

if TYPE_CHECKING:
    from armlab.vision.blocks import DetectionConfig

MIN_CORE_PX = 12
"""Smallest flat core (px) that seeds a face."""
RING_PX = 16
"""How far around a face (px) its surroundings are examined: far enough to see a rim two blocks down."""
SQUARE_3, SQUARE_5 = np.ones((3, 3), np.uint8), np.ones((5, 5), np.uint8)
RING_KERNEL = np.ones((2 * RING_PX + 1, 2 * RING_PX + 1), np.uint8)
COLOR_REACH = np.ones((15, 15), np.uint8)
"""How far (7 px) beyond the depth's face its colour is looked for."""
EDGE_SHARE = 0.55
"""Image gradient (Sobel magnitude of the HSV value, as a share of the face's brightness) that bounds a face."""
MAX_REGISTRATION_PX = 8.0
"""Largest shift between a face in depth and in colour measured (real: 0–5 px)."""
MAX_REGISTRATION_SCALE = 0.03
"""Largest registration of depth toward the image centre taken (a share of the distance from it; real: ~1 %)."""
MIN_REGISTRATION_RADIUS_PX = 150.0
"""Faces nearer the principal point than this show too little of the registration to measure it."""
TYPICAL_REGISTRATION = 0.016
"""The registration real RealSense stations showed (1.3–1.8 % on five stations), taken as one more face's
measurement: a frame with no face to measure it on is placed as a typical camera would show it."""
SQUARE_CORNERS, SQUARE_FILL = 1.2, 0.82
"""A depth face this square (``corner_ratio``, ``core_fill``) needs no colour outline to be told from a disc (a
cylinder's reads 1.0–1.06 and 0.7–0.8)."""
OUTER_PERCENTILE = 97.0
"""Percentile of a face's pixels along the outward direction taken as its outer edge."""
SHADE_SHARE = 0.7
"""Pixels of the face's colour darker than this share of its interior's brightness are its shaded sides."""
MIN_COLOR_SHARE = 0.6
"""Share of the depth face its colour outline must cover to be used."""
ROUNDED_DROP_MM = 2.0
"""A face whose flat interior falls away by more than this (mm, outer thirds against the middle third) is a
semicircle's rounded crown (measured 3–6.5 mm; a flat top < 1 mm)."""
MAX_STACK = 16
"""Most blocks a stack is looked for with."""
CROWN_SAMPLES = 200
"""Pixels of a face's interior sampled to measure how rounded it is."""
ROUND_BODY_DROP_MM = 9.0
"""Points up to this far below a rounded crown, just outside it, are its body's upper half (a semicircle is 22 mm
high); a support under it lies lower."""
BODY_PERCENTILES = (2.0, 98.0)
"""Percentiles of a rounded body's points taken as its extents (robust to stray depth)."""
RIM_MIN_PX = 40
"""Pixels whole small blocks' heights below a small top face, just outside it, that show a large block's rim."""
RIM_OUTSIDE_MM = (1.5, 10.0)
"""How far outside a small top face a large block's rim lies ((38 − 25) / 2 mm, ± stacking offsets)."""
ROW_LENGTH_SHARE = 0.1
"""How far (share of n block edges) a row's length may be from n blocks' and still be split into n."""


@dataclass(frozen=True, eq=False)
class Crop:
    """One patch's window of the image (full-resolution slices), its depth and world height (mm), the region
    of interest and the patch's own pixels there (bool), and the window's white-balanced colour (BGR) with the
    colour table that classes it; its HSV, colour-class labels, labels by hue alone (``ColorTable.shade_labels``;
    int8, −1: none) and the gradient magnitude of its brightness (float32, Sobel) are made when first asked for."""

    window: tuple[slice, slice]
    depth: np.ndarray
    height: np.ndarray
    inside: np.ndarray
    patch: np.ndarray
    bgr: np.ndarray
    table: ColorTable

    @property
    def origin(self) -> tuple[int, int]:
        return self.window[0].start, self.window[1].start

    @cached_property
    def _classes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.table.hsv_labels(self.bgr)

    @property
    def hsv(self) -> np.ndarray:
        return self._classes[0]

    @property
    def labels(self) -> np.ndarray:
        return self._classes[1]

    @property
    def hues(self) -> np.ndarray:
        return self._classes[2]

    @cached_property
    def gradient(self) -> np.ndarray:
        value = self.hsv[..., 2]
        return cv2.magnitude(cv2.Sobel(value, cv2.CV_32F, 1, 0), cv2.Sobel(value, cv2.CV_32F, 0, 1))


@dataclass(frozen=True, eq=False)
class Candidate:
    """A measured face (from depth: its height, extents and yaw) and the patch it lies in, the shape of its
    outline (``shape``: the corners as the colour shows them, crisp where depth edges are blurred round, and the
    lesser fill of the colour's outline and the depth's flat core; the depth face's alone when the colour gives
    none), where it lies in the image with how far the colour reaches beyond the depth (``registration``; measured
    where the colour outline was made, or later where needed), its colour,
    whether it is rounded (a semicircle's crown; then its body's centre and the direction of its ridge, a world
    unit vector), the rim of a larger block one small block lower around it, and whether the region of interest
    cuts it."""

    face: Face
    crop: Crop
    shape: Outline
    registration: Registration
    color: str
    color_confidence: float
    rounded: bool
    rim_drops: tuple[float, ...]
    clipped: bool
    body_centre: np.ndarray | None = None
    ridge: np.ndarray | None = None

    @property
    def edge(self) -> float:
        """The face's edge (mm): the mean of the depth face's sides (the colour outline may take in a side of the
        block lit like its top)."""
        return (self.face.width + self.face.length) / 2.0


def patch_candidates(crop: Crop, config: DetectionConfig, maps: WorldMaps, principal: np.ndarray) -> list[Candidate]:
    """The measured faces of one patch (``principal``: the camera's principal point, px)."""
    z = crop.height
    valid = (crop.depth > 0) & (z > config.min_height_mm) & crop.inside
    holes = (crop.depth == 0) & crop.inside
    smooth = smoothed_height(z, valid & crop.patch)
    flat = flat_pixels(smooth, config.flat_range_mm)
    n, labels = cv2.connectedComponents(flat, connectivity=4)
    counts = np.bincount(labels.ravel(), minlength=n)
    heights = np.bincount(labels.ravel(), weights=smooth.ravel(), minlength=n) / np.maximum(counts, 1)
    classes = len(crop.table.names) + 1
    color_counts = np.bincount((labels * classes + crop.labels + 1).ravel(), minlength=n * classes).reshape(n, classes)
    taken = np.zeros(z.shape, bool)
    faces = []
    for i in sorted((i for i in range(1, n) if counts[i] >= MIN_CORE_PX), key=lambda i: -heights[i]):
        core_mask = labels == i
        parts = _split_by_color(core_mask, crop.labels, color_counts[i, 1:])
        claimed = parts[0] if len(parts) == 1 else np.logical_or.reduce(parts)
        for part in parts:
            z_face = float(heights[i] if len(parts) == 1 else smooth[part].sum() / max(np.count_nonzero(part), 1))
            grown = grow_face(part.view(np.uint8), smooth, valid, holes, z_face, config.band_mm) > 0
            mask = grown & ~taken if len(parts) == 1 else grown & ~taken & (part | ~claimed)
            face = measure_face(mask.view(np.uint8), part.view(np.uint8), crop.origin, z_face, maps)
            if face is None or face.area < config.min_face_mm2:
                continue
            taken |= mask
            faces += [_candidate(f, crop, valid, maps, config, principal) for f in _split_row(face, config, maps)]
    return faces


def _split_by_color(core: np.ndarray, color_labels: np.ndarray, counts: np.ndarray) -> list[np.ndarray]:
    """The core, or its parts of different colours when two colours each hold a quarter of it (touching
    blocks of equal height); ``counts`` holds the core's pixels per colour class."""
    several = np.flatnonzero((counts > 0) & (counts >= 0.25 * counts.sum()))
    if len(several) < 2:
        return [core]
    return [cv2.morphologyEx((core & (color_labels == index)).view(np.uint8), cv2.MORPH_OPEN, SQUARE_3) > 0
            for index in several]


def _split_row(face: Face, config: DetectionConfig, maps: WorldMaps) -> list[Face]:
    """A face that is a row of n equal block-sized squares (touching blocks of one colour), split into n
    measured anew. Its width must be a block's edge and its length n of them: a bar is not a row of cubes."""
    width, length = face.width, face.length
    n = round(length / width) if width > 0 else 1
    block_edge = min((config.large_mm, config.small_mm), key=lambda e: abs(e - width))
    if (n < 2 or abs(width - block_edge) > config.size_tolerance_mm or abs(length / n - width) > 0.08 * width
            or abs(length - n * block_edge) > ROW_LENGTH_SHARE * n * block_edge):
        return [face]
    axis, step = face.long_axis, length / n
    r0, c0 = face.origin

    def along(mask):
        rows, cols = np.nonzero(mask)
        return rows, cols, (maps.on_plane(rows + r0, cols + c0, face.z) - face.centre) @ axis / step + n / 2.0

    rows, cols, slot = along(face.mask)
    core_rows, core_cols, core_slot = along(face.core)
    parts = []
    for k in range(n):
        mask, core = np.zeros(face.mask.shape, np.uint8), np.zeros(face.core.shape, np.uint8)
        inside, core_inside = (slot >= k) & (slot < k + 1), np.abs(core_slot - k - 0.5) < 0.5 - 3.0 / step
        mask[rows[inside], cols[inside]] = 1
        core[core_rows[core_inside], core_cols[core_inside]] = 1
        part = measure_face(mask, core, face.origin, face.z, maps)
        if part is not None:
            parts.append(part)
    return parts


def _color_outline(face: Face, crop: Crop, index: int, placed: Registration, shaped: bool
                   ) -> tuple[Outline | None, Registration] | None:
    """The face as the colour image shows it — its shape when ``shaped`` (else None) and how far its colour
    reaches beyond its depth; None when its colour covers too little of it (a colour the table does not hold, a
    face in shadow).

    The face's colour is the region of its hue (by hue alone: its blurred edges are greyer than its middle) near
    the depth's face and lit like its interior (not its shaded sides). Its shape is the part of that free of
    strong edges (so not a side of the block across an edge from its top) that holds most of the face's flat core:
    crisp corners, where depth edges are blurred round. On real cameras the depth image is also registered to
    colour a little toward the image centre; the shift is measured on the face's outer edge (``placed``: where the
    face lies, away from the principal point), where no side of the block shows: how much farther out its colour
    reaches than its depth (``Registration``).
    """
    cols, rows = face.contour[:, 0], face.contour[:, 1]
    reach = COLOR_REACH.shape[0] // 2 + 1
    top, left = max(int(rows.min()) - reach, 0), max(int(cols.min()) - reach, 0)
    box = (slice(top, int(rows.max()) + reach + 1), slice(left, int(cols.max()) + reach + 1))
    mask, core = face.mask[box], face.core[box]
    inner = core if np.count_nonzero(core) >= 10 else mask
    brightness = crop.hsv[box][..., 2]
    level = _quantile(brightness[inner], 0.5)
    hue = crop.hues[box] == index
    seen = (cv2.dilate(mask.view(np.uint8), COLOR_REACH) > 0) & hue & (brightness >= SHADE_SHARE * level)
    if shaped:
        smooth = cv2.morphologyEx((seen & (crop.gradient[box] < EDGE_SHARE * level)).view(np.uint8),
                                  cv2.MORPH_OPEN, SQUARE_3)
        count, parts = cv2.connectedComponents(smooth, connectivity=4)
        if count < 2:
            return None
        best = int(np.argmax(np.bincount(parts[inner], minlength=count)[1:])) + 1
        seen = (cv2.dilate((parts == best).view(np.uint8), SQUARE_3) > 0) & hue
    if np.count_nonzero(seen & mask) < MIN_COLOR_SHARE * np.count_nonzero(mask):
        return None
    shape = outline_shape(seen.view(np.uint8)) if shaped else None
    if shaped and shape is None:
        return None
    colour_rows, colour_cols = np.nonzero(seen)
    depth_rows, depth_cols = np.nonzero(mask)
    outward = placed.outward

    def outer(c, r):
        return _quantile(c * outward[0] + r * outward[1], OUTER_PERCENTILE / 100.0)

    shift = float(np.clip(outer(colour_cols, colour_rows) - outer(depth_cols, depth_rows), 0.0, MAX_REGISTRATION_PX))
    return shape, replace(placed, shift=shift)


def placement(face: Face, crop: Crop, principal: np.ndarray) -> Registration:
    """Where a face lies in the image, its registration shift not measured (``Registration.shift`` None)."""
    moments = cv2.moments(face.mask.view(np.uint8), binaryImage=True)
    r0, c0 = crop.origin
    middle = np.array([moments["m10"] / moments["m00"] + c0, moments["m01"] / moments["m00"] + r0])
    radius = float(np.linalg.norm(middle - principal))
    return Registration(middle, (middle - principal) / max(radius, 1e-6), radius, None)


def measure_registration(c: Candidate) -> Registration | None:
    """A block-sized face's registration shift measured from its colour (None when its colour does not show)."""
    if c.color not in c.crop.table.names:
        return None
    seen = _color_outline(c.face, c.crop, c.crop.table.names.index(c.color), c.registration, shaped=False)
    return None if seen is None else seen[1]


def _quantile(values: np.ndarray, share: float) -> float:
    """The value of a 1-D array at ``share`` (0–1) of its sorted order (nearest rank, no interpolation)."""
    k = min(len(values) - 1, int(share * len(values)))
    return float(np.partition(values, k)[k])


@dataclass(frozen=True)
class Registration:
    """Where a face lies in the image and how far (px) its colour reaches beyond its depth along ``outward`` (the
    unit direction away from the principal point, ``radius`` px from it; None: not measured); ``pixel``: the
    depth face's centre."""

    pixel: np.ndarray
    outward: np.ndarray
    radius: float
    shift: float | None

    def centre(self, face: Face, maps: WorldMaps, scale: float) -> np.ndarray:
        """The face's centre (world x, y mm) moved ``scale`` × its radius outward: where the colour puts it when
        the depth is registered ``scale`` (a share of the distance from the principal point) toward the centre;
        near the image's edge the move stops at the edge."""
        height, width = maps.slope.shape[:2]
        ends = np.round([self.pixel, self.pixel + scale * self.radius * self.outward]).astype(int)
        ends = np.clip(ends, 0, [width - 1, height - 1])
        moved = maps.on_plane(ends[:, 1], ends[:, 0], face.z)
        return face.centre + (moved[1] - moved[0])


def registration_scale(registrations: list[Registration]) -> float:
    """The depth's registration toward the image centre (a share of a pixel's distance from the principal point)
    that the faces of one frame show: the median over measured faces far enough out to show it and
    ``TYPICAL_REGISTRATION`` (so a frame with few faces leans on what real cameras show), clamped to
    ``MAX_REGISTRATION_SCALE``."""
    shares = [r.shift / r.radius for r in registrations if r.shift is not None
              and r.radius >= MIN_REGISTRATION_RADIUS_PX]
    return float(np.clip(np.median([*shares, TYPICAL_REGISTRATION]), 0.0, MAX_REGISTRATION_SCALE))


def _candidate(face: Face, crop: Crop, valid, maps: WorldMaps, config: DetectionConfig, principal: np.ndarray
               ) -> Candidate:
    """Colour the face from its interior and outline it in colour, measure how rounded it is, and look at the
    pixels up to ``RING_PX`` around it: for the body of a rounded top (a semicircle's), for a rim when it is a
    small block on others."""
    inner = face.core if np.count_nonzero(face.core) >= 10 else face.mask
    name, confidence = config.colors.classify(None, crop.labels[inner])
    shape, registration = Outline(face.fill, face.corners), placement(face, crop, principal)
    if name != OTHER and block_sized(face, config) and (face.corners < SQUARE_CORNERS or face.fill < SQUARE_FILL):
        seen = _color_outline(face, crop, config.colors.names.index(name), registration, shaped=True)
        if seen is not None:
            shape, registration = Outline(min(face.fill, seen[0].fill), seen[0].corners), seen[1]
    rounded = not cube_like(face, config) and _crown_drop(face, crop, maps) > ROUNDED_DROP_MM
    mask = face.mask.view(np.uint8)
    (left, top), (right, bottom) = face.contour.min(axis=0), face.contour.max(axis=0)
    box = crop.inside[max(top - 2, 0) : bottom + 3, max(left - 2, 0) : right + 3]
    clipped = not box.all() and bool(np.any((cv2.dilate(mask, SQUARE_5) > 0) & ~crop.inside))
    small_on_top = face.z > config.small_mm + config.stack_tolerance_mm and face.length < (
        config.large_mm + config.small_mm) / 2.0
    if not (rounded or small_on_top):
        return Candidate(face, crop, shape, registration, name, confidence, False, (), clipped)
    ring = (cv2.dilate(mask, RING_KERNEL) > 0) & (mask == 0) & valid
    fr, fc = np.nonzero(ring)
    r0, c0 = crop.origin
    points = maps.points(crop.depth[fr, fc], fr + r0, fc + c0)
    local = face.local(points[:, :2])
    outside = np.max(np.abs(local) - face.extent / 2.0, axis=1)
    drop = face.z - points[:, 2]
    rim = _rim_drops(outside, drop, config) if small_on_top else ()
    body = ridge = None
    if rounded:
        upper = (outside < 12.0) & (drop < ROUND_BODY_DROP_MM) & (drop > -config.band_mm)
        body = _body_centre(face, local[upper])
        ridge = _ridge(np.vstack([_core_points(face, crop, maps), points[upper]]), face.centre)
    return Candidate(face, crop, shape, registration, name, confidence, rounded, rim, clipped, body, ridge)


def block_sized(face: Face, config: DetectionConfig) -> bool:
    """True when a face's depth extents could be a block's (or a cylinder's of a block's width): worth outlining
    in colour. Depth faces come out a few mm small (blurred edges)."""
    slack = 2.0 * config.size_tolerance_mm
    return (config.small_mm - slack <= face.width and face.length <= config.large_mm + slack
            and face.length < 1.2 * config.max_aspect * face.width)


def cube_like(face: Face, config: DetectionConfig) -> bool:
    """True when a face is a block's square at a height a stack of up to ``MAX_STACK`` blocks reaches (only large
    blocks under a large one). A semicircle's crown never is: it stands 22 mm above the board or an arch's top,
    16 mm off every large block's level."""
    shape, z = face, face.z
    edge = (shape.width + shape.length) / 2.0
    size = "large" if abs(edge - config.large_mm) < abs(edge - config.small_mm) else "small"
    nominal = config.large_mm if size == "large" else config.small_mm
    if shape.length >= config.max_aspect * shape.width or abs(edge - nominal) > config.size_tolerance_mm:
        return False
    below = z - nominal
    smalls = range(1 if size == "large" else MAX_STACK)
    return any(abs(below - k * config.large_mm - m * config.small_mm) <= config.stack_tolerance_mm
               for k in range(MAX_STACK) for m in smalls)


def _core_points(face: Face, crop: Crop, maps: WorldMaps) -> np.ndarray:
    """World points (N×3, mm) of up to ``CROWN_SAMPLES`` pixels of the face's flat interior with depth."""
    rows, cols = np.nonzero(face.core & (crop.depth > 0))
    step = max(1, len(rows) // CROWN_SAMPLES)
    rows, cols = rows[::step], cols[::step]
    r0, c0 = crop.origin
    return maps.points(crop.depth[rows, cols], rows + r0, cols + c0)


def _curvature_axes(points: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The directions (world unit 2-vectors) along which a surface bends most and least: a quadratic surface is
    fitted to its points (N×3, mm) about ``centre`` and its curvature's two directions are returned, the more
    curved first; None with too few points."""
    if len(points) < 12:
        return None
    x, y = points[:, 0] - centre[0], points[:, 1] - centre[1]
    A = np.column_stack([np.ones_like(x), x, y, x * x, x * y, y * y])
    try:
        _, _, _, xx, xy, yy = np.linalg.solve(A.T @ A, A.T @ points[:, 2])
    except np.linalg.LinAlgError:
        return None
    values, vectors = np.linalg.eigh(np.array([[2.0 * xx, xy], [xy, 2.0 * yy]]))
    order = np.argsort(-np.abs(values))
    return vectors[:, order[0]], vectors[:, order[1]]


def _ridge(points: np.ndarray, centre: np.ndarray) -> np.ndarray | None:
    """The direction (world unit 2-vector) a rounded top runs along: its least curved one."""
    axes = _curvature_axes(points, centre)
    return None if axes is None else axes[1]


def _crown_drop(face: Face, crop: Crop, maps: WorldMaps) -> float:
    """How much lower (mm, mean) the outer thirds of the face's flat interior lie than its middle third, along the
    direction it bends most (a fitted quadratic's, so the answer does not hang on how a near-square face's edges
    are turned): a few mm on a semicircle's rounded crown, ~0 on a flat top."""
    points = _core_points(face, crop, maps)
    axes = _curvature_axes(points, face.centre) if len(points) >= 30 else None
    if axes is None:
        return 0.0
    across = np.abs((points[:, :2] - face.centre) @ axes[0])
    reach = max(_quantile(across, 0.98), 1e-6)
    middle, outer = points[across < reach / 3.0, 2], points[across > 2.0 * reach / 3.0, 2]
    if len(middle) < 10 or len(outer) < 10:
        return 0.0
    return float(middle.mean() - outer.mean())


def _body_centre(face: Face, around: np.ndarray) -> np.ndarray:
    """World centre (2,, mm) of a rounded top's body: the middle of the extents, along the face's axes, of the
    face and the points ``around`` it (face-local mm) of its upper half. The flat crown alone is
    off centre by a few mm where one slope is seen more steeply than the other."""
    low, high = np.percentile(np.vstack([around, face.local(face.outline)]), BODY_PERCENTILES, axis=0)
    return face.centre + face.axes @ ((low + high) / 2.0)


def _rim_drops(outside: np.ndarray, drop: np.ndarray, config: DetectionConfig) -> tuple[float, ...]:
    """How far below a small top face rims of larger blocks show around it (mm, nearest first; a small block
    set off centre on another also shows the one under it).

    Between them lie only small blocks, so rims are searched at whole multiples of a small block's height.
    """
    beside = (outside > RIM_OUTSIDE_MM[0]) & (outside < RIM_OUTSIDE_MM[1])
    k = np.rint(drop[beside] / config.small_mm)
    k = k[(k >= 1) & (np.abs(drop[beside] - k * config.small_mm) < 5.0)].astype(np.int64)
    return tuple(float(n * config.small_mm) for n in np.flatnonzero(np.bincount(k, minlength=2) >= RIM_MIN_PX))

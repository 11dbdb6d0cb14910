"""Blocks and distractors in one RGB-D frame, in world coordinates (world frame, mm; yaw in degrees).

Depth gives the geometry, colour the class:

1. region of interest: the board minus the arm's silhouette at the frame's joint angles (``workspace``);
2. world height of every pixel from the cached per-calibration maps (``heightmap``); pixels more than
   ``min_height_mm`` above the board form patches (found at half resolution, then worked on at full
   resolution in a window around each);
3. in each patch, flat top faces are segmented by height (``top_faces``), split where one flat face holds two
   colours or is a row of equal squares (touching blocks), and measured in mm;
4. a face is a block when it is a square of a block's size standing at a height a stack of blocks can reach;
   anything else standing on the board is a distractor (cylinder, triangle, arch, semicircle or other);
5. colour from the face's interior pixels and the colour table (``colors``); the stack level from the top
   face's height and the block's size.

Only the top of a stack is visible from above: each column is reported as its top block with ``stack_level``
= the number of blocks under it. Faces under a higher face (the rim of a large block carrying a small one) are
not reported, nor faces cut by the arm's silhouette unless they still measure as a whole block. The result
depends only on the frame: a still scene gives the same detections frame after frame (``block_tracker``
smooths a live stream).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.errors import CalibrationError, HardwareError
from armlab.vision.calibration import Calibration
from armlab.vision.colors import ColorTable, default_colors
from armlab.vision.heightmap import WorldMaps, world_maps
from armlab.vision.top_faces import Face, flat_pixels, grow_face, measure_face, smoothed_height
from armlab.vision.workspace import region_of_interest

KINDS = ("cylinder", "triangle", "arch", "semicircle", "other")
"""Distractor kinds."""
MIN_PATCH_PX = 16
"""Smallest bounding box (half-resolution px²) of a patch standing above the board that is looked at."""
MIN_CORE_PX = 12
"""Smallest flat core (px) that seeds a face."""
RING_PX = 16
"""How far around a face (px) its surroundings are examined: far enough to see a rim two blocks down."""
SQUARE_3, SQUARE_5 = np.ones((3, 3), np.uint8), np.ones((5, 5), np.uint8)
RING_KERNEL = np.ones((2 * RING_PX + 1, 2 * RING_PX + 1), np.uint8)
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
ARCH_ENDS_MM = 22.0
"""How far beyond a semicircle's crown (~30 mm wide) the top of an arch under it reaches (64 mm wide: 17 mm,
± placing)."""
BODY_PERCENTILES = (2.0, 98.0)
"""Percentiles of a rounded body's points taken as its extents (robust to stray depth)."""
RIM_MIN_PX = 40
"""Pixels whole small blocks' heights below a small top face, just outside it, that show a large block's rim."""
RIM_OUTSIDE_MM = (1.5, 10.0)
"""How far outside a small top face a large block's rim lies ((38 − 25) / 2 mm, ± stacking offsets)."""
RIM_PREFERENCE_MM = 2.0
"""How much worse (mm) a stack with a rim may fit a top face's height and still be preferred to one without."""


@dataclass(frozen=True)
class DetectionConfig:
    """Settings of ``detect_blocks``; lengths in mm.

    ``large_mm``/``small_mm``: block edges. ``flat_range_mm``: the most a top face's smoothed height may vary
    over 5×5 pixels. ``band_mm``: how far from a face's height its edge pixels may lie. ``arm_margin_mm``: how
    much the arm's solids are grown before masking. ``size_tolerance_mm``: how far a square's edge may be from
    a block's and still be that block.
    """

    colors: ColorTable = field(default_factory=default_colors)
    board: BoardLayout = DEFAULT_BOARD
    large_mm: float = 38.0
    small_mm: float = 25.0
    min_height_mm: float = 10.0
    flat_range_mm: float = 5.0
    band_mm: float = 3.0
    arm_margin_mm: float = 5.0
    min_face_mm2: float = 60.0
    size_tolerance_mm: float = 6.0
    stack_tolerance_mm: float = 9.0
    max_aspect: float = 1.3
    min_fill: float = 0.7
    min_corner_ratio: float = 1.15


@dataclass(frozen=True)
class Block:
    """A block's visible top face: colour, size class, centre (x, y, z mm; z = top face), yaw (deg, modulo
    90° in (−45, 45]), blocks under it, confidence 0–1, and the measured edge of the face (mm).

    The detector reports cubes only; ``kind`` names another piece the planner is asked to move (an arch or a
    semicircle, made from its ``Distractor``), whose ``yaw_deg`` is then the finger axis that holds it by its
    ends (modulo 180°)."""

    color: str
    size: str
    x: float
    y: float
    z: float
    yaw_deg: float
    stack_level: int
    confidence: float
    edge_mm: float
    kind: str = "cube"

    def corners(self) -> np.ndarray:
        """World corners (4×3, mm) of the measured top face."""
        a = math.radians(self.yaw_deg)
        u, v = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        h = self.edge_mm / 2.0
        xy = np.array([self.x, self.y]) + np.array([(-h) * u - h * v, h * u - h * v, h * u + h * v, -h * u + h * v])
        return np.column_stack([xy, np.full(4, self.z)])

    def to_dict(self) -> dict:
        return {"color": self.color, "size": self.size, "x": round(self.x, 1), "y": round(self.y, 1),
                "z": round(self.z, 1), "yaw_deg": round(self.yaw_deg, 1), "stack_level": self.stack_level}


@dataclass(frozen=True)
class Distractor:
    """Something on the board that is not a block: its kind, centre (x, y mm; a rounded top's from its whole
    body), top height z (mm), confidence, colour name (nearest class), top outline (N×2 world mm at height z)
    and the direction of the top face's longer side (yaw, deg in (−90, 90]: an arch's span, a semicircle's
    ridge)."""

    kind: str
    x: float
    y: float
    z: float
    confidence: float
    color: str
    outline: tuple[tuple[float, float], ...] = ()
    yaw_deg: float = 0.0

    def to_dict(self) -> dict:
        return {"x": round(self.x, 1), "y": round(self.y, 1), "z": round(self.z, 1), "kind": self.kind}


@dataclass(frozen=True)
class Detections:
    """Everything found in one frame."""

    blocks: tuple[Block, ...] = ()
    distractors: tuple[Distractor, ...] = ()

    def to_dict(self) -> dict:
        """The document ``armlab detect`` prints (DESIGN.md, "Shared formats")."""
        return {"blocks": [b.to_dict() for b in self.blocks],
                "distractors": [d.to_dict() for d in self.distractors]}


def detect_blocks(frame, calibration: Calibration | None, config: DetectionConfig | None = None) -> Detections:
    """Blocks and distractors in ``frame`` (a ``Frame``), placed in the world by ``calibration``.

    Raises CalibrationError without a calibration or when it was made for another image size, and
    HardwareError when the frame has no depth at all.
    """
    config = config or DetectionConfig()
    if calibration is None:
        raise CalibrationError("block detection needs a camera calibration; calibrate first (or load one)")
    if (frame.width, frame.height) != (calibration.width, calibration.height):
        raise CalibrationError(f"the calibration is for {calibration.width}×{calibration.height} images, the frame "
                               f"is {frame.width}×{frame.height}; calibrate this camera mode")
    raw = np.asarray(frame.depth)
    if not raw.any():
        raise HardwareError("the depth image is empty (all zeros); check the depth stream — blocks are found by "
                            "their height")
    to_mm = np.float32(frame.depth_scale * 1000.0)
    maps = world_maps(calibration)
    roi = region_of_interest(calibration, config.board, frame.joints, frame.gripper_mm, config.arm_margin_mm,
                             raw, float(to_mm))
    coarse_raw = raw[::2, ::2]
    coarse = maps.coarse_height(coarse_raw.astype(np.float32) * to_mm)
    standing = cv2.bitwise_and(cv2.compare(coarse, config.min_height_mm, cv2.CMP_GT), roi[::2, ::2])
    standing = cv2.bitwise_and(standing, cv2.compare(coarse_raw, 0, cv2.CMP_GT))
    contours, _ = cv2.findContours(standing, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    faces = []
    for contour in contours:
        x, y, w, h = cv2.boundingRect(contour)
        if w * h < MIN_PATCH_PX:
            continue
        half = (slice(max(y - RING_PX // 2, 0), y + h + RING_PX // 2),
                slice(max(x - RING_PX // 2, 0), x + w + RING_PX // 2))
        window = (slice(2 * half[0].start, 2 * half[0].stop), slice(2 * half[1].start, 2 * half[1].stop))
        depth = raw[window].astype(np.float32) * to_mm
        patch = np.zeros((half[0].stop - half[0].start, half[1].stop - half[1].start), np.uint8)
        cv2.drawContours(patch, [contour], -1, 1, cv2.FILLED, offset=(-half[1].start, -half[0].start))
        patch = cv2.dilate(cv2.resize(patch, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST), SQUARE_3)
        patch = patch[: depth.shape[0], : depth.shape[1]] > 0
        crop = _Crop(window, depth, maps.height(depth, window), roi[window] > 0, patch)
        faces += _patch_faces(crop, config, maps, frame.color)
    return _classify(faces, config)


@dataclass(frozen=True, eq=False)
class _Crop:
    """One patch's window of the image (full-resolution slices), its depth and world height (mm), the region
    of interest and the patch's own pixels there (bool)."""

    window: tuple[slice, slice]
    depth: np.ndarray
    height: np.ndarray
    inside: np.ndarray
    patch: np.ndarray

    @property
    def origin(self) -> tuple[int, int]:
        return self.window[0].start, self.window[1].start


@dataclass(frozen=True, eq=False)
class _Candidate:
    """A measured face, its colour, whether it is rounded (a semicircle's crown; then its body's centre), the
    rim of a larger block one small block lower around it, and whether the region of interest cuts it."""

    face: Face
    color: str
    color_confidence: float
    rounded: bool
    rim_drops: tuple[float, ...]
    clipped: bool
    body_centre: np.ndarray | None = None


def _patch_faces(crop: _Crop, config: DetectionConfig, maps: WorldMaps, color) -> list[_Candidate]:
    """The measured faces of one patch."""
    z = crop.height
    valid = (crop.depth > 0) & (z > config.min_height_mm) & crop.inside
    holes = (crop.depth == 0) & crop.inside
    smooth = smoothed_height(z, valid & crop.patch)
    flat = flat_pixels(smooth, config.flat_range_mm)
    n, labels = cv2.connectedComponents(flat, connectivity=4)
    bgr = color[crop.window]
    counts = np.bincount(labels.ravel(), minlength=n)
    heights = np.bincount(labels.ravel(), weights=smooth.ravel(), minlength=n) / np.maximum(counts, 1)
    cores = [labels == i for i in sorted(range(1, n), key=lambda i: -heights[i]) if counts[i] >= MIN_CORE_PX]
    color_labels = np.full(z.shape, -1, np.int8)
    taken = np.zeros(z.shape, bool)
    faces = []
    for core_mask in cores:
        core_labels = config.colors.labels(config.colors.convert(bgr[core_mask]))
        color_labels[core_mask] = core_labels
        parts = _split_by_color(core_mask, color_labels, np.bincount(core_labels + 1, minlength=2)[1:])
        claimed = np.logical_or.reduce(parts)
        for part in parts:
            z_face = float(smooth[part].sum() / max(np.count_nonzero(part), 1))
            grown = grow_face(part.view(np.uint8), smooth, valid, holes, z_face, config.band_mm) > 0
            mask = grown & ~taken & (part | ~claimed)
            face = measure_face(mask.view(np.uint8), part.view(np.uint8), crop.origin, z_face, maps)
            if face is None or face.area < config.min_face_mm2:
                continue
            taken |= mask
            faces += [_candidate(f, crop, valid, maps, bgr, color_labels, config)
                      for f in _split_row(face, config, maps)]
    return faces


def _split_by_color(core: np.ndarray, color_labels: np.ndarray, counts: np.ndarray) -> list[np.ndarray]:
    """The core, or its parts of different colours when two colours each hold a quarter of it (touching
    blocks of equal height); ``counts`` holds the core's pixels per colour class."""
    several = np.flatnonzero(counts >= 0.25 * counts.sum())
    if len(several) < 2:
        return [core]
    return [cv2.morphologyEx((core & (color_labels == index)).view(np.uint8), cv2.MORPH_OPEN, SQUARE_3) > 0
            for index in several]


def _split_row(face: Face, config: DetectionConfig, maps: WorldMaps) -> list[Face]:
    """A face that is a row of n equal block-sized squares (touching blocks of one colour), split into n
    measured anew."""
    width, length = face.width, face.length
    n = round(length / width) if width > 0 else 1
    block_edge = min((config.large_mm, config.small_mm), key=lambda e: abs(e - width))
    if n < 2 or abs(width - block_edge) > config.size_tolerance_mm or abs(length / n - width) > 0.08 * width:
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


def _candidate(face: Face, crop: _Crop, valid, maps: WorldMaps, bgr, color_labels, config) -> _Candidate:
    """Colour the face from its interior, measure how rounded it is, and look at the pixels up to ``RING_PX``
    around it: for the body of a rounded top (a semicircle's), for a rim when it is a small block on others."""
    inner = face.core if np.count_nonzero(face.core) >= 10 else face.mask
    name, confidence = config.colors.classify(bgr[inner], color_labels[inner])
    rounded = not _cube_like(face, config) and _crown_drop(face, crop, maps) > ROUNDED_DROP_MM
    mask = face.mask.view(np.uint8)
    rows, cols = np.flatnonzero(face.mask.any(axis=1)), np.flatnonzero(face.mask.any(axis=0))
    box = crop.inside[max(rows[0] - 2, 0) : rows[-1] + 3, max(cols[0] - 2, 0) : cols[-1] + 3]
    clipped = not box.all() and bool(np.any((cv2.dilate(mask, SQUARE_5) > 0) & ~crop.inside))
    small_on_top = face.z > config.small_mm + config.stack_tolerance_mm and face.length < (
        config.large_mm + config.small_mm) / 2.0
    if not (rounded or small_on_top):
        return _Candidate(face, name, confidence, False, (), clipped)
    ring = (cv2.dilate(mask, RING_KERNEL) > 0) & (mask == 0) & valid
    fr, fc = np.nonzero(ring)
    r0, c0 = crop.origin
    points = maps.points(crop.depth[fr, fc], fr + r0, fc + c0)
    local = face.local(points[:, :2])
    outside = np.max(np.abs(local) - face.extent / 2.0, axis=1)
    drop = face.z - points[:, 2]
    rim = _rim_drops(outside, drop, config) if small_on_top else ()
    body = None
    if rounded:
        body = _body_centre(face, local[(outside < 12.0) & (drop < ROUND_BODY_DROP_MM) & (drop > -config.band_mm)])
    return _Candidate(face, name, confidence, rounded, rim, clipped, body)


def _cube_like(face: Face, config: DetectionConfig) -> bool:
    """True when the face is a block's square at a height a stack of up to ``MAX_STACK`` blocks reaches (only
    large blocks under a large one). A semicircle's crown never is: it stands 22 mm above the board or an arch's
    top, 16 mm off every large block's level."""
    edge = (face.width + face.length) / 2.0
    size = "large" if abs(edge - config.large_mm) < abs(edge - config.small_mm) else "small"
    nominal = config.large_mm if size == "large" else config.small_mm
    if face.length >= config.max_aspect * face.width or abs(edge - nominal) > config.size_tolerance_mm:
        return False
    below = face.z - nominal
    smalls = range(1 if size == "large" else MAX_STACK)
    return any(abs(below - k * config.large_mm - m * config.small_mm) <= config.stack_tolerance_mm
               for k in range(MAX_STACK) for m in smalls)


def _crown_drop(face: Face, crop: _Crop, maps: WorldMaps) -> float:
    """How much lower (mm, mean) the outer thirds of the face's flat interior lie than its middle third,
    across whichever of its axes they drop most: a few mm on a semicircle's rounded crown, ~0 on a flat top."""
    rows, cols = np.nonzero(face.core & (crop.depth > 0))
    if len(rows) < 30:
        return 0.0
    step = max(1, len(rows) // CROWN_SAMPLES)
    rows, cols = rows[::step], cols[::step]
    r0, c0 = crop.origin
    points = maps.points(crop.depth[rows, cols], rows + r0, cols + c0)
    local = face.local(points[:, :2])
    drops = [0.0]
    for axis in (0, 1):
        u = np.abs(local[:, axis]) / max(face.extent[axis] / 2.0, 1e-6)
        middle, outer = points[u < 1.0 / 3.0, 2], points[u > 2.0 / 3.0, 2]
        if len(middle) >= 10 and len(outer) >= 10:
            drops.append(float(middle.mean() - outer.mean()))
    return max(drops)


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


def _stack_level(c: _Candidate, size: str, supports: list[_Candidate], config: DetectionConfig
                 ) -> tuple[int, float] | None:
    """Blocks under a top face and the height mismatch (mm); None when no stack reaches the face's height.

    Larger blocks lie under smaller ones: under a large block only large ones; under a small one small ones
    down to the large block whose rim shows around it (seen beside the face, or measured as a supporting
    face), large ones below that. Height alone cannot tell 38 + 38 + 25 mm from 4 × 25 mm (1 mm apart), so a
    rim that fits the height within ``RIM_PREFERENCE_MM`` of the best wins.
    """
    z = c.face.z
    if size == "large":
        options = [(round((z - config.large_mm) / config.large_mm), 0, None)]
    else:
        drops = set(c.rim_drops)
        for s in supports:
            k = round((z - s.face.z) / config.small_mm)
            if k >= 1 and abs(z - s.face.z - k * config.small_mm) < 5.0:
                drops.add(k * config.small_mm)
        options = [(0, round((z - config.small_mm) / config.small_mm), None)]
        options += [(round((z - d) / config.large_mm), round(d / config.small_mm) - 1, d) for d in sorted(drops)]
    top = config.large_mm if size == "large" else config.small_mm
    scored = []
    for n_large, n_small, rim in options:
        if n_large < 0 or n_small < 0:
            continue
        error = abs(z - top - n_small * config.small_mm - n_large * config.large_mm)
        scored.append((error - (RIM_PREFERENCE_MM if rim is not None else 0.0), error, n_large + n_small))
    if not scored:
        return None
    _, error, level = min(scored)
    return None if error > config.stack_tolerance_mm else (level, error)


def _kind(c: _Candidate, config: DetectionConfig) -> str:
    """``cube`` or a distractor kind from the face's shape and surroundings."""
    face = c.face
    aspect = face.length / max(face.width, 1e-6)
    if c.rounded:
        return "semicircle"
    if face.fill < config.min_fill:
        return "triangle"
    if aspect >= config.max_aspect:
        return "arch" if face.length < 2.2 * config.large_mm else "other"
    if face.corners < config.min_corner_ratio:
        return "cylinder" if face.width < config.large_mm + config.size_tolerance_mm else "other"
    edge = (face.width + face.length) / 2.0
    if min(abs(edge - config.large_mm), abs(edge - config.small_mm)) > config.size_tolerance_mm:
        return "other"
    return "cube"


def _classify(candidates: list[_Candidate], config: DetectionConfig) -> Detections:
    """Blocks and distractors from the measured faces (faces under higher ones and clipped faces dropped)."""
    blocks, distractors = [], []
    supports = {id(c): [s for s in candidates if _supports(s.face, c.face, config, c.rounded)] for c in candidates}
    for c in candidates:
        face = c.face
        if any(c in supports[id(o)] for o in candidates):
            continue
        kind = _kind(c, config)
        if c.clipped and kind != "cube":
            continue
        edge = (face.width + face.length) / 2.0
        size = "large" if abs(edge - config.large_mm) < abs(edge - config.small_mm) else "small"
        nominal = config.large_mm if size == "large" else config.small_mm
        stack = _stack_level(c, size, supports[id(c)], config) if kind == "cube" else None
        x, y = (float(v) for v in face.centre)
        if kind == "cube" and stack is not None:
            level, error = stack
            shape = max(0.0, 1.0 - abs(edge - nominal) / (2 * config.size_tolerance_mm))
            shape *= max(0.0, 1.0 - error / (2 * config.stack_tolerance_mm))
            blocks.append(Block(c.color, size, x, y, face.z, math.degrees(face.yaw), level,
                                round(c.color_confidence * shape, 3), edge))
        else:
            kind = "other" if kind == "cube" else kind
            outline = tuple((float(p[0]), float(p[1])) for p in face.outline[:: max(1, len(face.outline) // 32)])
            if kind == "semicircle" and c.body_centre is not None:
                x, y = (float(v) for v in c.body_centre)
            along = face.long_axis
            yaw = math.degrees(math.atan2(along[1], along[0]))
            yaw = yaw - 180.0 if yaw > 90.0 else yaw + 180.0 if yaw <= -90.0 else yaw
            distractors.append(Distractor(kind, x, y, face.z, round(c.color_confidence, 3), c.color, outline, yaw))
    blocks.sort(key=lambda b: (b.x, b.y))
    distractors.sort(key=lambda d: (d.x, d.y))
    return Detections(tuple(blocks), tuple(distractors))


def _supports(lower: Face, upper: Face, config: DetectionConfig, rounded: bool = False) -> bool:
    """True when ``upper`` stands on ``lower``: it is higher, and its centre lies within ``lower``'s rectangle
    grown by 5 mm or ``lower`` lies wholly within a rim's width around it (the visible rim of a block under a
    smaller one; for a ``rounded`` upper face, a semicircle's, the ends of the arch under it)."""
    dx, dy = float(upper.centre[0] - lower.centre[0]), float(upper.centre[1] - lower.centre[1])
    if upper.z <= lower.z + 5.0 or math.hypot(dx, dy) > lower.length + upper.length:
        return False
    if np.all(np.abs(lower.local(upper.centre)) <= lower.extent / 2.0 + 5.0):
        return True
    around = upper.local(lower.outline)
    rim = ARCH_ENDS_MM if rounded else (config.large_mm - config.small_mm) / 2.0 + 4.0
    return bool(np.all(np.abs(around) <= upper.extent / 2.0 + rim))

"""Blocks and distractors in one RGB-D frame, in world coordinates (world frame, mm; yaw in degrees).

Depth gives the geometry, colour the class:

1. region of interest: the board minus the arm's silhouette at the frame's joint angles (``workspace``);
2. world height of every pixel from the cached per-calibration maps (``heightmap``); pixels more than
   ``min_height_mm`` above the board form patches;
3. in each patch, flat top faces are segmented by height (``top_faces``), split where one flat face holds two
   colours or is a row of equal squares (touching blocks), and measured in mm;
4. a face is a block when it is a square of a block's size standing at a height a stack of blocks can reach;
   anything else standing on the board is a distractor (cylinder, triangle, arch, semicircle or other);
5. colour from the face's interior pixels and the colour table (``colors``); the stack level from the top
   face's height and the block's size.

Only the top of a stack is visible from above: each column is reported as its top block with ``stack_level``
= the number of blocks under it. Faces partly hidden by the arm or under a higher face (the rim of a large
block carrying a small one) are not reported. The result depends only on the frame: a still scene gives the
same detections frame after frame (``block_tracker`` smooths a live stream).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from armlab.errors import CalibrationError, HardwareError
from armlab.vision.board import DEFAULT_BOARD, BoardLayout
from armlab.vision.calibration import Calibration
from armlab.vision.colors import ColorTable, default_colors
from armlab.vision.heightmap import WorldMaps, world_maps
from armlab.vision.top_faces import Face, flat_pixels, grow_face, measure_face, smoothed_height
from armlab.vision.workspace import region_of_interest

KINDS = ("cylinder", "triangle", "arch", "semicircle", "other")
"""Distractor kinds."""
MIN_CORE_PX = 12
"""Smallest flat core (px) that seeds a face."""
RIM_MIN_PX = 80
"""Pixels one small block's height below a small top face, just outside it, that show a larger block under it."""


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
    arm_margin_mm: float = 12.0
    min_face_mm2: float = 120.0
    size_tolerance_mm: float = 6.0
    stack_tolerance_mm: float = 9.0
    max_aspect: float = 1.3
    min_fill: float = 0.86


@dataclass(frozen=True)
class Block:
    """A block's visible top face: colour, size class, centre (x, y, z mm; z = top face), yaw (deg, modulo
    90° in (−45, 45]), blocks under it, confidence 0–1, and the measured edge of the face (mm)."""

    color: str
    size: str
    x: float
    y: float
    z: float
    yaw_deg: float
    stack_level: int
    confidence: float
    edge_mm: float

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
    """Something on the board that is not a block: its kind, top centre (x, y, z mm), confidence, colour name
    (nearest class) and top outline (N×2 world mm at height z)."""

    kind: str
    x: float
    y: float
    z: float
    confidence: float
    color: str
    outline: tuple[tuple[float, float], ...] = ()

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
    depth = frame.depth_mm()
    if not np.any(depth):
        raise HardwareError("the depth image is empty (all zeros); check the depth stream — blocks are found by "
                            "their height")
    maps = world_maps(calibration)
    roi = region_of_interest(calibration, config.board, frame.joints, frame.gripper_mm, config.arm_margin_mm)
    height = maps.height(depth)
    standing = ((height > config.min_height_mm) & (depth > 0)).astype(np.uint8)
    standing &= roi
    n, _, stats, _ = cv2.connectedComponentsWithStats(standing, connectivity=8)
    faces = []
    for i in range(1, n):
        x, y, w, h, area = stats[i]
        if area < 30:
            continue
        window = (slice(max(y - 4, 0), y + h + 4), slice(max(x - 4, 0), x + w + 4))
        faces += _patch_faces(window, height, depth, roi, config, maps, frame.color)
    return _classify(faces, config, frame.color)


@dataclass(frozen=True, eq=False)
class _Candidate:
    """A measured face, its colour, and what surrounds it: sloped surfaces falling away from it (a
    semicircle's top), the rim of a larger block one small block lower, or the edge of the region of interest."""

    face: Face
    color: str
    color_confidence: float
    sloped: bool
    rim: bool
    clipped: bool


def _patch_faces(window, height, depth, roi, config, maps: WorldMaps, color) -> list[_Candidate]:
    """The measured faces in one crop of the image."""
    z = height[window]
    inside = roi[window] > 0
    valid = (depth[window] > 0) & (z > config.min_height_mm) & inside
    holes = ((depth[window] == 0) & inside).astype(np.uint8)
    smooth = smoothed_height(z, valid)
    flat = flat_pixels(smooth, config.flat_range_mm)
    n, labels = cv2.connectedComponents(flat, connectivity=4)
    origin = (window[0].start, window[1].start)
    converted = config.colors.convert(color[window])
    cores = [labels == i for i in range(1, n)]
    cores = sorted((m for m in cores if np.count_nonzero(m) >= MIN_CORE_PX), key=lambda m: -float(np.median(z[m])))
    taken = np.zeros(z.shape, np.uint8)
    faces = []
    for core_mask in cores:
        parts = _split_by_color(core_mask, converted, config.colors)
        for part in parts:
            z_face = float(np.median(z[part]))
            others = np.logical_or.reduce([p for p in parts if p is not part], initial=np.zeros_like(part))
            mask = grow_face(part.astype(np.uint8), smooth, holes, z_face, config.band_mm) & ~(taken | others)
            face = measure_face(mask.astype(np.uint8), part.astype(np.uint8), origin, z_face, maps)
            if face is None or face.area < config.min_face_mm2:
                continue
            taken |= mask.astype(np.uint8)
            surroundings = _Surroundings(window, valid, flat, inside, maps, depth)
            faces += [_candidate(f, surroundings, color, config) for f in _split_row(face, config, maps)]
    return faces


def _split_by_color(core: np.ndarray, converted: np.ndarray, colors: ColorTable) -> list[np.ndarray]:
    """The core, or its parts of different colours when two colours each hold a quarter of it (touching
    blocks of equal height)."""
    parts = []
    total = np.count_nonzero(core)
    for name in colors.names:
        part = core & (colors.mask(converted, name) > 0)
        if np.count_nonzero(part) >= 0.25 * total:
            part = cv2.morphologyEx(part.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
            parts.append(part)
    return parts if len(parts) > 1 else [core]


def _split_row(face: Face, config: DetectionConfig, maps: WorldMaps) -> list[Face]:
    """A face that is a row of n equal block-sized squares (touching blocks of one colour), split into n."""
    width, length = face.width, face.length
    n = round(length / width) if width > 0 else 1
    block_edge = min((config.large_mm, config.small_mm), key=lambda e: abs(e - width))
    if n < 2 or abs(width - block_edge) > config.size_tolerance_mm or abs(length / n - width) > 0.08 * width:
        return [face]
    axis = face.long_axis
    rows, cols = face.pixels
    along = (maps.on_plane(rows, cols, face.z) - face.centre) @ axis
    core_rows, core_cols = face.core
    core_along = (maps.on_plane(core_rows, core_cols, face.z) - face.centre) @ axis
    step = length / n
    extent = np.array([step, width]) if face.extent[0] >= face.extent[1] else np.array([width, step])
    parts = []
    for k in range(n):
        offset = (k - (n - 1) / 2.0) * step
        sel, core_sel = np.abs(along - offset) < step / 2, np.abs(core_along - offset) < step / 2 - 3.0
        parts.append(Face(face.z, face.outline, (rows[sel], cols[sel]), (core_rows[core_sel], core_cols[core_sel]),
                          face.centre + offset * axis, extent, face.yaw, face.fill))
    return parts


@dataclass(frozen=True, eq=False)
class _Surroundings:
    """A crop's masks (valid depth above the board, flat, inside the region of interest) and the frame's depth."""

    window: tuple[slice, slice]
    valid: np.ndarray
    flat: np.ndarray
    inside: np.ndarray
    maps: WorldMaps
    depth: np.ndarray


def _candidate(face: Face, around: _Surroundings, color, config: DetectionConfig) -> _Candidate:
    """Colour the face from its interior and look at the pixels up to 7 px around it."""
    rows, cols = face.core
    if len(rows) < 10:
        rows, cols = face.pixels
    name, confidence = config.colors.classify(color[rows, cols])
    r0, c0 = around.window[0].start, around.window[1].start
    mask = np.zeros(around.valid.shape, np.uint8)
    mask[face.pixels[0] - r0, face.pixels[1] - c0] = 1
    near = cv2.dilate(mask, np.ones((9, 9), np.uint8)) > 0
    ring = (cv2.dilate(mask, np.ones((15, 15), np.uint8)) > 0) & (mask == 0) & around.valid
    clipped = bool(np.any(near & ~around.inside))
    fr, fc = np.nonzero(ring)
    fr, fc = fr + r0, fc + c0
    points = around.maps.points(around.depth[fr, fc], fr, fc)
    a = face.yaw
    local = (points[:, :2] - face.centre) @ np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    outside = np.max(np.abs(local) - face.extent / 2.0, axis=1)
    drop = face.z - points[:, 2]
    not_flat = around.flat[fr - r0, fc - c0] == 0
    sloped = (not_flat & (outside > 3.0) & (drop > config.band_mm) & (drop < 15.0)).sum() > 0.3 * len(face.pixels[0])
    rim = ((outside > 1.5) & (outside < 9.0) & (np.abs(drop - config.small_mm) < 5.0)).sum() >= RIM_MIN_PX
    return _Candidate(face, name, confidence, bool(sloped), bool(rim), clipped)


def _stack_level(c: _Candidate, size: str, config: DetectionConfig) -> tuple[int, float] | None:
    """Blocks under a top face and the height mismatch (mm); None when no stack reaches the face's height.

    Larger blocks lie under smaller ones: under a large block only large ones; under a small one a large
    block when its rim shows around it, otherwise small ones first (38 + 38 + 25 mm and 4 × 25 mm differ by
    only a millimetre, so the rim decides).
    """
    edge = config.large_mm if size == "large" else config.small_mm
    below = c.face.z - edge
    options = []
    for n_large in range(9):
        for n_small in range(9):
            if size == "large" and n_small:
                continue
            if size == "small" and below > config.stack_tolerance_mm and (n_small == 0) != c.rim:
                continue
            error = abs(below - n_large * config.large_mm - n_small * config.small_mm)
            options.append((error, n_large + n_small))
    error, level = min(options)
    return None if error > config.stack_tolerance_mm else (level, error)


def _kind(c: _Candidate, config: DetectionConfig) -> str:
    """``cube`` or a distractor kind from the face's shape and surroundings."""
    face = c.face
    aspect = face.length / max(face.width, 1e-6)
    if c.sloped:
        return "semicircle"
    if face.fill < 0.65:
        return "triangle"
    if aspect >= config.max_aspect:
        return "arch" if face.length < 2.2 * config.large_mm else "other"
    if face.fill < config.min_fill:
        return "cylinder" if face.width < config.large_mm + config.size_tolerance_mm else "other"
    edge = (face.width + face.length) / 2.0
    if min(abs(edge - config.large_mm), abs(edge - config.small_mm)) > config.size_tolerance_mm:
        return "other"
    return "cube"


def _classify(candidates: list[_Candidate], config: DetectionConfig, color) -> Detections:
    """Blocks and distractors from the measured faces (faces under higher ones and clipped faces dropped)."""
    blocks, distractors = [], []
    for c in candidates:
        face = c.face
        if c.clipped or _under_higher(face, candidates):
            continue
        kind = _kind(c, config)
        edge = (face.width + face.length) / 2.0
        size = "large" if abs(edge - config.large_mm) < abs(edge - config.small_mm) else "small"
        nominal = config.large_mm if size == "large" else config.small_mm
        stack = _stack_level(c, size, config) if kind == "cube" else None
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
            distractors.append(Distractor(kind, x, y, face.z, round(c.color_confidence, 3), c.color, outline))
    blocks.sort(key=lambda b: (b.x, b.y))
    distractors.sort(key=lambda d: (d.x, d.y))
    return Detections(tuple(blocks), tuple(distractors))


def _under_higher(face: Face, candidates: list[_Candidate]) -> bool:
    """True when a higher face stands on this one: its centre lies within this face's rectangle grown by 5 mm
    (the visible rim of a block under a smaller one)."""
    a = face.yaw
    axes = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    for other in candidates:
        o = other.face
        if o.z <= face.z + 5.0:
            continue
        local = axes @ (o.centre - face.centre)
        if np.all(np.abs(local) <= face.extent / 2.0 + 5.0):
            return True
    return False

"""Blocks and distractors in one RGB-D frame, in world coordinates (world frame, mm; yaw in radians).

Depth gives the geometry, colour the class:

1. region of interest: the board minus the arm's silhouette at the frame's joint angles (``workspace``);
2. world position of every pixel from the cached per-calibration maps (``heightmap``); pixels standing more
   than ``min_height_mm`` above the board form patches (found at half resolution, then worked on at full
   resolution in a window around each).
   Standing means over the board's rectangle where the point is (not a wall or chair beyond it), clear of the
   board's fixtures (its rails) and, in a frame without joint angles, not joined to the arm's base;
3. the frame's colour is white-balanced by its bare board (``color_balance``);
4. in each patch, flat top faces are segmented by height, split where one flat face holds two colours or is a
   row of equal squares (touching blocks), measured in mm and outlined in colour (``face_candidates``);
5. a face is a block when it is a square of a block's size, of one of the six colours, standing at a height a
   stack of blocks can reach; anything else standing on the board is a distractor (cylinder, triangle, arch,
   semicircle or other);
6. the stack level from the top face's height and the block's size (``stack_levels``), and the colours of the
   blocks under it from the sides of the stack the camera sees (``stack_sides``).

Each column is reported as its top block with ``stack_level`` = the number of blocks under it, and those blocks
in ``Block.below`` (bottom first). Faces under a higher face (the rim of a large block carrying a small one) are
not reported, nor faces cut by the arm's silhouette unless they still measure as a whole block. The result
depends only on the frame: a still scene gives the same detections frame after frame (``block_tracker``
smooths a live stream).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.errors import CalibrationError, HardwareError
from armlab.vision.calibration import Calibration
from armlab.vision.color_balance import NO_BALANCE, bare_board_pixels, board_balance
from armlab.vision.colors import OTHER, UNKNOWN, ColorTable, default_colors
from armlab.vision.face_candidates import (
    MIN_REGISTRATION_RADIUS_PX,
    SQUARE_3,
    Candidate,
    Crop,
    block_sized,
    measure_registration,
    patch_candidates,
    registration_scale,
)
from armlab.vision.heightmap import WorldMaps, world_maps
from armlab.vision.stack_levels import stack_fit
from armlab.vision.stack_sides import below_colors
from armlab.vision.top_faces import Face
from armlab.vision.workspace import base_pixels, fixture_windows, region_of_interest, without_arm

KINDS = ("cylinder", "triangle", "arch", "semicircle", "other")
"""Distractor kinds."""
MIN_PATCH_PX = 36
"""Smallest bounding box (half-resolution px², about a quarter of a small block's face at 1 m) of a patch
standing above the board that is looked at."""
EDGE_MARGIN_MM = 25.0
"""How far beyond the board's extent (mm) what stands is still looked at: a piece at the edge is seen whole."""
ON_BOARD_MM = CUBE_EDGE_MM["large"] / 2.0
"""How far beyond the board's extent (mm) a piece's centre may lie and it still counts as on the board (half a
large block: it rests on the board)."""
WINDOW_MARGIN_PX = 4
"""Half-resolution pixels of board kept around a patch's bounding box in its window (the patch itself holds a
stack's lower blocks and rims; its colour outline looks up to 7 full-resolution pixels beyond a face)."""
REGISTRATION_SAMPLE = 7
"""How many faces the frame's depth registration is measured on (at least)."""
FAR_MM = 1e6
"""A bound no point reaches (mm)."""
MAX_SUPPORT_STEP_MM = 80.0
"""Most a face can stand above one it rests on (two large blocks: a rim two blocks down); anything higher over
a face hovers (a hand, the arm) and does not hide it."""
ARCH_ENDS_MM = 22.0
"""How far beyond a semicircle's crown (~30 mm wide) the top of an arch under it reaches (64 mm wide: 17 mm,
± placing)."""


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
    large_mm: float = CUBE_EDGE_MM["large"]
    small_mm: float = CUBE_EDGE_MM["small"]
    min_height_mm: float = 10.0
    flat_range_mm: float = 5.0
    band_mm: float = 3.0
    arm_margin_mm: float = 5.0
    min_face_mm2: float = 60.0
    size_tolerance_mm: float = 6.0
    stack_tolerance_mm: float = 9.0
    max_aspect: float = 1.3
    min_fill: float = 0.7
    min_corner_ratio: float = 1.1


@dataclass(frozen=True)
class Block:
    """A block's visible top face: colour, size class, centre (x, y, z mm; z = top face), yaw (rad, modulo
    π/2 in (−π/4, π/4]), blocks under it, confidence 0–1, and the edge of its face (mm: the size class's; a real
    camera's blurred depth measures it a few mm short).

    The detector reports cubes only; ``kind`` names another piece the planner is asked to move (an arch or a
    semicircle, made from its ``Distractor``), whose ``yaw`` is then the finger axis that holds it by its
    ends (modulo π). ``below``: the blocks under a stack's top, bottom first (their colour ``unknown`` where
    the camera sees none of their sides), placed square under it."""

    color: str
    size: str
    x: float
    y: float
    z: float
    yaw: float
    stack_level: int
    confidence: float
    edge_mm: float
    kind: str = "cube"
    below: tuple[Block, ...] = ()

    def corners(self) -> np.ndarray:
        """World corners (4×3, mm) of the measured top face."""
        a = self.yaw
        u, v = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        h = self.edge_mm / 2.0
        xy = np.array([self.x, self.y]) + np.array([(-h) * u - h * v, h * u - h * v, h * u + h * v, -h * u + h * v])
        return np.column_stack([xy, np.full(4, self.z)])

    def to_dict(self) -> dict:
        doc = {"color": self.color, "size": self.size, "x": round(self.x, 1), "y": round(self.y, 1),
               "z": round(self.z, 1), "yaw_deg": round(math.degrees(self.yaw), 1), "stack_level": self.stack_level}
        if self.below:
            doc["below"] = [{k: v for k, v in b.to_dict().items() if k != "yaw_deg"} for b in self.below]
        return doc


@dataclass(frozen=True)
class Distractor:
    """Something on the board that is not a block: its kind, centre (x, y mm; a rounded top's from its whole
    body), top height z (mm), confidence, colour name (nearest class), top outline (N×2 world mm at height z)
    and the direction of the top face's longer side (yaw, rad in (−π/2, π/2]: an arch's span, a semicircle's
    ridge)."""

    kind: str
    x: float
    y: float
    z: float
    confidence: float
    color: str
    outline: tuple[tuple[float, float], ...] = ()
    yaw: float = 0.0

    def to_dict(self) -> dict:
        return {"x": round(self.x, 1), "y": round(self.y, 1), "z": round(self.z, 1), "kind": self.kind}


@dataclass(frozen=True)
class Detections:
    """Everything found in one frame."""

    blocks: tuple[Block, ...] = ()
    distractors: tuple[Distractor, ...] = ()

    def to_dict(self) -> dict:
        """The document ``armlab detect`` prints (docs/architecture.md, "Shared file formats")."""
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
    points = maps.coarse_points(coarse_raw.astype(np.float32) * to_mm)
    standing = _standing(points, coarse_raw, roi[::2, ::2], config.board, config.min_height_mm,
                         fixture_windows(calibration, config.board, step=2))
    if frame.joints is None:
        standing = without_arm(standing, base_pixels(calibration, step=2))
    balance = NO_BALANCE
    if config.colors.balance == "board":
        board = config.board
        balance = board_balance(bare_board_pixels(frame.color, points, coarse_raw, board.extent_x, board.extent_y))
    contours, _ = cv2.findContours(standing, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    candidates = []
    for contour in contours:
        x, y, w, h = cv2.boundingRect(contour)
        if w * h < MIN_PATCH_PX:
            continue
        half = (slice(max(y - WINDOW_MARGIN_PX, 0), y + h + WINDOW_MARGIN_PX),
                slice(max(x - WINDOW_MARGIN_PX, 0), x + w + WINDOW_MARGIN_PX))
        window = (slice(2 * half[0].start, 2 * half[0].stop), slice(2 * half[1].start, 2 * half[1].stop))
        depth = raw[window].astype(np.float32) * to_mm
        patch = np.zeros((half[0].stop - half[0].start, half[1].stop - half[1].start), np.uint8)
        cv2.drawContours(patch, [contour], -1, 1, cv2.FILLED, offset=(-half[1].start, -half[0].start))
        patch = cv2.dilate(cv2.resize(patch, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST), SQUARE_3)
        patch = patch[: depth.shape[0], : depth.shape[1]] > 0
        crop = Crop(window, depth, maps.height(depth, window), roi[window] > 0, patch,
                    balance.apply(frame.color[window]), config.colors)
        candidates += patch_candidates(crop, config, maps, calibration.K[:2, 2])
    return _classify(candidates, config, calibration, maps)


def _standing(points: np.ndarray, raw: np.ndarray, roi: np.ndarray, board: BoardLayout, min_height_mm: float,
              fixtures) -> np.ndarray:
    """uint8 mask (255) of the pixels of a half-resolution point map (world x, y, z, H×W×3 mm) that stand on the
    board: higher than ``min_height_mm``, inside the region of interest, over the board's rectangle where they
    are (a wall or a chair beyond it is not on the board; ``EDGE_MARGIN_MM`` more, so that a piece at its edge is
    seen whole) and not on its fixtures (``fixtures``: each with the window of the map it can show in)."""
    (x0, x1), (y0, y1) = board.extent_x, board.extent_y
    m = EDGE_MARGIN_MM
    inside = cv2.inRange(points, (x0 - m, y0 - m, min_height_mm), (x1 + m, y1 + m, FAR_MM))
    for f, window in fixtures:
        on = cv2.inRange(np.ascontiguousarray(points[window]), (f.x[0], f.y[0], -FAR_MM), (f.x[1], f.y[1], f.top_mm))
        inside[window] = cv2.subtract(inside[window], on)
    return cv2.bitwise_and(cv2.bitwise_and(inside, roi), cv2.compare(raw, 0, cv2.CMP_GT))


def _kind(c: Candidate, config: DetectionConfig) -> str:
    """``cube`` or a distractor kind from the face's extents, its outline's corners and fill (in colour where it
    shows) and its surroundings."""
    face, shape = c.face, c.shape
    aspect = face.length / max(face.width, 1e-6)
    if c.rounded:
        return "semicircle"
    if shape.fill < config.min_fill:
        return "triangle"
    if aspect >= config.max_aspect:
        return "arch" if face.length < 2.2 * config.large_mm else "other"
    if shape.corners < config.min_corner_ratio:
        return "cylinder" if face.width < config.large_mm + config.size_tolerance_mm else "other"
    if min(abs(c.edge - config.large_mm), abs(c.edge - config.small_mm)) > config.size_tolerance_mm:
        return "other"
    return "cube"


def _size(c: Candidate, config: DetectionConfig) -> str:
    return "large" if abs(c.edge - config.large_mm) < abs(c.edge - config.small_mm) else "small"


def _registrations(candidates: list[Candidate], config: DetectionConfig) -> list:
    """The measured registrations of the faces, measured on more of the block-sized coloured faces far from the
    principal point (farthest first) while fewer than ``REGISTRATION_SAMPLE`` are."""
    measured = [c.registration for c in candidates if c.registration.shift is not None]
    waiting = sorted((c for c in candidates if c.registration.shift is None and c.color != OTHER
                      and c.registration.radius >= MIN_REGISTRATION_RADIUS_PX and block_sized(c.face, config)),
                     key=lambda c: -c.registration.radius)
    for c in waiting[: max(0, REGISTRATION_SAMPLE - len(measured))]:
        found = measure_registration(c)
        if found is not None:
            measured.append(found)
    return measured


def _centre(c: Candidate, maps: WorldMaps, registration: float) -> tuple[float, float]:
    """A face's centre (world x, y mm), moved to where the colour puts it under the frame's registration."""
    centre = c.registration.centre(c.face, maps, registration)
    return float(centre[0]), float(centre[1])


def _block(c: Candidate, config: DetectionConfig, supports: list[Candidate], calibration: Calibration,
           centre: tuple[float, float]) -> Block | None:
    """The block a cube-shaped face of one of the six colours is, with the blocks under it; None when no stack
    of blocks reaches its height."""
    size = _size(c, config)
    fit = stack_fit(c, size, supports, config)
    if fit is None or c.color == OTHER:
        return None
    edges = {"large": config.large_mm, "small": config.small_mm}
    nominal = edges[size]
    shape = max(0.0, 1.0 - abs(c.edge - nominal) / (2 * config.size_tolerance_mm))
    shape *= max(0.0, 1.0 - fit.error_mm / (2 * config.stack_tolerance_mm))
    face = c.face
    x, y = centre
    top = Block(c.color, size, x, y, face.z, face.yaw, fit.level, round(c.color_confidence * shape, 3),
                nominal)
    if not fit.below:
        return top
    colors = below_colors(top, fit.level, calibration, c.crop, config.colors)
    heights = np.cumsum([edges[s] for s in fit.below]) * face.z / (sum(edges[s] for s in fit.below) + nominal)
    below = tuple(Block(name, s, x, y, float(z), top.yaw, k, 0.0 if name == UNKNOWN else top.confidence,
                        edges[s]) for k, (s, name, z) in enumerate(zip(fit.below, colors, heights, strict=True)))
    return replace(top, below=below)


def _distractor(c: Candidate, kind: str, centre: tuple[float, float]) -> Distractor:
    """A distractor at ``centre`` (the face's centre where the colour puts it); a semicircle at its body's
    centre, moved as its face's was."""
    face = c.face
    x, y = centre
    outline = tuple((float(p[0]), float(p[1])) for p in face.outline[:: max(1, len(face.outline) // 32)])
    if kind == "semicircle" and c.body_centre is not None:
        x, y = (float(v) for v in c.body_centre + (np.asarray(centre) - face.centre[:2]))
    along = c.ridge if kind == "semicircle" and c.ridge is not None else face.long_axis
    yaw = math.atan2(along[1], along[0])
    yaw = yaw - math.pi if yaw > math.pi / 2 else yaw + math.pi if yaw <= -math.pi / 2 else yaw
    return Distractor(kind, x, y, face.z, round(c.color_confidence, 3), c.color, outline, yaw)


def _classify(candidates: list[Candidate], config: DetectionConfig, calibration: Calibration, maps: WorldMaps
              ) -> Detections:
    """Blocks and distractors from the measured faces (faces under higher ones, clipped faces and faces off the
    board dropped), placed where the colour puts them."""
    blocks, distractors = [], []
    registration = registration_scale(_registrations(candidates, config))
    supports = {id(c): [s for s in candidates if _supports(s.face, c.face, config, c.rounded)] for c in candidates}
    (x0, x1), (y0, y1) = config.board.extent_x, config.board.extent_y
    m = ON_BOARD_MM
    for c in candidates:
        if any(c in supports[id(o)] for o in candidates):
            continue
        centre = _centre(c, maps, registration)
        if not (x0 - m <= centre[0] <= x1 + m and y0 - m <= centre[1] <= y1 + m):
            continue
        kind = _kind(c, config)
        if c.clipped and kind != "cube":
            continue
        block = _block(c, config, supports[id(c)], calibration, centre) if kind == "cube" else None
        if block is not None:
            blocks.append(block)
        else:
            distractors.append(_distractor(c, "other" if kind == "cube" else kind, centre))
    blocks.sort(key=lambda b: (b.x, b.y))
    distractors.sort(key=lambda d: (d.x, d.y))
    return Detections(tuple(blocks), tuple(distractors))


def _supports(lower: Face, upper: Face, config: DetectionConfig, rounded: bool = False) -> bool:
    """True when ``upper`` stands on ``lower``: it is higher (by no more than ``MAX_SUPPORT_STEP_MM``), and its
    centre lies within ``lower``'s rectangle grown by 5 mm or ``lower`` lies wholly within a rim's width around it
    (the visible rim of a block under a smaller one; for a ``rounded`` upper face, a semicircle's, the ends of the
    arch under it)."""
    dx, dy = float(upper.centre[0] - lower.centre[0]), float(upper.centre[1] - lower.centre[1])
    if not lower.z + 5.0 < upper.z <= lower.z + MAX_SUPPORT_STEP_MM:
        return False
    if math.hypot(dx, dy) > lower.length + upper.length:
        return False
    if np.all(np.abs(lower.local(upper.centre)) <= lower.extent / 2.0 + 5.0):
        return True
    if upper.width > lower.length:
        return False
    around = upper.local(lower.outline)
    rim = ARCH_ENDS_MM if rounded else (config.large_mm - config.small_mm) / 2.0 + 4.0
    return bool(np.all(np.abs(around) <= upper.extent / 2.0 + rim))

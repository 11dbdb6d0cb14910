"""Where to look for blocks: the board's pixels minus the arm's silhouette (raw image, uint8 masks 255/0).

The board mask covers the board rectangle projected through the calibration at z = 0 and at the height of the
tallest tower (a tower's top near the board's edge appears beyond the board's own outline), cached per
calibration. The arm's silhouette is its volume (``arm_shape.arm_solids`` at the frame's joint angles), each
solid grown by a margin and projected; an occluded block is left out rather than half seen. What the depth
shows nearer the camera than the arm (a tall tower's top in front of it) is kept.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import cv2
import numpy as np

from armlab.board import BoardLayout
from armlab.kinematics.arm_shape import arm_solids
from armlab.vision.calibration import Calibration

CYLINDER_SIDES = 16
MAX_HEIGHT_MM = 250.0
"""Tallest thing looked for on the board (a six-block tower is 228 mm)."""
IN_FRONT_MM = 30.0
"""How much nearer the camera than the arm (mm of depth) a pixel must be seen to be in front of it."""
ARM_GAP_PX = 3
ARM_GAP = np.ones((ARM_GAP_PX + 1, ARM_GAP_PX + 1), np.uint8)
"""Gaps (px of the mask given; half resolution in detection: about 6 mm) across which parts of the arm are joined."""
BASE_MARGIN_MM = 10.0
"""How much the base's solids are grown to make the zone that identifies the arm."""
_BASE_KEY = BoardLayout(tags=(), name="arm base", extent_x=(0.0, 0.0), extent_y=(0.0, 0.0))
CACHE_SIZE = 8
_BOARD_CACHE: OrderedDict[bytes, np.ndarray] = OrderedDict()
_BASE_CACHE: OrderedDict[bytes, np.ndarray] = OrderedDict()
_BASE_PIXELS_CACHE: OrderedDict[bytes, tuple[np.ndarray, np.ndarray]] = OrderedDict()
_WINDOW_CACHE: OrderedDict[bytes, list] = OrderedDict()
_LOCK = threading.Lock()


def _board_key(cal: Calibration, board: BoardLayout, height_mm: float) -> bytes:
    return np.concatenate([cal.T_camera_world.ravel(), cal.K.ravel(), cal.distortion.ravel(),
                           [*board.extent_x, *board.extent_y, cal.width, cal.height, height_mm]]).tobytes()


def _cached(cache: OrderedDict, key: bytes, make):
    """The value kept in ``cache`` under ``key``, made by ``make()`` (outside the lock) and kept when missing; the
    oldest entries beyond ``CACHE_SIZE`` are dropped."""
    with _LOCK:
        value = cache.get(key)
    if value is None:
        value = make()
        with _LOCK:
            cache[key] = value
            while len(cache) > CACHE_SIZE:
                cache.popitem(last=False)
    return value


def _read_only(mask: np.ndarray) -> np.ndarray:
    """``mask`` made read-only (a cached array is shared by every caller)."""
    mask.setflags(write=False)
    return mask


def board_mask(cal: Calibration, board: BoardLayout, height_mm: float = MAX_HEIGHT_MM) -> np.ndarray:
    """Pixels where something standing on the board rectangle, up to ``height_mm`` tall, can appear (the board
    at z = 0 and at z = ``height_mm``, projected; read-only, cached per calibration and board extents)."""

    def make():
        (x0, x1), (y0, y1) = board.extent_x, board.extent_y
        edge = np.linspace(0.0, 1.0, 21)[:-1]
        outline = np.vstack([np.column_stack([x0 + (x1 - x0) * edge, np.full(edge.size, y0)]),
                             np.column_stack([np.full(edge.size, x1), y0 + (y1 - y0) * edge]),
                             np.column_stack([x1 - (x1 - x0) * edge, np.full(edge.size, y1)]),
                             np.column_stack([np.full(edge.size, x0), y1 - (y1 - y0) * edge])])
        mask = np.zeros((cal.height, cal.width), np.uint8)
        for z in (0.0, height_mm):
            pixels = cal.world_to_pixel(np.column_stack([outline, np.full(len(outline), z)]))
            cv2.fillPoly(mask, [np.round(pixels).astype(np.int32)], 255)
        return _read_only(mask)

    return _cached(_BOARD_CACHE, _board_key(cal, board, height_mm), make)


def base_zone(cal: Calibration, margin_mm: float = BASE_MARGIN_MM) -> np.ndarray:
    """Pixels where the arm's base and shoulder turret can appear, whatever its joint angles (uint8 255/0,
    read-only, cached per calibration): the part of the arm that is always at the same place."""

    def make():
        mask = np.zeros((cal.height, cal.width), np.uint8)
        for solid in arm_solids(np.zeros(5), 30.0)[:2]:
            pixels = np.round(cal.world_to_pixel(solid_points(solid, margin_mm))).astype(np.int32)
            cv2.fillConvexPoly(mask, cv2.convexHull(pixels), 255)
        return _read_only(mask)

    return _cached(_BASE_CACHE, _board_key(cal, _BASE_KEY, margin_mm), make)


def base_pixels(cal: Calibration, step: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The (rows, columns) of the ``base_zone`` in an image subsampled by ``step`` (read-only, cached per
    calibration)."""

    def make():
        return tuple(_read_only(index) for index in np.nonzero(base_zone(cal)[::step, ::step]))

    return _cached(_BASE_PIXELS_CACHE, _board_key(cal, _BASE_KEY, float(step)), make)


def fixture_windows(cal: Calibration, board: BoardLayout, step: int = 1) -> list[tuple[object, tuple[slice, slice]]]:
    """Each of the board's fixtures with the image window (rows, columns, in pixels of an image subsampled by
    ``step``) its box projects into: where a pixel can show it (cached per calibration and board)."""

    def make():
        windows = []
        for fixture in board.fixtures:
            corners = [(x, y, z) for x in fixture.x for y in fixture.y for z in (0.0, fixture.top_mm)]
            x, y, w, h = cv2.boundingRect(np.round(cal.world_to_pixel(corners) / step).astype(np.int32))
            rows = slice(max(y - 1, 0), max(y + h + 1, 0))
            cols = slice(max(x - 1, 0), max(x + w + 1, 0))
            windows.append((fixture, (rows, cols)))
        return windows

    return _cached(_WINDOW_CACHE, _board_key(cal, board, float(step)) + repr(board.fixtures).encode(), make)


def without_arm(standing: np.ndarray, zone: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """``standing`` (uint8 mask) without its parts joined to ``zone`` (its pixels' rows and columns): the arm,
    found by its base when the frame carries no joint angles — everything standing on the board that reaches the
    base is the arm. Parts count as joined across gaps of up to ``ARM_GAP_PX`` (the depth loses the arm's thin
    black parts, its fingers come apart from its wrist); a block that close to the arm goes with it."""
    joined = cv2.dilate(standing, ARM_GAP)
    count, labels = cv2.connectedComponents(joined, connectivity=8)
    if count <= 1:
        return standing
    arm = np.unique(labels[zone])
    arm = arm[arm > 0]
    if not len(arm):
        return standing
    out = standing.copy()
    for label in arm:
        out[cv2.compare(labels, int(label), cv2.CMP_EQ) > 0] = 0
    return out


def solid_points(solid, margin_mm: float = 0.0) -> np.ndarray:
    """World points (N×3) on the hull of a solid grown by ``margin_mm``."""
    hx, hy, hz = np.asarray(solid.half_extents, float) + margin_mm
    if solid.kind == "cylinder":
        a = np.linspace(0.0, 2.0 * np.pi, CYLINDER_SIDES, endpoint=False)
        ring = np.column_stack([hx * np.cos(a), hx * np.sin(a)])
        local = np.vstack([np.column_stack([ring, np.full(len(ring), s * hz)]) for s in (-1.0, 1.0)])
    else:
        local = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return local @ solid.pose[:3, :3].T + solid.pose[:3, 3]


def arm_depth(cal: Calibration, joints, gripper_mm: float | None, margin_mm: float) -> np.ndarray:
    """Camera depth (mm, float32) of the arm over each pixel it covers, inf elsewhere: every solid grown by
    ``margin_mm``, its silhouette at the depth of its point nearest the camera."""
    solids = arm_solids(np.asarray(joints, float), 30.0 if gripper_mm is None else float(gripper_mm))
    depth = np.full((cal.height, cal.width), np.inf, np.float32)
    for solid in solids:
        points = solid_points(solid, margin_mm)
        pixels = np.round(cal.world_to_pixel(points)).astype(np.int32)
        near = float(np.min(cal.camera_depth(points)))
        x, y, w, h = cv2.boundingRect(pixels)
        x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + w, cal.width), min(y + h, cal.height)
        if x1 <= x0 or y1 <= y0:
            continue
        inside = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillConvexPoly(inside, cv2.convexHull(pixels - (x0, y0)), 1)
        window = depth[y0:y1, x0:x1]
        np.minimum(window, np.where(inside > 0, np.float32(near), np.float32(np.inf)), out=window)
    return depth


_last_region: tuple = (None, None, None, None)


def region_of_interest(cal: Calibration, board: BoardLayout, joints, gripper_mm, margin_mm: float,
                       depth_raw: np.ndarray | None = None, depth_to_mm: float = 1.0) -> np.ndarray:
    """The board minus the arm (read-only; without joint angles the arm cannot be placed and nothing is cut
    out). With the frame's raw depth (× ``depth_to_mm`` = mm), pixels seen nearer the camera than the arm
    there by ``IN_FRONT_MM`` are kept: a tall tower's top in front of it. The arm's part is kept for the last
    joint angles: a still arm costs nothing."""
    board_pixels = board_mask(cal, board)
    if joints is None:
        return board_pixels
    global _last_region
    key = (_board_key(cal, board, MAX_HEIGHT_MM), np.asarray(joints, float).tobytes(), gripper_mm, margin_mm)
    last_key, region, arm, box = _last_region
    if last_key != key:
        arm = arm_depth(cal, joints, gripper_mm, margin_mm)
        covered = np.isfinite(arm)
        region = np.where(covered, 0, board_pixels).astype(np.uint8)
        region.setflags(write=False)
        box = cv2.boundingRect(covered.view(np.uint8))
        _last_region = (key, region, arm, box)
    x, y, w, h = box
    if depth_raw is None or w == 0 or h == 0:
        return region
    window = (slice(y, y + h), slice(x, x + w))
    depth = depth_raw[window].astype(np.float32) * np.float32(depth_to_mm)
    front = (depth > 0) & (depth < arm[window] - IN_FRONT_MM) & (board_pixels[window] > 0)
    if not front.any():
        return region
    kept = region.copy()
    kept[window][front] = 255
    return kept

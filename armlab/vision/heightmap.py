"""Per-pixel maps that turn a depth image into world coordinates with one multiply-add (world frame, mm).

For a raw pixel (u, v) with undistorted ray r = (xₙ, yₙ, 1) and world direction D = R_wc·r, a measured depth d
(mm) gives the world point P = C + (g(u, v)·d + offset)·D, g the depth correction's gain along that ray
(``depth_correction``), so each world coordinate is linear in d: x = A_x(u, v)·d + B_x(u, v), and the same for
y and z (``Calibration.depth_lines``). The ray also meets a plane z = h at x = C_x + (h − C_z)·D_x/D_z (likewise
y), which places a region's outline exactly once its height is known. Half-resolution copies of the maps find
what stands on the board quickly. The maps cost ~0.3 s per calibration and are cached on its values.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.vision.calibration import Calibration

CACHE_SIZE = 4


@dataclass(frozen=True, eq=False)
class WorldMaps:
    """3×H×W float32 maps, one plane per world axis: (x, y, z) = A·d + B for depth d in mm; ``slope`` (H×W×2)
    holds the ray slopes D_x/D_z, D_y/D_z; ``camera_centre`` C (3,) mm."""

    A: np.ndarray
    B: np.ndarray
    slope: np.ndarray
    camera_centre: np.ndarray
    coarse: tuple[np.ndarray, np.ndarray]

    def coarse_points(self, depth_mm: np.ndarray) -> np.ndarray:
        """World (x, y, z) (H/2×W/2×3 float32, mm) on every second pixel and row, from the depth there
        (``depth[::2, ::2]`` in mm)."""
        A, B = self.coarse
        return cv2.add(cv2.multiply(A, cv2.merge([depth_mm, depth_mm, depth_mm])), B)

    def height(self, depth_mm: np.ndarray, region: tuple[slice, slice] | None = None) -> np.ndarray:
        """World z (mm) of every pixel of ``depth_mm`` (float32, the whole image or the crop ``region``).

        Pixels without depth come out as B_z (about the camera's height), which means nothing: test
        ``depth_mm > 0`` for validity.
        """
        window = region or (slice(None), slice(None))
        return cv2.add(cv2.multiply(self.A[2][window], depth_mm), self.B[2][window])

    def points(self, depth_mm: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """World points (N×3, mm) of the pixels (rows, cols) whose depths (N,, mm) are given."""
        index = np.asarray(rows) * self.A.shape[2] + cols
        a, b = (m.reshape(3, -1).take(index, axis=1) for m in (self.A, self.B))
        return (a * np.asarray(depth_mm, np.float32) + b).T

    def on_plane(self, rows, cols, z: float) -> np.ndarray:
        """World (x, y) (N×2, mm) where the rays of pixels (rows, cols) meet the plane at height ``z``."""
        slope = self.slope.reshape(-1, 2).take(np.asarray(rows) * self.slope.shape[1] + cols, axis=0)
        return self.camera_centre[:2] + (z - self.camera_centre[2]) * slope


def _build(cal: Calibration) -> WorldMaps:
    us, vs = np.meshgrid(np.arange(cal.width, dtype=np.float64), np.arange(cal.height, dtype=np.float64))
    rays = cal.rays(np.column_stack([us.ravel(), vs.ravel()]))
    A, B = (m.T.reshape(3, cal.height, cal.width).astype(np.float32) for m in cal.depth_lines(rays))
    slope = rays.slopes.reshape(cal.height, cal.width, 2).astype(np.float32)
    coarse = tuple(np.ascontiguousarray(np.moveaxis(m[:, ::2, ::2], 0, -1)) for m in (A, B))
    return WorldMaps(np.ascontiguousarray(A), np.ascontiguousarray(B), slope, rays.centre, coarse)


_CACHE: OrderedDict[bytes, WorldMaps] = OrderedDict()
_LOCK = threading.Lock()


def _key(cal: Calibration) -> bytes:
    depth = cal.depth
    numbers = np.concatenate([cal.K.ravel(), cal.distortion.ravel(), cal.T_camera_world.ravel(),
                              [depth.scale, depth.offset_mm, *depth.tilt, *depth.curvature, cal.width, cal.height]])
    return numbers.astype(np.float64).tobytes()


def world_maps(cal: Calibration) -> WorldMaps:
    """The maps of a calibration, built once and cached on its intrinsics, extrinsic and depth correction."""
    key = _key(cal)
    with _LOCK:
        maps = _CACHE.get(key)
        if maps is None:
            maps = _CACHE[key] = _build(cal)
            while len(_CACHE) > CACHE_SIZE:
                _CACHE.popitem(last=False)
        _CACHE.move_to_end(key)
    return maps

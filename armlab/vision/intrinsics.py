"""Intrinsic calibration from checkerboard images (cv2.calibrateCamera), beside the factory intrinsics (px)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from armlab.errors import BadFileError, CalibrationError

MIN_VIEWS = 3


@dataclass(frozen=True)
class IntrinsicResult:
    """K (3×3 px), distortion (k1, k2, p1, p2, k3), RMS reprojection error (px) and the views used."""

    K: np.ndarray
    distortion: np.ndarray
    rms_px: float
    image_size: tuple[int, int]
    views_used: tuple[str, ...]
    views_rejected: tuple[str, ...]


def checkerboard_points(pattern: tuple[int, int], square_mm: float) -> np.ndarray:
    """Inner-corner coordinates (N×3, mm) of a checkerboard with ``pattern`` = (columns, rows) inner corners."""
    cols, rows = pattern
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_mm
    return np.column_stack([grid, np.zeros(len(grid))]).astype(np.float32)


def find_checkerboard(gray: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """Sub-pixel inner corners (N×2) of the checkerboard in a grey image, or None if it is not found whole."""
    found, corners = cv2.findChessboardCornersSB(gray, pattern, flags=cv2.CALIB_CB_NORMALIZE_IMAGE)
    return corners.reshape(-1, 2) if found else None


def calibrate_intrinsics(images: dict[str, np.ndarray], pattern=(9, 6), square_mm: float = 25.0) -> IntrinsicResult:
    """K and distortion from named grey or BGR images of a checkerboard; views where it is not found are listed
    as rejected. Raises CalibrationError with fewer than three usable views or images of different sizes."""
    object_points, image_points, used, rejected = [], [], [], []
    size = None
    model = checkerboard_points(pattern, square_mm)
    for name, image in images.items():
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if size is not None and gray.shape[::-1] != size:
            raise CalibrationError(f"{name} is {gray.shape[1]}×{gray.shape[0]}, the others {size[0]}×{size[1]}; "
                                   "use images from one camera stream")
        size = gray.shape[::-1]
        corners = find_checkerboard(gray, pattern)
        if corners is None:
            rejected.append(name)
            continue
        object_points.append(model)
        image_points.append(corners.astype(np.float32))
        used.append(name)
    if len(used) < MIN_VIEWS:
        raise CalibrationError(
            f"the {pattern[0]}×{pattern[1]} checkerboard was found in {len(used)} of {len(images)} images; at least "
            f"{MIN_VIEWS} are needed (check --pattern, which counts inner corners, and show the whole board)"
        )
    rms, K, dist, _, _ = cv2.calibrateCamera(object_points, image_points, size, None, None)
    return IntrinsicResult(K, dist.reshape(-1)[:5], float(rms), tuple(size), tuple(used), tuple(rejected))


def read_images(paths) -> dict[str, np.ndarray]:
    """Images by file name; an unreadable file raises BadFileError naming it."""
    images = {}
    for path in map(Path, paths):
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise BadFileError(f"cannot read image {path}; give PNG or JPEG files of the checkerboard")
        images[str(path)] = image
    return images

"""Validation of a colour camera's intrinsics — K (3×3, px), lens distortion (OpenCV's k1 k2 p1 p2 [k3 …]) and
the image size (px) — before they reach OpenCV or numpy, wherever they are read (a frame folder's camera.json, a
calibration record, a live camera's frame).

A usable K is finite, [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with focal lengths fx, fy > 0 of a real lens for
that image size, square-ish pixels, next to no skew s and the principal point (cx, cy) inside the image.
"""

from __future__ import annotations

import numpy as np

FOCAL_RANGE = (0.1, 10.0)
"""Focal lengths (fx, fy) a camera has, as multiples of the image's larger side (a RealSense: about 0.7)."""
MAX_PIXEL_ASPECT = 2.0
"""Largest ratio of fy to fx (or fx to fy); real sensors have square pixels, fy/fx ≈ 1."""
MAX_SKEW_SHARE = 0.01
"""Largest skew K[0][1] as a share of fx (cameras have none)."""
MAX_DISTORTION = 100.0
"""Largest magnitude of a distortion coefficient (RealSense lenses: below 1; wide lenses' rational fits: tens)."""
DISTORTION_LENGTHS = (4, 5, 8, 12, 14)
"""Numbers of distortion coefficients OpenCV takes."""
MAX_IMAGE_SIDE = 16384
"""Largest image width or height (px) taken (a RealSense's colour stream: 1920)."""


def check_intrinsics(K, distortion, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """K (3×3) and distortion (N,) as float arrays, checked for a ``width``×``height`` image; raises ValueError
    saying, in one phrase, what is wrong."""
    for name, side in (("width", width), ("height", height)):
        if not isinstance(side, int | np.integer) or isinstance(side, bool) or not 0 < side <= MAX_IMAGE_SIDE:
            raise ValueError(f"the image {name} must be a whole number of pixels from 1 to {MAX_IMAGE_SIDE}, "
                             f"got {side!r}")
    try:
        K = np.array(K, dtype=float)
        distortion = np.array(distortion, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("K and the distortion must hold only numbers") from None
    if K.shape != (3, 3) or not np.all(np.isfinite(K)):
        raise ValueError(f"K must be a 3×3 matrix of finite numbers, got {_shape_or_values(K)}")
    if K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
        raise ValueError(f"K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got {K.tolist()}")
    low, high = (ratio * max(width, height) for ratio in FOCAL_RANGE)
    for name, focal in (("fx", K[0, 0]), ("fy", K[1, 1])):
        if not low <= focal <= high:
            raise ValueError(f"K's {name} is {focal:.6g} px; a camera's lies between {low:.0f} and {high:.0f} px "
                             f"for a {width}×{height} image")
    if not 1 / MAX_PIXEL_ASPECT <= K[1, 1] / K[0, 0] <= MAX_PIXEL_ASPECT:
        raise ValueError(f"K's fx {K[0, 0]:.6g} and fy {K[1, 1]:.6g} px differ too much for a real sensor")
    if abs(K[0, 1]) > MAX_SKEW_SHARE * K[0, 0]:
        raise ValueError(f"K's skew K[0][1] is {K[0, 1]:.6g}; a camera has none (0)")
    if not (0 <= K[0, 2] <= width and 0 <= K[1, 2] <= height):
        raise ValueError(f"K's principal point ({K[0, 2]:.6g}, {K[1, 2]:.6g}) px lies outside the {width}×{height} "
                         "image")
    if distortion.ndim != 1 or distortion.size not in DISTORTION_LENGTHS:
        raise ValueError("the distortion must be a list of 5 numbers (k1 k2 p1 p2 k3), got "
                         f"{_shape_or_values(distortion)}")
    if not np.all(np.isfinite(distortion)) or np.any(np.abs(distortion) > MAX_DISTORTION):
        raise ValueError(f"the distortion {distortion.tolist()} must be finite numbers within ±{MAX_DISTORTION:.0f}")
    return K, distortion


def _shape_or_values(array: np.ndarray) -> str:
    return f"shape {array.shape}" if array.size > 9 or array.ndim > 2 else str(array.tolist())

"""How a station's camera sees its board and depth: statistics measured the same way on real frames and on
simulated ones (colour in 8-bit BGR levels, world frame in mm, image in px).

Every statistic comes from one frame, its calibration and its board layout (``BoardView``):

- the board: its cells' colour and spread, its grid lines' darkness and width (a dip profile across the middle
  of every line segment: the darkness is the profile's minimum, the width the dip's area over its depth), and
  the table or frame beside the board (colour, grain, height);
- the light: a fit of the cells' brightness over the image, I = I₀·(1 + g_x·u + g_y·v − k·(u² + v²)) with
  u, v ∈ [−½, ½] across the image's width and height (gradient g, vignette k), the cells' slow mottle the fit
  leaves, and the colour noise of single pixels;
- the depth on the bare board after the calibration's correction: its noise (against a 15 px Gaussian mean),
  how far that noise is correlated (px), its holes, and the calibration's tilt and offset.

``face_statistics`` measures the blocks' top faces; ``look_measurement`` puts a frame's statistics together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.vision.calibration import Calibration
from armlab.vision.heightmap import world_maps

STANDING_MM = 6.0
"""A pixel reading this far above the board (mm) shows something standing on it."""
STANDING_MARGIN_PX = 15
"""Pixels this close to something standing are not bare board (its edges, its shadow, its depth ramp)."""
BARE_MM = 4.0
"""How close to the board (mm) a pixel must read to be bare board."""
TAG_MARGIN_MM = 8.0
ARM_BASE = ((-100.0, 100.0), 100.0)
"""The arm's base and mount, not board: |x| in this range and y below this (world mm), on every station."""
CELL_MARGIN_MM = 6.0
"""Pixels this far from the nearest grid line (mm) are the board's cells."""
LINE_WINDOW_MM = 12.0
"""Half-width of the profile across a grid line (mm); its outer half (beyond ``CELL_MARGIN_MM``) is cell."""
LINE_BIN_MM = 0.5
SEGMENT_HALF_MM = 15.0
"""Half-length (mm) of the stretch at the middle of each line segment whose profile is measured."""
MIN_LINE_DEPTH = 10.0
"""A profile whose dip is shallower than this (grey levels) shows no line (a worn one, a wrong calibration)."""
TABLE_BAND_MM = (60.0, 200.0)
"""The bands beside the board's extent (mm) whose pixels show the table (or frame) around the board."""
MOTTLE_BOX_PX = 5
MAX_NOISE_LEVELS = 8.0
"""Largest residual (levels) of a pixel against its 3×3 mean counted as noise."""
DEPTH_MEAN_PX = 15.0
"""σ (px) of the Gaussian mean the depth noise is measured against."""
MAX_DEPTH_RESIDUAL_MM = 4.0
FULL_WINDOW = 0.99
"""Share of a Gaussian mean's weight that must lie on valid pixels for the pixel's residual to count."""
MAX_CORRELATION_LAG_PX = 24
SLOW_STEP_PX = 4
"""Block size (px) over which slow variation (the board's mottle, the table's grain) is averaged first."""
SAMPLE_COLUMNS = 1024
"""Points are sampled as rows of this many (``cv2.remap`` takes maps of at most 32767 columns)."""

@dataclass(frozen=True, eq=False)
class BoardView:
    """A frame seen through its calibration (H×W arrays): its colour and grey (the mean of B, G and R), where
    each pixel's ray meets the board plane (world ``x``, ``y`` mm), the corrected height of its depth (``z`` mm,
    NaN without depth), its distance to the nearest grid line (mm), and masks: ``board`` (rays meeting the
    board's extent off its fixtures, tags and the arm's base), ``standing`` (within ``STANDING_MARGIN_PX`` of what
    stands on the board), ``bare`` (board read flat, away from what stands) and ``cells`` (bare, away from the
    grid lines)."""

    color: np.ndarray
    grey: np.ndarray
    depth_mm: np.ndarray
    calibration: Calibration
    layout: object
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    line_distance: np.ndarray
    board: np.ndarray
    standing: np.ndarray
    bare: np.ndarray
    cells: np.ndarray


def _line_offsets(x: np.ndarray, y: np.ndarray, layout) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (mm) of world points to the nearest vertical and horizontal grid line."""
    pitch = np.float32(layout.grid_pitch)
    dx = (x - np.float32(layout.grid_x[0] - pitch / 2)) % pitch - pitch / 2
    dy = (y - np.float32(layout.grid_y[0] - pitch / 2)) % pitch - pitch / 2
    return dx, dy


def board_view(frame, calibration: Calibration, layout) -> BoardView:
    """The ``BoardView`` of a frame under its calibration on a board layout (``board.BoardLayout``)."""
    maps = world_maps(calibration)
    depth = frame.depth_mm()
    centre = maps.camera_centre.astype(np.float32)
    x = centre[0] - centre[2] * maps.slope[..., 0]
    y = centre[1] - centre[2] * maps.slope[..., 1]
    valid = depth > 0
    z = np.where(valid, maps.height(depth), np.nan).astype(np.float32)
    (x0, x1), (y0, y1) = layout.extent_x, layout.extent_y
    board = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    for fixture in layout.fixtures:
        board &= ~((x >= fixture.x[0]) & (x <= fixture.x[1]) & (y >= fixture.y[0]) & (y <= fixture.y[1]))
    for tag in layout.tags:
        reach = tag.printed_mm * math.sqrt(0.5) + TAG_MARGIN_MM
        board &= (x - np.float32(tag.x)) ** 2 + (y - np.float32(tag.y)) ** 2 > np.float32(reach**2)
    (bx0, bx1), by1 = ARM_BASE
    board &= ~((x >= bx0) & (x <= bx1) & (y <= by1))
    above = (valid & (z > STANDING_MM)).view(np.uint8)
    size = 2 * STANDING_MARGIN_PX + 1
    standing = cv2.dilate(above, np.ones((size, size), np.uint8)).view(bool)
    with np.errstate(invalid="ignore"):
        bare = board & valid & (np.abs(z) < BARE_MM) & ~standing
    dx, dy = _line_offsets(x, y, layout)
    line_distance = np.minimum(np.abs(dx), np.abs(dy))
    return BoardView(frame.color, grey(frame.color), depth, calibration, layout, x, y, z, line_distance, board,
                     standing, bare, bare & (line_distance > CELL_MARGIN_MM))


# ---------------------------------------------------------------------------------------------- helpers


def robust_sigma(values) -> float:
    """1.4826 × the median absolute deviation: the σ of the bulk of ``values``, blind to outliers."""
    values = np.asarray(values, np.float64).ravel()
    return float(1.4826 * np.median(np.abs(values - np.median(values)))) if values.size else float("nan")


def grey(color: np.ndarray) -> np.ndarray:
    """The mean of B, G and R (float32)."""
    return color.astype(np.float32) @ np.full(3, 1.0 / 3.0, np.float32)


def normalised_uv(shape) -> tuple[np.ndarray, np.ndarray]:
    """u, v ∈ [−½, ½) across the image's width and height (H×W float32)."""
    h, w = shape
    u = np.arange(w, dtype=np.float32) / w - 0.5
    v = np.arange(h, dtype=np.float32) / h - 0.5
    return np.broadcast_to(u[None, :], shape), np.broadcast_to(v[:, None], shape)


def gaussian_mean(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """``image`` (float32) blurred by a wide Gaussian of ``sigma_px``, computed on a quarter-size copy (a wide
    mean is as smooth there) and enlarged back."""
    h, w = image.shape
    small = cv2.resize(image, (w // 4, h // 4), interpolation=cv2.INTER_AREA)
    small = cv2.GaussianBlur(small, (0, 0), sigma_px / 4)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)


def correlation_length(residual: np.ndarray, valid: np.ndarray, step: int = 1) -> float:
    """The horizontal lag (px, interpolated) at which the autocorrelation of a residual (over the ``valid``
    pixels, its mean taken out) first falls to ½; ``MAX_CORRELATION_LAG_PX`` lags at most. With ``step`` > 1
    the residual is first averaged over ``step``² blocks wholly valid (slow variation, lags of ``step`` px)."""
    residual = np.where(valid, residual, 0.0).astype(np.float32)
    if step > 1:
        h, w = (n // step * step for n in residual.shape)
        shape = (h // step, step, w // step, step)
        valid = valid[:h, :w].reshape(shape).all(axis=(1, 3))
        residual = residual[:h, :w].reshape(shape).mean(axis=(1, 3))
    residual = np.where(valid, residual - residual[valid].mean(), 0.0)
    previous = 1.0
    for lag in range(1, MAX_CORRELATION_LAG_PX + 1):
        both = valid[:, :-lag] & valid[:, lag:]
        a, b = residual[:, :-lag][both], residual[:, lag:][both]
        corr = float(np.mean(a * b) / np.sqrt(np.mean(a * a) * np.mean(b * b)))
        if corr <= 0.5:
            return step * (lag - 1 + (previous - 0.5) / (previous - corr))
        previous = corr
    return float(step * MAX_CORRELATION_LAG_PX)


def sample_points(image: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bilinear samples of an image (float32, H×W or H×W×C) at points (N×2 px, x right, y down)."""
    points = np.asarray(points, np.float32).reshape(-1, 2)
    n = len(points)
    columns = min(max(n, 1), SAMPLE_COLUMNS)
    grid = np.zeros((-(-n // columns) * columns, 2), np.float32)
    grid[:n] = points
    grid = grid.reshape(-1, columns, 2)
    values = cv2.remap(image, grid[..., 0], grid[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return values.reshape(-1, 1 if image.ndim == 2 else image.shape[2])[:n]


# ---------------------------------------------------------------------------------------------- the board


@dataclass(frozen=True)
class LineProfile:
    """The grid lines across their middles: darkest BGR (levels), width (mm: the dip's area over its depth) and
    how many segments were measured."""

    bgr: tuple[float, float, float]
    width_mm: float
    segments: int


def _segment_corners(layout) -> np.ndarray:
    """World corners (n×4×2, mm) of the stretch measured across every grid-line segment inside the board's
    extent: (across −, along −), (across +, along −), (across −, along +), (across +, along +)."""
    pitch, half, length = layout.grid_pitch, LINE_WINDOW_MM, SEGMENT_HALF_MM
    (x0, x1), (y0, y1) = layout.extent_x, layout.extent_y

    def positions(start, low, high, offset):
        values = start + (np.arange(math.floor((low - start) / pitch) - 1, math.ceil((high - start) / pitch) + 1)
                          + offset) * pitch
        return values[(values - half >= low) & (values + half <= high)]

    corners = []
    for line in positions(layout.grid_x[0], x0, x1, 0.0):
        for middle in positions(layout.grid_y[0], y0, y1, 0.5):
            corners.append([[line + a, middle + b] for b in (-length, length) for a in (-half, half)])
    for line in positions(layout.grid_y[0], y0, y1, 0.0):
        for middle in positions(layout.grid_x[0], x0, x1, 0.5):
            corners.append([[middle + b, line + a] for b in (-length, length) for a in (-half, half)])
    return np.array(corners, np.float64).reshape(-1, 4, 2)


def line_profile(view: BoardView) -> LineProfile:
    """Profiles across the middle stretch of every grid-line segment wholly on the bare board (bilinear samples
    every ``LINE_BIN_MM`` across and 1 mm along, averaged along), median over the segments. A stretch is small
    enough to map into the image by the projection of its corners, interpolated."""
    corners = _segment_corners(view.layout)
    if len(corners) == 0:
        return LineProfile((float("nan"),) * 3, float("nan"), 0)
    across = np.arange(-LINE_WINDOW_MM, LINE_WINDOW_MM + 1e-9, LINE_BIN_MM)
    along = np.arange(-SEGMENT_HALF_MM, SEGMENT_HALF_MM + 1e-9, 1.0)
    s = (across + LINE_WINDOW_MM) / (2 * LINE_WINDOW_MM)
    t = (along + SEGMENT_HALF_MM) / (2 * SEGMENT_HALF_MM)
    S, T = np.meshgrid(s, t)
    weights = np.stack([(1 - S) * (1 - T), S * (1 - T), (1 - S) * T, S * T], axis=-1).reshape(-1, 4)
    ends = view.calibration.world_to_pixel(np.column_stack([corners.reshape(-1, 2), np.zeros(corners.size // 2)]))
    pixels = np.matmul(weights, ends.reshape(-1, 4, 2)).reshape(-1, 2)
    h, w = view.bare.shape
    nearest = np.round(pixels).astype(int)
    inside = (nearest[:, 0] >= 0) & (nearest[:, 0] < w) & (nearest[:, 1] >= 0) & (nearest[:, 1] < h)
    bare = np.zeros(len(pixels), bool)
    bare[inside] = view.bare[nearest[inside, 1], nearest[inside, 0]]
    n, bins = len(corners), len(across)
    whole = bare.reshape(n, -1).all(axis=1)
    if not whole.any():
        return LineProfile((float("nan"),) * 3, float("nan"), 0)
    chosen = pixels.reshape(n, -1, 2)[whole].reshape(-1, 2)
    samples = sample_points(view.color.astype(np.float32), chosen)
    bgr = samples.reshape(int(whole.sum()), len(along), bins, 3).mean(axis=1)
    level = bgr.mean(axis=-1)
    inner, outer = np.abs(across) < CELL_MARGIN_MM, np.abs(across) >= CELL_MARGIN_MM
    darkest = np.argmin(np.where(inner, level, np.inf), axis=1)
    cell = level[:, outer].mean(axis=1)
    depth = cell - level[np.arange(len(level)), darkest]
    area = np.clip(cell[:, None] - level[:, inner], 0.0, None).sum(axis=1) * LINE_BIN_MM
    ok = depth > MIN_LINE_DEPTH
    if not ok.any():
        return LineProfile((float("nan"),) * 3, float("nan"), 0)
    darkest_bgr = np.median(bgr[np.arange(len(bgr)), darkest][ok], axis=0)
    return LineProfile(tuple(float(c) for c in darkest_bgr), float(np.median(area[ok] / depth[ok])), int(ok.sum()))


@dataclass(frozen=True)
class Lighting:
    """The cells' brightness over the image, I₀·(1 + g_x·u + g_y·v − k·(u² + v²)) with u, v ∈ [−½, ½]:
    ``level`` I₀ (grey levels), ``gradient`` (g_x, g_y: the change across the whole width and height, a share of
    I₀) and ``vignette`` k; ``mottle``: the cells' slow variation the fit leaves (σ of a 5 px mean, a share of
    I₀) and the lag (px) at which its correlation falls to ½; ``cells_median``: the fit's median over the cells
    (a share of I₀)."""

    level: float
    gradient: tuple[float, float]
    vignette: float
    mottle: float
    mottle_correlation_px: float
    cells_median: float

    def relative(self, pixel, shape) -> float:
        """The light at a pixel (u, v px) of an image of ``shape`` (H, W) over its median over the cells: how much
        brighter than the board's average a face there is lit."""
        u, v = pixel[0] / shape[1] - 0.5, pixel[1] / shape[0] - 0.5
        (gx, gy), k = self.gradient, self.vignette
        return (1.0 + gx * u + gy * v - k * (u * u + v * v)) / self.cells_median


def lighting(view: BoardView, step: int = 3) -> Lighting:
    """The light across the board's cells (every ``step``-th pixel and row)."""
    level = view.grey
    box = cv2.blur(level, (MOTTLE_BOX_PX, MOTTLE_BOX_PX))
    u, v = normalised_uv(level.shape)
    inner = view.cells & (view.line_distance > CELL_MARGIN_MM + MOTTLE_BOX_PX // 2)
    pick = np.zeros_like(inner)
    pick[::step, ::step] = True
    rows, cols = np.nonzero(inner & pick)
    us, vs = u[rows, cols], v[rows, cols]
    A = np.column_stack([np.ones_like(us), us, vs, us * us + vs * vs]).astype(np.float64)
    coefficients = np.linalg.lstsq(A, level[rows, cols].astype(np.float64), rcond=None)[0]
    c0, cu, cv_, cr = coefficients
    residual = box - (c0 + cu * u + cv_ * v + cr * (u * u + v * v)).astype(np.float32)
    return Lighting(float(c0), (float(cu / c0), float(cv_ / c0)), float(-cr / c0),
                    robust_sigma(residual[rows, cols]) / float(c0), correlation_length(residual, inner, SLOW_STEP_PX),
                    float(np.median(A @ coefficients) / c0))


def color_noise(view: BoardView) -> float:
    """σ (levels) of single pixels on the cells against their 3×3 mean, as white noise of that σ per channel
    would read (×√(9/8)), over residuals within ±``MAX_NOISE_LEVELS`` (specks and marks left out); the mean
    over B, G and R."""
    inner = view.cells & (view.line_distance > CELL_MARGIN_MM + 1)
    pixels = view.color.astype(np.float32)
    sigmas = []
    for c in range(3):
        residual = (pixels[..., c] - cv2.blur(pixels[..., c], (3, 3)))[inner]
        residual = residual[np.abs(residual) <= MAX_NOISE_LEVELS]
        sigmas.append(float(np.sqrt(np.mean((residual - residual.mean()) ** 2))))
    return float(np.mean(sigmas) * math.sqrt(9.0 / 8.0))


@dataclass(frozen=True)
class Surroundings:
    """The table or frame around the board: median BGR, grain (robust σ of its grey, a share of its median) and
    the lag (px) at which the grain's correlation falls to ½, height (mm against the board surface; NaN without
    depth) and pixels seen."""

    bgr: tuple[float, float, float]
    grain: float
    grain_correlation_px: float
    z_mm: float
    pixels: int


def surroundings(view: BoardView) -> Surroundings:
    """What the bands ``TABLE_BAND_MM`` beside the board's left and right edges show."""
    (x0, x1), (y0, y1) = view.layout.extent_x, view.layout.extent_y
    near, far = TABLE_BAND_MM
    x, y = view.x, view.y
    band = (((x < x0 - near) & (x > x0 - far)) | ((x > x1 + near) & (x < x1 + far))) & (y >= y0) & (y <= y1)
    if not band.any():
        return Surroundings((float("nan"),) * 3, float("nan"), float("nan"), float("nan"), 0)
    level = view.grey
    median = float(np.median(level[band]))
    heights = view.z[band]
    heights = heights[np.isfinite(heights)]
    return Surroundings(tuple(float(c) for c in np.median(view.color[band], axis=0)),
                        robust_sigma(level[band]) / median, correlation_length(level, band, SLOW_STEP_PX),
                        float(np.median(heights)) if heights.size else float("nan"), int(band.sum()))


# ---------------------------------------------------------------------------------------------- depth


@dataclass(frozen=True)
class DepthNoise:
    """The corrected depth on the bare board: its noise (σ mm against a ``DEPTH_MEAN_PX`` Gaussian mean), the
    lag (px) at which that noise's correlation falls to ½, the board's median distance (mm), the share of board
    pixels (away from what stands) without depth, and the calibration's misalignment (deg about the camera's x
    and y) and offset (mm) of the depth."""

    sigma_mm: float
    correlation_px: float
    distance_mm: float
    hole_fraction: float
    tilt_deg: tuple[float, float]
    offset_mm: float


def height_noise(heights: np.ndarray, valid: np.ndarray) -> tuple[float, float]:
    """The noise of heights (mm) over the ``valid`` pixels of a flat surface: its σ (mm) against a
    ``DEPTH_MEAN_PX`` Gaussian mean, where that mean's window lies wholly on valid pixels (so a sloping surface
    reads no slope; residuals beyond ``MAX_DEPTH_RESIDUAL_MM`` left out), and the lag (px) at which it correlates
    ½."""
    heights = np.where(valid, heights, 0.0).astype(np.float32)
    weight = gaussian_mean(valid.astype(np.float32), DEPTH_MEAN_PX)
    mean = gaussian_mean(heights, DEPTH_MEAN_PX) / np.maximum(weight, 1e-6)
    residual = np.where(valid, heights - mean, 0.0).astype(np.float32)
    use = valid & (weight > FULL_WINDOW) & (np.abs(residual) < MAX_DEPTH_RESIDUAL_MM)
    values = residual[use]
    return float(np.sqrt(np.mean((values - values.mean()) ** 2))), correlation_length(residual, use)


def depth_noise(view: BoardView) -> DepthNoise:
    """How the bare board reads in depth once corrected."""
    sigma, correlation = height_noise(view.z, view.bare)
    away = view.board & ~view.standing
    correction = view.calibration.depth
    return DepthNoise(sigma, correlation, float(np.median(view.depth_mm[view.bare])),
                      float(np.mean(view.depth_mm[away] == 0)), correction.misalignment_deg,
                      float(correction.offset_mm))

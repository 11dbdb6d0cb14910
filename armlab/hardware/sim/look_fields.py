"""The fixed fields over the image through which the renderer draws a ``StationLook``: the light, the board's
mottle, the table's grain, the blocks' shading and highlights, the depth's hole bands and registration (per
pixel of the ideal image, H×W float32 unless said; world frame mm, image px).

Each field is drawn once per renderer (or per board), seeded by the look, and shaped so that the statistics the
look was measured with (``armlab.vision.look_statistics``) read the look's values: the light is scaled to a
median of 1 over the board (its extent), the mottle holds nothing a fit of the light would take for light, the table's
colour and grain are the look's over the band beside the board where they were measured.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from armlab.board import DEFAULT_BOARD, MOUNT_X_MM, MOUNT_Y_MM, BoardLayout
from armlab.hardware.sim.station_look import StationLook
from armlab.vision.look_statistics import TABLE_BAND_MM

MOUNT_MARGIN_MM = 25.0
"""How far around the arm's mount the board counts as the arm's (as the looks' statistics leave it out)."""
FIT_STEP_PX = 4
"""Every how many pixels and rows a field's light shape is fitted."""
GRAIN_STEPS = 20
"""Halvings of the bisection that scales the table's grain."""


def smooth_noise(rng: np.random.Generator, shape: tuple[int, int], blur_px: float) -> np.ndarray:
    """Gaussian noise of σ 1 blurred by ``blur_px``; drawn at a coarser scale and enlarged when the blur is wide
    (as smooth, for a fraction of the cost)."""
    factor = max(1, int(blur_px // 2))
    noise = rng.normal(size=(-(-shape[0] // factor), -(-shape[1] // factor))).astype(np.float32)
    if blur_px > 0:
        noise = cv2.GaussianBlur(noise, (0, 0), blur_px / factor)
    if factor > 1:
        noise = cv2.resize(noise, (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)
    return noise / max(float(noise.std()), 1e-9)


@lru_cache(maxsize=4)
def plane_xy(model) -> tuple[np.ndarray, np.ndarray]:
    """World x, y (mm; not to be written) where each ideal pixel's ray of a ``CameraModel`` meets the board
    plane z = 0."""
    T = model.T_world_camera
    rx = (np.arange(model.width) - model.K[0, 2]) / model.K[0, 0]
    ry = (np.arange(model.height) - model.K[1, 2]) / model.K[1, 1]
    R, C = T[:3, :3], T[:3, 3]
    rays = [R[i, 0] * rx[None, :] + R[i, 1] * ry[:, None] + R[i, 2] for i in range(3)]
    reach = -C[2] / rays[2]
    return (C[0] + reach * rays[0]).astype(np.float32), (C[1] + reach * rays[1]).astype(np.float32)


def board_region(model, board: BoardLayout) -> np.ndarray:
    """Pixels (bool) whose rays meet the board plane within the board's extent, off the arm's mount."""
    x, y = plane_xy(model)
    (x0, x1), (y0, y1) = board.extent_x, board.extent_y
    mount = (np.abs(x - np.mean(MOUNT_X_MM)) <= np.ptp(MOUNT_X_MM) / 2 + MOUNT_MARGIN_MM) \
        & (y <= MOUNT_Y_MM[1] + MOUNT_MARGIN_MM)
    inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    return inside & ~mount


def table_band(model, board: BoardLayout) -> np.ndarray:
    """Pixels (bool) beside the board's extent where the looks measured the table (``TABLE_BAND_MM``)."""
    x, y = plane_xy(model)
    (x0, x1), (y0, y1) = board.extent_x, board.extent_y
    near, far = TABLE_BAND_MM
    beside = np.maximum(x0 - x, x - x1)
    return (beside > near) & (beside < far) & (y >= y0) & (y <= y1)


def _uv(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """u (1×W) and v (H×1) ∈ [−½, ½) across the image's width and height."""
    H, W = shape
    return (np.arange(W, dtype=np.float32) / W - 0.5)[None, :], (np.arange(H, dtype=np.float32) / H - 0.5)[:, None]


def light_field(model, look: StationLook) -> np.ndarray:
    """The gain (H×W×3) of a look's light: 1 + g_x·u + g_y·v − k·(u² + v²), scaled to a median of 1 over the
    lab board (where the look's colours were measured)."""
    u, v = _uv((model.height, model.width))
    gx, gy = look.light_gradient
    field = 1.0 + gx * u + gy * v - look.vignette * (u * u + v * v)
    field /= np.median(field[board_region(model, DEFAULT_BOARD)])
    return np.repeat(field[..., None], 3, axis=2).astype(np.float32)


def without_light(noise: np.ndarray, where: np.ndarray) -> np.ndarray:
    """``noise`` less its least-squares fit of 1, u, v and u² + v² over the pixels ``where`` holds (the shape of
    the light), scaled to σ 1 there."""
    u, v = _uv(noise.shape)
    rows, cols = (i * FIT_STEP_PX for i in np.nonzero(where[::FIT_STEP_PX, ::FIT_STEP_PX]))
    us, vs = u[0, cols], v[rows, 0]
    A = np.column_stack([np.ones_like(us), us, vs, us * us + vs * vs])
    c = np.linalg.lstsq(A, noise[rows, cols], rcond=None)[0]
    residual = noise - (c[0] + c[1] * u + c[2] * v + c[3] * (u * u + v * v))
    return residual / max(float(residual[where].std()), 1e-9)


def _relative_spread(values: np.ndarray) -> float:
    """Robust σ (1.4826 × the median absolute deviation) of positive values over their median."""
    middle = float(np.median(values))
    return 1.4826 * float(np.median(np.abs(values - middle))) / middle


def table_grain(look: StationLook, model, board: BoardLayout, light: np.ndarray) -> np.ndarray | None:
    """The gain of the table's grain (None: none), scaled so that under the ``light`` (H×W×3 gain) the table
    beside the board varies as much as the look says (the light's own variation there counts toward it)."""
    if look.table_grain <= 0:
        return None
    grain = smooth_noise(np.random.default_rng([look.seed, 2]), (model.height, model.width), look.table_grain_px)
    band = table_band(model, board)
    beside, lit = grain[band], light[..., 0][band]
    grain -= np.float32(np.median(beside))
    beside = beside - np.median(beside)

    def spread(scale):
        return _relative_spread(lit * np.maximum(1.0 + scale * beside, 0.0))

    if spread(0.0) >= look.table_grain:
        return None
    low, high = 0.0, 4.0 * look.table_grain / max(1.4826 * float(np.median(np.abs(beside))), 1e-6)
    for _ in range(GRAIN_STEPS):
        middle = (low + high) / 2
        low, high = (middle, high) if spread(middle) < look.table_grain else (low, middle)
    return 1.0 + np.float32((low + high) / 2) * grain


def table_bgr(look: StationLook, model, board: BoardLayout, light: np.ndarray, grain: np.ndarray | None
              ) -> tuple[int, int, int]:
    """The table's colour before its ``grain`` and the ``light`` (H×W×3 gain): the look's (the median the
    camera saw beside the board) over the median of grain × light there, where the look gives them."""
    bgr = np.asarray(look.table_bgr, float)
    if look.light_gradient is not None or grain is not None:
        band = table_band(model, board)
        gain = light[..., 0][band] if look.light_gradient is not None else np.ones(int(band.sum()), np.float32)
        bgr = bgr / float(np.median(gain * (1.0 if grain is None else grain[band])))
    return tuple(int(round(c)) for c in np.clip(bgr, 0, 255))


def surface_gain(look: StationLook, model, board: BoardLayout, on_board: np.ndarray, on_table: np.ndarray,
                 grain: np.ndarray | None) -> np.ndarray | None:
    """The gain of a board layer's slow variation (None: none): the board's mottle where ``on_board``, with
    nothing a fit of the light over the board would take for light; the table's ``grain`` where ``on_table``."""
    if look.board_mottle <= 0 and grain is None:
        return None
    gain = np.ones(on_board.shape, np.float32)
    if look.board_mottle > 0:
        mottle = smooth_noise(np.random.default_rng([look.seed, 3]), on_board.shape, look.board_mottle_px)
        mottle = without_light(mottle, on_board & board_region(model, board))
        np.copyto(gain, 1.0 + np.float32(look.board_mottle) * mottle, where=on_board)
    if grain is not None:
        np.copyto(gain, grain, where=on_table)
    return gain


def face_texture(look: StationLook, model) -> np.ndarray | None:
    """The gain of the blocks' faces (None: none): 1 + texture·N + highlight·max(M − 1, 0) for standard normal
    fields N, M blurred by the look's ``face_texture_px``."""
    if look.face_texture <= 0 and look.face_highlight <= 0:
        return None
    rng, shape = np.random.default_rng([look.seed, 1]), (model.height, model.width)
    shading = smooth_noise(rng, shape, look.face_texture_px)
    highlights = np.maximum(smooth_noise(rng, shape, look.face_texture_px) - 1.0, 0.0)
    return 1.0 + np.float32(look.face_texture) * shading + np.float32(look.face_highlight) * highlights


def edge_keep(look: StationLook, model) -> np.ndarray | None:
    """The pixels (bool) of a depth jump's two-pixel band that become holes, when the look's band is narrower
    than both (None: all of it, or none)."""
    keep = look.edge_hole_px / 2.0
    if not 0.0 < keep < 1.0:
        return None
    return np.random.default_rng([look.seed, 4]).random((model.height, model.width)) < keep


def registration_maps(model, share: float) -> tuple[np.ndarray, np.ndarray]:
    """``cv2.remap`` maps (nearest) that draw an image toward the principal point c by ``share`` of each pixel's
    distance from it: the output at p shows the input at c + (p − c) / (1 − share)."""
    cx, cy = model.K[0, 2], model.K[1, 2]
    xs = ((np.arange(model.width) - cx) / (1.0 - share) + cx).astype(np.float32)
    ys = ((np.arange(model.height) - cy) / (1.0 - share) + cy).astype(np.float32)
    return cv2.convertMaps(*np.meshgrid(xs, ys), cv2.CV_16SC2, nninterpolation=True)


def shade(color: np.ndarray, gain: np.ndarray, where: np.ndarray) -> None:
    """Multiply the BGR pixels of ``color`` (uint8, in place) by ``gain`` where ``where`` holds."""
    pixels = color[where].astype(np.float32) * gain[where][:, None]
    color[where] = np.clip(pixels + 0.5, 0, 255).astype(np.uint8)

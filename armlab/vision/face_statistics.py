"""How blocks' top faces look to a station's camera: statistics measured the same way on real frames (faces from
hand labels) and on simulated ones (faces from the renderer's truth); colour in 8-bit BGR levels, image in px.

A face's colour is measured on a disc inside it, raw, white-balanced by the frame's board (``color_balance``:
the detector's colour space) and balanced locally (against the board's cells and the light where it stands);
with its spread (shading, grain), highlights and the brightness of the block's side. Along the edges of blocks
standing alone the depth is compared with the colour: its registration toward the principal point, its edge
ramp and the holes along it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.vision.color_balance import BOARD_GREY, Balance
from armlab.vision.look_statistics import BoardView, Lighting, correlation_length, grey, robust_sigma, sample_points

FACE_DISC_SHARE = 0.35
"""Radius of a top face's measured disc, as a share of its edge (well inside a face placed within a few px)."""
FACE_FLAT_MM = 5.0
"""Disc pixels farther than this from the face's median height (mm) are not on it."""
MIN_FACE_PIXELS = 10
HIGHLIGHT_PERCENTILE = 98.0
SIDE_HEIGHTS = (0.15, 0.5)
"""Heights (share of the block's) at which its side facing the camera is sampled."""
MIN_SIDE_RADIUS_PX = 250.0
"""Faces this far from the principal point (px) show their sides well enough to sample."""
MIN_SIDE_SAMPLES = 10
SIDE_HUE_TOLERANCE = 12.0
"""How far (OpenCV hue, 0–179) a sampled side pixel's hue may be from its top's and still be the block."""
SCAN_STEP_PX = 0.25
SCAN_REACH = 1.3
"""How far a scan runs from a face's centre, in face edges."""
SCAN_OFFSETS = (-0.2, 0.0, 0.2)
"""Parallel scans across a face, offset by these shares of its edge."""
MIN_REGISTRATION_RADIUS_PX = 150.0
"""The edges a registration is fitted to must lie this far apart (px, from the principal point) to show it."""
MIN_REGISTRATION_EDGES = 8
MIN_SCAN_COSINE = 0.5
"""A scan crossing an edge more obliquely than this (cosine with its normal) does not measure it."""
HOLE_WINDOW = 1.2
"""Half-size of the window around a face (in face edges) whose holes are counted as its edge's."""

@dataclass(frozen=True)
class TopFace:
    """A block's visible top face: its centre pixel (u, v px), colour (the station's name), edge (mm), and
    whether the block stands alone on the board (on nothing, touching nothing): then its outer edge shows how
    the depth meets the colour."""

    u: float
    v: float
    color: str
    edge_mm: float
    alone: bool


def labelled_faces(truth) -> list[TopFace]:
    """The visible top faces of a frame's labelled six-colour cubes (``truth.Truth``): of the pieces that share
    a pixel (a stack), the highest."""
    pieces = truth.pieces
    faces = []
    for p in pieces:
        if not p.scored_cube or p.size not in CUBE_EDGE_MM:
            continue
        sharing = [q for q in pieces if q is not p and abs(q.u - p.u) < 6 and abs(q.v - p.v) < 6]
        if any(q.stack_level > p.stack_level for q in sharing):
            continue
        alone = p.stack_level == 0 and not p.touching and not sharing
        faces.append(TopFace(p.u, p.v, p.station_color, CUBE_EDGE_MM[p.size], alone))
    return faces


@dataclass(frozen=True)
class BoardSurface:
    """What a face's colour is measured against: the cells' median BGR and the light over the board."""

    cell_bgr: tuple[float, float, float]
    light: Lighting


@dataclass(frozen=True)
class FaceLook:
    """One top face as the camera saw it: colour (station name), edge (mm), distance from the principal point
    (px), median BGR raw, white-balanced (the detector's colour space) and balanced locally (raw over the
    cells' median colour and over the board's light where it stands, × ``BOARD_GREY``: its paint against a
    board of that grey beside it), brightness spread (robust σ of its balanced grey's 3×3 mean, a share of its
    median: shading and grain, little of the pixels' noise), highlight (its 98th percentile over its median),
    and where measured (else None): its side's brightness over its top's, its edges' shifts
    (``_edge_measures``: distance from the principal point px, depth edge beyond colour edge px), the depth's
    edge ramp (px, 90 % → 10 % of the top's height) and the width of the band of holes along its edge (px)."""

    color: str
    edge_mm: float
    radius_px: float
    raw_bgr: tuple[float, float, float]
    balanced_bgr: tuple[float, float, float]
    local_bgr: tuple[float, float, float]
    spread: float
    highlight: float
    side_ratio: float | None
    edge_shifts: tuple[tuple[float, float], ...]
    edge_ramp_px: float | None
    edge_holes_px: float | None


@dataclass(frozen=True, eq=False)
class _FaceImages:
    """Per-frame images the face measurements read: balanced BGR (uint8), its chromaticity, HSV and 3×3 mean grey
    (float32), and the corrected height with holes at −1000 mm and its gradient (H×W×2 mm/px; float32)."""

    balanced: np.ndarray
    chromaticity: np.ndarray
    hsv: np.ndarray
    smooth_grey: np.ndarray
    heights: np.ndarray
    height_gradient: np.ndarray


def _face_images(view: BoardView, balance: Balance) -> _FaceImages:
    balanced = balance.apply(view.color)
    as_float = balanced.astype(np.float32)
    chromaticity = as_float / np.maximum(as_float.sum(axis=2, keepdims=True), 1.0)
    hsv = cv2.cvtColor(balanced, cv2.COLOR_BGR2HSV).astype(np.float32)
    heights = np.nan_to_num(view.z, nan=-1000.0).astype(np.float32)
    gradient = cv2.merge([cv2.Sobel(heights, cv2.CV_32F, 1, 0, ksize=3, scale=0.125),
                          cv2.Sobel(heights, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)])
    return _FaceImages(balanced, chromaticity, hsv, cv2.blur(grey(balanced), (3, 3)), heights, gradient)


def _edge_crossing(images: _FaceImages, start: np.ndarray, direction: np.ndarray, edge_px: float, top_mm: float,
                   face_chroma: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Along a scan from ``start`` in ``direction``: where the colour leaves the face (halfway from its
    chromaticity to grey's; px), the edge's outward unit normal (the depth's downhill there) and how far (px,
    along that normal) the depth's edge (half the top's height) lies beyond the colour's, and the depth's ramp
    (90 % → 10 % of the top's height, px along the normal); None when a crossing is not seen."""
    steps = np.arange(0.0, SCAN_REACH * edge_px, SCAN_STEP_PX)
    points = start + steps[:, None] * direction
    chroma = sample_points(images.chromaticity, points)
    heights = sample_points(images.heights, points).ravel()
    neutral = np.full(3, 1.0 / 3.0)
    axis = face_chroma - neutral
    share = (chroma - neutral) @ axis / float(axis @ axis)
    seen = heights > -100.0

    def first(condition):
        hit = np.flatnonzero(condition)
        return float(steps[hit[0]]) if hit.size else None

    colour = first(share < 0.5)
    half, high, low = first(seen & (heights < 0.5 * top_mm)), first(seen & (heights < 0.9 * top_mm)), \
        first(seen & (heights < 0.1 * top_mm))
    if colour is None or half is None or high is None or low is None:
        return None
    slope = -sample_points(images.height_gradient, start + half * direction).ravel()
    if not np.all(np.isfinite(slope)) or np.linalg.norm(slope) < 1e-6:
        return None
    normal = slope / np.linalg.norm(slope)
    along = float(direction @ normal)
    if along < MIN_SCAN_COSINE:
        return None
    return start + colour * direction, normal, (half - colour) * along, (low - high) * along


def _side_ratio(view: BoardView, images: _FaceImages, face: TopFace, centre_world: np.ndarray, top_mm: float,
                top_level: float, top_hsv: np.ndarray) -> float | None:
    """The brightness of the block's side facing the camera over its top's: pixels where points just inside that
    side (heights ``SIDE_HEIGHTS`` of the block's) project, those of the top's hue."""
    camera = view.calibration.T_world_camera[:3, 3]
    toward = camera[:2] - centre_world[:2]
    toward /= np.linalg.norm(toward)
    across = np.array([-toward[1], toward[0]])
    heights = np.linspace(*SIDE_HEIGHTS, 6) * top_mm
    offsets = np.linspace(-0.3, 0.3, 7) * face.edge_mm
    reach = 0.95 * face.edge_mm / 2
    points = np.array([[*(centre_world[:2] + reach * toward + t * across), h] for h in heights for t in offsets])
    pixels = np.round(view.calibration.world_to_pixel(points)).astype(int)
    h, w = view.z.shape
    inside = (pixels[:, 0] >= 0) & (pixels[:, 0] < w) & (pixels[:, 1] >= 0) & (pixels[:, 1] < h)
    hsv = images.hsv[pixels[inside, 1], pixels[inside, 0]]
    hue_gap = np.abs((hsv[:, 0] - top_hsv[0] + 90.0) % 180.0 - 90.0)
    same = (hue_gap < SIDE_HUE_TOLERANCE) & (hsv[:, 1] > 0.5 * top_hsv[1])
    if same.sum() < MIN_SIDE_SAMPLES:
        return None
    side = grey(images.balanced[pixels[inside, 1], pixels[inside, 0]][same])
    return float(np.median(side) / top_level)


def _edge_measures(view: BoardView, images: _FaceImages, face: TopFace, edge_px: float, top_mm: float,
                   face_chroma: np.ndarray) -> tuple[tuple[tuple[float, float], ...], float | None, float]:
    """(edge shifts, edge ramp px, hole band px) of a block standing alone.

    Scans run from the face's centre away from the nadir (the image of the point under the camera, where every
    vertical edge points: no side of the block shows beyond that edge) and across that, from the centre and
    further out. Each edge crossed gives (its distance from the principal point along its outward normal, px;
    how far the depth's edge lies beyond the colour's along it, px): registered toward the principal point by a
    share s, and eroded alike all round by blur (b), the depth's edge lies b − s × that distance beyond.
    """
    calibration = view.calibration
    centre = np.array([face.u, face.v])
    camera = calibration.T_world_camera[:3, 3]
    nadir = calibration.world_to_pixel([[camera[0], camera[1], 0.0]])[0]
    principal = calibration.K[:2, 2]
    away = centre - nadir
    away /= max(float(np.linalg.norm(away)), 1e-6)
    across = np.array([-away[1], away[0]])

    def crossed(scans):
        found = (_edge_crossing(images, start, d, edge_px, top_mm, face_chroma) for start, d in scans)
        return [c for c in found if c is not None]

    outward = crossed([(centre + t * edge_px * across, away) for t in SCAN_OFFSETS])
    sideways = crossed([(centre + t * edge_px * away, d) for t in SCAN_OFFSETS if t >= 0 for d in (across, -across)])
    shifts = tuple((float((point - principal) @ normal), float(shift))
                   for point, normal, shift, _ in outward + sideways)
    ramp = float(np.median([r for *_, r in outward])) if outward else None
    reach = int(HOLE_WINDOW * edge_px)
    u, v = int(round(face.u)), int(round(face.v))
    window = view.depth_mm[max(v - reach, 0) : v + reach + 1, max(u - reach, 0) : u + reach + 1]
    holes = float(np.count_nonzero(window == 0)) / (4.0 * edge_px)
    return shifts, ramp, holes


def registration_share(shifts) -> float | None:
    """The share s of the distance from the principal point by which the depth is registered toward it, fitted
    (least squares, then again without residuals beyond 3 robust σ) to edge shifts (distance d px, shift px)
    as shift = b − s·d; None with fewer than ``MIN_REGISTRATION_EDGES`` edges."""
    samples = np.asarray(shifts, np.float64).reshape(-1, 2)
    if len(samples) < MIN_REGISTRATION_EDGES or np.ptp(samples[:, 0]) < MIN_REGISTRATION_RADIUS_PX:
        return None
    A = np.column_stack([np.ones(len(samples)), -samples[:, 0]])
    keep = np.ones(len(samples), bool)
    for _ in range(2):
        coefficients = np.linalg.lstsq(A[keep], samples[keep, 1], rcond=None)[0]
        residual = samples[:, 1] - A @ coefficients
        keep = np.abs(residual) <= 3.0 * max(robust_sigma(residual[keep]), 0.25)
    return float(coefficients[1])


@dataclass(frozen=True, eq=False)
class _FacePixels:
    """A top face located: its edge (px), the depth at its centre and its top's height (mm), and the rows and
    columns of its measured disc (the pixels within ``FACE_FLAT_MM`` of its top)."""

    edge_px: float
    depth_mm: float
    top_mm: float
    rows: np.ndarray
    cols: np.ndarray


def _face_pixels(view: BoardView, face: TopFace) -> _FacePixels | None:
    """Where a top face lies in the image; None when its centre lies outside it, has no depth or too little of
    its disc reads flat."""
    u, v = int(round(face.u)), int(round(face.v))
    h, w = view.z.shape
    if not (0 <= u < w and 0 <= v < h):
        return None
    centre = view.depth_mm[max(v - 3, 0) : v + 4, max(u - 3, 0) : u + 4]
    centre = centre[centre > 0]
    if centre.size == 0:
        return None
    depth = float(np.median(centre))
    edge_px = view.calibration.K[0, 0] * face.edge_mm / depth
    r = FACE_DISC_SHARE * edge_px
    ys, xs = np.mgrid[-int(r) : int(r) + 1, -int(r) : int(r) + 1]
    disc = xs * xs + ys * ys <= r * r
    rows, cols = v + ys[disc], u + xs[disc]
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    rows, cols = rows[inside], cols[inside]
    heights = view.z[rows, cols]
    top = float(np.nanmedian(heights))
    on = np.abs(heights - top) < FACE_FLAT_MM
    if on.sum() < MIN_FACE_PIXELS:
        return None
    return _FacePixels(edge_px, depth, top, rows[on], cols[on])


def face_look(view: BoardView, images: _FaceImages, board: BoardSurface, face: TopFace, where: _FacePixels
              ) -> FaceLook:
    """How one top face (located at ``where``) looks."""
    rows, cols = where.rows, where.cols
    balanced = images.balanced[rows, cols]
    level = grey(balanced)
    median_level = float(np.median(level))
    balanced_bgr = np.median(balanced, axis=0)
    K = view.calibration.K
    radius = float(np.hypot(face.u - K[0, 2], face.v - K[1, 2]))
    side = None
    if radius >= MIN_SIDE_RADIUS_PX and where.top_mm < 1.2 * face.edge_mm:
        centre_world = view.calibration.pixel_to_world([[face.u, face.v]], [where.depth_mm])[0]
        side = _side_ratio(view, images, face, centre_world, where.top_mm, median_level,
                           np.median(images.hsv[rows, cols], axis=0))
    shifts, ramp, holes = (), None, None
    if face.alone:
        chroma = balanced_bgr / max(float(balanced_bgr.sum()), 1.0)
        shifts, ramp, holes = _edge_measures(view, images, face, where.edge_px, where.top_mm, chroma)
    raw_bgr = np.median(view.color[rows, cols], axis=0)
    light = board.light.relative((face.u, face.v), view.z.shape)
    local_bgr = raw_bgr / np.asarray(board.cell_bgr) * BOARD_GREY / light
    return FaceLook(face.color, face.edge_mm, radius, tuple(float(c) for c in raw_bgr),
                    tuple(float(c) for c in balanced_bgr), tuple(float(c) for c in local_bgr),
                    robust_sigma(images.smooth_grey[rows, cols]) / median_level,
                    float(np.percentile(level, HIGHLIGHT_PERCENTILE) / median_level), side, shifts, ramp, holes)


def face_looks(view: BoardView, balance: Balance, board: BoardSurface, faces) -> tuple[list[FaceLook], float | None]:
    """How each of ``faces`` (``TopFace``) looks, the frame white-balanced by ``balance``, against ``board``
    (faces that cannot be located are left out), and the lag (px) at which the brightness variation within the
    faces (balanced grey over each face's median) correlates ½ (None without faces)."""
    images = _face_images(view, balance)
    level = grey(images.balanced)
    variation = np.zeros(level.shape, np.float32)
    measured = np.zeros(level.shape, bool)
    looks = []
    for face in faces:
        where = _face_pixels(view, face)
        if where is None:
            continue
        looks.append(face_look(view, images, board, face, where))
        pixels = level[where.rows, where.cols]
        variation[where.rows, where.cols] = pixels / max(float(np.median(pixels)), 1.0) - 1.0
        measured[where.rows, where.cols] = True
    return looks, correlation_length(variation, measured) if looks else None

"""One station's look for the simulated camera: its board, table, light and blocks and its depth sensor's
artefacts, as measured on real RealSense frames (``resources/sim/station_looks.json``, written by
``tools/measure_station_looks.py`` with ``armlab.vision.look_measurement``).

``StationLook.sample(seed)`` draws a station: each group of parameters (the board's colours, the table, block
faces, depth, depth edges, colour noise) is a random mix of two measured frames' values, so it stays inside what
real stations showed and its parts keep their real pairing (a board's B, G and R together); the light over the
board (gradient, vignette and the mottle the light's fit leaves) is one measured frame's, since a mix of two
could cancel their gradients into a board more even than any station's. Every block's colour is a mix of two
measured faces of its colour, seeded by the look and the block's id. ``StationLook.ideal()`` is the simulator's
clean look.

The measured statistics become renderer parameters as follows: the depth noise's σ and correlation length become
the σ and blur of Gaussian noise that, rounded to whole millimetres on a sloping board, reads them as measured
(``depth_noise_model``), its σ at 1 m that σ over (d / 1 m)² (noise grows with the square of the distance d, the
board's measured); the faces' texture's correlation length likewise becomes the blur that reads it under the
colour noise (``face_texture_blur``); another correlation length L (the lag at which a slow variation correlates
½) becomes a Gaussian blur σ = L / (2√ln 2); a depth edge's 10–90 % ramp r becomes a one-sided Gaussian blur
σ = r / 1.2816 (``RAMP_PER_BLUR``); a calibration's depth offset o becomes a depth bias of −o (the correction adds
what the sensor reads short); the colour noise σ measured becomes the σ of the Gaussian the renderer draws in
whole levels rounded toward zero that reads as σ; a face's brightness spread s and highlight p (98th percentile
over median) become a shading σ of s and the highlight gain h for which 1 + s·N + h·max(M − 1, 0) has that p
(``face_highlight``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from armlab.errors import BadFileError
from armlab.vision.face_statistics import HIGHLIGHT_PERCENTILE
from armlab.vision.look_measurement import LOOKS_FORMAT, LOOKS_PATH, LOOKS_VERSION
from armlab.vision.look_statistics import correlation_length, height_noise

QUANTISATION_VARIANCE_MM2 = 1.0 / 12.0
"""Variance (mm²) that rounding depth to whole millimetres adds: where the depth noise's σ is first guessed."""
NOISE_MODEL_ROUNDS = 2
CORRELATION_PER_BLUR = 2.0 * math.sqrt(math.log(2.0))
"""Gaussian-blurred white noise of blur σ correlates ½ at a lag of this × σ."""
RAMP_PER_BLUR = 1.2816
"""A depth step blurred as ``Renderer`` blurs it, by a Gaussian of σ onto the far side only (the near surface
keeps its depth up to its edge: a stereo camera's foreground fattening), rises from 10 % to 90 % over this × σ."""
PATCH_PX = 512
PATCH_BORDER_PX = 45
PATCH_SLOPE_MM_PER_PX = 0.1
"""The patch on which a depth noise's blur is solved: its size, the border left out (3 × the mean's σ) and its
slope (real boards slope 0.02–0.2 mm per pixel in depth, by the camera's tilt)."""
MIN_NOISE_BLUR_PX, MAX_NOISE_BLUR_PX = 0.3, 8.0
UNIT_SAMPLES = np.random.default_rng(0).normal(size=(2, 20000))
"""Fixed standard normal samples (N, M) on which a face's highlight gain is solved."""


@dataclass(frozen=True)
class BlockColor:
    """One block colour as real top faces showed it: each face's colour (B, G, R) as a share of the board's
    cells' colour channel by channel where it stood (its locally balanced colour over the balanced board's
    grey)."""

    faces: tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class StationLook:
    """How one station looks to its camera (8-bit BGR levels, mm, px; shares are fractions).

    Board: ``board_bgr`` (its cells as the camera sees them, median), ``line_bgr`` (the grid lines' darkest) and
    ``line_width_mm`` (each None: ``sim_board.BoardLook``'s), ``board_mottle`` (σ of the cells' slow brightness
    variation, a share) blurred by ``board_mottle_px`` (σ, px). Table: ``table_bgr`` (median beside the board),
    ``table_grain`` blurred by ``table_grain_px`` (likewise), ``table_z_mm`` (its top against the board's,
    < 0). Light: the field 1 + g_x·u + g_y·v − k·(u² + v²) over u, v ∈ [−½, ½] across the image, with
    ``light_gradient`` (g_x, g_y) and ``vignette`` k (None: the renderer's seeded lighting variation), and
    ``color_noise`` (σ per pixel and channel drawn, levels). Blocks: ``block_colors`` (name, ``BlockColor``;
    empty: the simulator's reference albedos, Lambert-shaded), ``side_shade`` (a side's brightness over its
    top's), a face's brightness 1 + ``face_texture``·N + ``face_highlight``·max(M − 1, 0) for standard normal
    fields N and M blurred by ``face_texture_px`` (σ, px). Depth: ``depth_noise_at_1m_mm`` (σ at 1 m, growing
    with the square of the distance) blurred by ``depth_noise_px`` (σ, px; 0: independent pixels),
    ``dropout_fraction`` (pixels lost at random), ``edge_hole_px`` (0–2: the width of the band of holes along a
    depth jump of more than ``render.DEPTH_EDGE_MM``; 2 is a hole on each side), ``depth_edge_blur_px`` (σ of
    the depth image's blur onto the far side of its edges, px), ``depth_tilt_deg`` (ω_x, ω_y as ``Renderer``
    takes them), ``depth_bias_mm`` (reported − true depth) and ``registration_share`` (the depth image drawn
    toward the principal point by this share of each pixel's distance from it). ``seed`` seeds the look's own
    patterns and its blocks' colours.
    """

    seed: int
    board_bgr: tuple[float, float, float] | None
    line_bgr: tuple[float, float, float] | None
    line_width_mm: float | None
    board_mottle: float
    board_mottle_px: float
    table_bgr: tuple[float, float, float]
    table_grain: float
    table_grain_px: float
    table_z_mm: float
    light_gradient: tuple[float, float] | None
    vignette: float
    color_noise: float
    block_colors: tuple[tuple[str, BlockColor], ...]
    side_shade: float
    face_texture: float
    face_highlight: float
    face_texture_px: float
    depth_noise_at_1m_mm: float
    depth_noise_px: float
    dropout_fraction: float
    edge_hole_px: float
    depth_edge_blur_px: float
    depth_tilt_deg: tuple[float, float]
    depth_bias_mm: float
    registration_share: float

    def __post_init__(self):
        if not self.table_z_mm < 0:
            raise ValueError(f"the table must lie below the board (table_z_mm {self.table_z_mm} is not < 0)")
        if self.block_colors and self.board_bgr is None:
            raise ValueError("block colours are shares of the board's colour: give board_bgr with them")
        if not 0.0 <= self.edge_hole_px <= 2.0:
            raise ValueError(f"edge_hole_px {self.edge_hole_px} is not within 0–2 (a hole on each side of a jump)")
        if not 0.0 <= self.registration_share < 0.1:
            raise ValueError(f"registration_share {self.registration_share} is not within 0–0.1")

    @classmethod
    def ideal(cls) -> StationLook:
        """The simulator's own look: its own board look, today's table, seeded lighting variation, reference block
        albedos, white depth noise, a hole on each side of depth jumps, no blur, tilt, bias or registration."""
        from armlab.hardware.sim import render

        return cls(seed=0, board_bgr=None, line_bgr=None, line_width_mm=None, board_mottle=0.0, board_mottle_px=0.0,
                   table_bgr=tuple(float(c) for c in render.TABLE_BGR), table_grain=0.0, table_grain_px=0.0,
                   table_z_mm=render.TABLE_Z, light_gradient=None, vignette=0.0, color_noise=render.COLOR_NOISE,
                   block_colors=(), side_shade=1.0, face_texture=0.0, face_highlight=0.0, face_texture_px=0.0,
                   depth_noise_at_1m_mm=render.DEPTH_NOISE_AT_1M, depth_noise_px=0.0,
                   dropout_fraction=render.DROPOUT_FRACTION, edge_hole_px=2.0, depth_edge_blur_px=0.0,
                   depth_tilt_deg=(0.0, 0.0), depth_bias_mm=0.0, registration_share=0.0)

    @classmethod
    def sample(cls, seed: int, path: str | Path | None = None) -> StationLook:
        """A station drawn at random (reproducibly for ``seed``) from the measured looks (``path``, default the
        shipped ``resources/sim/station_looks.json``); raises BadFileError naming the file when it is missing or
        not a valid looks document. From the shipped looks, each seed's station is drawn once (it takes a few
        tenths of a second)."""
        if path is None:
            return _shipped_sample(int(seed))
        return _sample(seed, Path(path))

    @classmethod
    def _drawn(cls, document: dict, seed: int) -> StationLook:
        """The station ``sample`` draws for ``seed`` from a looks document (see the module docstring)."""
        rng = np.random.default_rng(seed)
        frames = document["frames"]

        def measured(keys):
            rows = [r for r in frames if all(_get(r, k) is not None for k in keys)]
            if not rows:
                raise ValueError(f"no frame measured all of {keys}")
            return rows

        def mix(*keys):
            """The values of ``group.key`` paths mixed between two frames that measured them all."""
            rows = measured(keys)
            a, b = (rows[i] for i in rng.integers(0, len(rows), size=2))
            weight = float(rng.uniform())
            return [_blend(_get(a, k), _get(b, k), weight) for k in keys]

        def one(*keys):
            """The values of ``group.key`` paths of one frame that measured them all."""
            rows = measured(keys)
            row = rows[int(rng.integers(0, len(rows)))]
            return [_get(row, k) for k in keys]

        cell, line, width = mix("board.cell_bgr", "board.line_bgr", "board.line_width_mm")
        gradient, vignette, mottle, mottle_px = one("lighting.gradient", "lighting.vignette", "board.mottle",
                                                    "board.mottle_correlation_px")
        table, grain, grain_px, table_z = mix("table.bgr", "table.grain", "table.grain_correlation_px", "table.z_mm")
        (noise,) = mix("lighting.color_noise")
        side, texture, highlight, texture_correlation = mix("faces.side_ratio", "faces.spread", "faces.highlight",
                                                            "faces.texture_correlation_px")
        depth_sigma, correlation, distance, dropouts, tilt, offset = mix(
            "depth.noise_mm", "depth.noise_correlation_px", "depth.board_distance_mm", "depth.hole_fraction",
            "depth.tilt_deg", "depth.offset_mm")
        noise_sigma, noise_blur = depth_noise_model(depth_sigma, correlation)
        registration, ramp, edge_holes = mix("depth.registration_share", "depth.edge_ramp_px", "depth.edge_holes_px")
        grey = float(document["balanced_grey"])
        colors = tuple((name, _block_color(document["faces"], name, grey)) for name in sorted(document["block_colors"]))
        level = float(np.mean([np.mean(c["raw_mean"]) for _, c in document["block_colors"].items()]))
        highlights = highlight_gain(texture, highlight)
        return cls(
            seed=int(seed), board_bgr=tuple(cell), line_bgr=tuple(line), line_width_mm=width, board_mottle=mottle,
            board_mottle_px=mottle_px / CORRELATION_PER_BLUR, table_bgr=tuple(table), table_grain=grain,
            table_grain_px=grain_px / CORRELATION_PER_BLUR, table_z_mm=table_z, light_gradient=tuple(gradient),
            vignette=vignette, color_noise=drawn_noise_sigma(noise), block_colors=colors, side_shade=side,
            face_texture=texture, face_highlight=highlights,
            face_texture_px=face_texture_blur(texture_correlation, texture, highlights, noise, level),
            depth_noise_at_1m_mm=noise_sigma / (distance / 1000.0) ** 2,
            depth_noise_px=noise_blur, dropout_fraction=dropouts,
            edge_hole_px=edge_holes,
            depth_edge_blur_px=ramp / RAMP_PER_BLUR, depth_tilt_deg=tuple(tilt), depth_bias_mm=-offset,
            registration_share=registration,
        )

    def block_albedo(self, color: str, object_id: int) -> np.ndarray | None:
        """The top-face BGR (before the light) of block ``object_id`` of ``color`` at this station: a random mix
        of two real faces of that colour (so its hue and saturation stay between real blocks'), the same for the
        block in every frame; None for a colour the look does not hold."""
        names = [name for name, _ in self.block_colors]
        if color not in names:
            return None
        index = names.index(color)
        faces = np.asarray(self.block_colors[index][1].faces)
        rng = np.random.default_rng([self.seed, int(object_id), index])
        a, b = faces[rng.integers(0, len(faces), size=2)]
        weight = float(rng.uniform())
        return ((1.0 - weight) * a + weight * b) * np.asarray(self.board_bgr)

    def face_shade(self, normal_z: np.ndarray) -> np.ndarray:
        """A face's brightness over a top face's, by the z of its world normal: ``side_shade`` for a side, 1 for
        a top, in between for a slope."""
        return self.side_shade + (1.0 - self.side_shade) * np.clip(normal_z, 0.0, 1.0)


@lru_cache(maxsize=32)
def _shipped_sample(seed: int) -> StationLook:
    return _sample(seed, LOOKS_PATH)


def _sample(seed: int, path: Path) -> StationLook:
    document = load_looks(path)
    try:
        return StationLook._drawn(document, seed)
    except (KeyError, TypeError, ValueError, IndexError, ZeroDivisionError) as error:
        raise BadFileError(f"station looks {path} lack what a station is drawn from ({error!r}); measure them "
                           "again with tools/measure_station_looks.py") from error


def _bisect(function, target: float, low: float, high: float, steps: int = 50) -> float:
    """x in [low, high] with function(x) = target, for a function increasing in x (``steps`` halvings)."""
    for _ in range(steps):
        middle = (low + high) / 2
        low, high = (middle, high) if function(middle) < target else (low, middle)
    return (low + high) / 2


def highlight_gain(spread: float, highlight: float) -> float:
    """The gain h for which a face's brightness 1 + spread·N + h·max(M − 1, 0) (N, M standard normal) has its
    ``HIGHLIGHT_PERCENTILE`` at ``highlight`` × its median (0 when the spread alone reaches it)."""
    shading, patches = UNIT_SAMPLES[0] * spread, np.maximum(UNIT_SAMPLES[1] - 1.0, 0.0)

    def ratio(gain):
        brightness = 1.0 + shading + gain * patches
        return float(np.percentile(brightness, HIGHLIGHT_PERCENTILE) / np.median(brightness))

    return _bisect(ratio, highlight, 0.0, 1.0) if ratio(0.0) < highlight else 0.0


def depth_noise_model(sigma_mm: float, correlation_px: float) -> tuple[float, float]:
    """(σ mm, blur σ px) of Gaussian depth noise that reads ``sigma_mm`` and ``correlation_px`` as the looks
    measure them (``look_statistics.height_noise``) once rounded to whole millimetres on a board sloping
    ``PATCH_SLOPE_MM_PER_PX``, on a fixed patch of noise: the blur solved for the correlation, then the σ scaled
    to the σ read, ``NOISE_MODEL_ROUNDS`` times."""
    white = np.random.default_rng(0).normal(size=(PATCH_PX, PATCH_PX)).astype(np.float32)
    plane = np.arange(PATCH_PX, dtype=np.float32)[:, None] * np.float32(PATCH_SLOPE_MM_PER_PX)
    interior = np.zeros(white.shape, bool)
    interior[PATCH_BORDER_PX:-PATCH_BORDER_PX, PATCH_BORDER_PX:-PATCH_BORDER_PX] = True

    def reads(sigma, blur):
        noise = cv2.GaussianBlur(white, (0, 0), blur)
        return height_noise(np.floor(plane + np.float32(sigma / noise.std()) * noise + 0.5), interior)

    sigma = math.sqrt(max(sigma_mm**2 - QUANTISATION_VARIANCE_MM2, 0.01))
    blur = MIN_NOISE_BLUR_PX
    for _ in range(NOISE_MODEL_ROUNDS):
        blur = _bisect(lambda b, sigma=sigma: reads(sigma, b)[1], correlation_px, MIN_NOISE_BLUR_PX,
                       MAX_NOISE_BLUR_PX, steps=10)
        sigma *= sigma_mm / reads(sigma, blur)[0]
    return sigma, blur


def face_texture_blur(correlation_px: float, spread: float, highlight: float, noise: float, level: float) -> float:
    """The blur σ (px) of a face's texture 1 + spread·N + highlight·max(M − 1, 0) that reads ``correlation_px``
    as the looks measure it (``look_statistics.correlation_length`` of the brightness over its median) on a
    patch of grey ``level`` under the colour ``noise`` (σ, levels, per channel; B, G and R averaged)."""
    rng = np.random.default_rng(0)
    white = rng.normal(size=(3, PATCH_PX, PATCH_PX)).astype(np.float32)
    speckle = rng.normal(size=(3, PATCH_PX, PATCH_PX)).mean(axis=0).astype(np.float32) * np.float32(noise)
    everywhere = np.ones((PATCH_PX, PATCH_PX), bool)

    def reads(blur):
        shading, patches = (cv2.GaussianBlur(w, (0, 0), blur) for w in white[:2])
        texture = 1.0 + spread * shading / shading.std() + highlight * np.maximum(patches / patches.std() - 1.0, 0.0)
        brightness = level * texture + speckle
        return correlation_length(brightness / np.median(brightness) - 1.0, everywhere)

    return _bisect(reads, correlation_px, MIN_NOISE_BLUR_PX, MAX_NOISE_BLUR_PX, steps=14)


def truncated_noise_sigma(sigma: float) -> float:
    """The σ of Gaussian noise of ``sigma`` (levels) once rounded toward zero to whole levels, as the renderer
    adds it."""
    if sigma <= 0:
        return 0.0

    def below(x):
        return 0.5 * (1.0 + math.erf(x / (sigma * math.sqrt(2.0))))

    return math.sqrt(2.0 * sum(k * k * (below(k + 1) - below(k)) for k in range(1, int(10 * sigma) + 2)))


def drawn_noise_sigma(measured: float) -> float:
    """The σ (levels) the renderer must draw for its colour noise to read as ``measured`` (inverts
    ``truncated_noise_sigma`` by bisection)."""
    return _bisect(truncated_noise_sigma, measured, 0.0, 2.0 * measured + 2.0)


def _get(row: dict, path: str):
    group, key = path.split(".")
    return row.get(group, {}).get(key)


def _blend(a, b, weight: float):
    """(1 − weight)·a + weight·b, elementwise for lists."""
    if isinstance(a, list):
        return [float((1.0 - weight) * x + weight * y) for x, y in zip(a, b, strict=True)]
    return float((1.0 - weight) * a + weight * b)


def _block_color(faces: list[dict], name: str, grey: float) -> BlockColor:
    shares = [tuple(float(c) / grey for c in f["local_bgr"]) for f in faces if f["color"] == name]
    if not shares:
        raise ValueError(f"no {name} face measured")
    return BlockColor(tuple(shares))


def load_looks(path: str | Path = LOOKS_PATH) -> dict:
    """The measured station looks document; raises BadFileError naming the file when missing or invalid."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
        if not isinstance(document, dict) or document.get("format") != LOOKS_FORMAT \
                or document.get("version") != LOOKS_VERSION:
            raise ValueError(f'expected "format": "{LOOKS_FORMAT}", "version": {LOOKS_VERSION}')
        for key in ("frames", "block_colors", "balanced_grey"):
            if key not in document:
                raise ValueError(f"{key!r} is missing")
        return document
    except FileNotFoundError as error:
        raise BadFileError(f"station looks {path} do not exist; measure them with tools/measure_station_looks.py") \
            from error
    except (OSError, ValueError, TypeError, RecursionError) as error:
        raise BadFileError(f"station looks {path} are not a valid looks file ({error}); measure them again with "
                           "tools/measure_station_looks.py") from error

"""Block colour classes from an editable file: per-colour ranges in HSV or YCrCb and a reference colour.

File format (``resources/colors.json``)::

    {"format": "armlab-colors", "version": 1, "space": "HSV",
     "colors": {"red": {"bgr": [B, G, R],
                        "HSV": [[[lo1, lo2, lo3], [hi1, hi2, hi3]], ...],
                        "YCrCb": [[[lo1, lo2, lo3], [hi1, hi2, hi3]], ...]}, ...}}

Ranges are inclusive, in OpenCV's 8-bit units (HSV: H 0–179, S and V 0–255; YCrCb 0–255 each); ``space``
names the set used to classify. A region's colour is the class whose ranges hold most of its pixels; when no
class holds half of them, the reference colour nearest (CIE Lab, lightness down-weighted) to the region's median
colour decides, with a lower confidence.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from pathlib import Path

import cv2
import numpy as np

from armlab.errors import BadFileError
from armlab.files import write_json_atomic

COLORS_FORMAT = "armlab-colors"
COLORS_VERSION = 1
SPACES = ("HSV", "YCrCb")
COLOR_NAMES = ("red", "orange", "yellow", "green", "blue", "purple")
"""The block colours, in rainbow order."""
DEFAULT_COLORS_PATH = Path(__file__).resolve().parents[2] / "resources" / "colors.json"
CHANNEL_MAX = {"HSV": (179, 255, 255), "YCrCb": (255, 255, 255)}
CONVERSIONS = {"HSV": cv2.COLOR_BGR2HSV, "YCrCb": cv2.COLOR_BGR2YCrCb}
MAJORITY = 0.5
"""Share of a region's pixels a class's ranges must hold to win outright."""
ABOUT = (
    "Block colour classes. 'space' picks the ranges used to classify: 'HSV' (OpenCV 8-bit: H 0-179, S and V "
    "0-255) or 'YCrCb' (0-255 each). Each range is [[lower c1, c2, c3], [upper c1, c2, c3]], inclusive; a colour "
    "may have several ranges (red wraps around H = 0). 'bgr' is the colour's reference appearance (B, G, R 0-255), "
    "used for drawing and, in CIE Lab, to settle pixels no range claims. The HSV hues agree with the lab's real "
    "blocks (teams used red 165-179 and 0-7, orange 2-19, yellow 16-30, green 45-90, blue 95-110, purple 109-165)."
)
"""The explanation every saved colour file carries."""
LIGHTNESS_WEIGHT = 0.3
"""Weight of CIE L against a and b when matching reference colours (shading changes lightness most)."""

Range = tuple[tuple[int, int, int], tuple[int, int, int]]


@dataclass(frozen=True)
class ColorClass:
    """One colour: its name, reference BGR and inclusive ranges per colour space."""

    name: str
    bgr: tuple[int, int, int]
    hsv: tuple[Range, ...]
    ycrcb: tuple[Range, ...]

    def ranges(self, space: str) -> tuple[Range, ...]:
        return self.hsv if space == "HSV" else self.ycrcb


@dataclass(frozen=True)
class ColorTable:
    """The six colour classes and the colour space whose ranges classify."""

    space: str
    classes: tuple[ColorClass, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.classes)

    def get(self, name: str) -> ColorClass:
        return self.classes[self.names.index(name)]

    def with_space(self, space: str) -> ColorTable:
        if space not in SPACES:
            raise ValueError(f"unknown colour space {space!r}; use one of {SPACES}")
        return replace(self, space=space)

    def with_range(self, name: str, index: int, lower, upper) -> ColorTable:
        """A copy with range ``index`` of colour ``name`` in the active space replaced."""
        new_range = _check_range((lower, upper), self.space, f"{name} range {index}")
        cls = self.get(name)
        ranges = list(cls.ranges(self.space))
        ranges[index] = new_range
        field = "hsv" if self.space == "HSV" else "ycrcb"
        changed = replace(cls, **{field: tuple(ranges)})
        return replace(self, classes=tuple(changed if c.name == name else c for c in self.classes))

    def convert(self, bgr: np.ndarray) -> np.ndarray:
        """BGR uint8 pixels (H×W×3 or N×3) in the active colour space, same shape."""
        image = np.ascontiguousarray(bgr, dtype=np.uint8)
        flat = image.reshape(-1, 1, 3) if image.ndim == 2 else image
        return cv2.cvtColor(flat, CONVERSIONS[self.space]).reshape(image.shape)

    def mask(self, converted: np.ndarray, name: str) -> np.ndarray:
        """uint8 mask (255 = in range) of an image already in the active space, for colour ``name``."""
        image = converted.reshape(-1, 1, 3) if converted.ndim == 2 else converted
        out = np.zeros(image.shape[:2], np.uint8)
        for lower, upper in self.get(name).ranges(self.space):
            out |= cv2.inRange(image, np.array(lower, np.uint8), np.array(upper, np.uint8))
        return out.reshape(converted.shape[:-1])

    @cached_property
    def _lookup(self) -> np.ndarray:
        """256³ int8 table: the class index of every 8-bit colour in the active space (−1: none)."""
        table = np.full((256, 256, 256), -1, np.int8)
        for index in range(len(self.classes) - 1, -1, -1):
            for lower, upper in self.classes[index].ranges(self.space):
                table[lower[0] : upper[0] + 1, lower[1] : upper[1] + 1, lower[2] : upper[2] + 1] = index
        return table

    def labels(self, converted: np.ndarray) -> np.ndarray:
        """int8 class index of every pixel of an image already in the active space (−1 where no range holds
        it; where ranges overlap, the class listed first wins)."""
        c = np.asarray(converted)
        return self._lookup[c[..., 0], c[..., 1], c[..., 2]]

    def classify(self, bgr_pixels: np.ndarray, labels: np.ndarray | None = None) -> tuple[str, float]:
        """The colour of a region from its BGR pixels (N×3), and their ``labels`` when already known:
        (name, confidence 0–1)."""
        pixels = np.asarray(bgr_pixels, np.uint8).reshape(-1, 3)
        if len(pixels) == 0:
            return self.classes[0].name, 0.0
        if labels is None:
            labels = self.labels(self.convert(pixels))
        shares = np.bincount(labels.astype(np.int64) + 1, minlength=len(self.classes) + 1)[1:] / len(pixels)
        best = int(np.argmax(shares))
        if shares[best] >= MAJORITY:
            return self.names[best], float(shares[best])
        return self.nearest_reference(np.median(pixels, axis=0)), float(shares[best]) / 2.0

    def nearest_reference(self, bgr) -> str:
        """The class whose reference colour is nearest to ``bgr`` in weighted CIE Lab."""
        lab = _lab(np.array([bgr], float))
        refs = _lab(np.array([c.bgr for c in self.classes], float))
        weights = np.array([LIGHTNESS_WEIGHT, 1.0, 1.0])
        return self.names[int(np.argmin((((refs - lab) * weights) ** 2).sum(axis=1)))]


def _lab(bgr: np.ndarray) -> np.ndarray:
    pixels = np.clip(bgr, 0, 255).astype(np.float32).reshape(-1, 1, 3) / 255.0
    return cv2.cvtColor(pixels, cv2.COLOR_BGR2Lab).reshape(-1, 3)


def _check_range(value, space: str, what: str) -> Range:
    lower, upper = (tuple(int(v) for v in bound) for bound in value)
    if len(lower) != 3 or len(upper) != 3:
        raise ValueError(f"{what}: a range is [[3 lower values], [3 upper values]]")
    for lo, hi, top in zip(lower, upper, CHANNEL_MAX[space], strict=True):
        if not 0 <= lo <= hi <= top:
            raise ValueError(f"{what}: bounds {list(lower)}–{list(upper)} must satisfy 0 ≤ lower ≤ upper ≤ "
                             f"{list(CHANNEL_MAX[space])} in {space}")
    return lower, upper


def _check_bgr(value, what: str) -> tuple[int, int, int]:
    bgr = tuple(int(v) for v in value)
    if len(bgr) != 3 or not all(0 <= v <= 255 for v in bgr):
        raise ValueError(f"{what}: 'bgr' must be three integers 0–255")
    return bgr


def colors_from_dict(doc: dict) -> ColorTable:
    """A ColorTable from its JSON document; raises ValueError, KeyError or TypeError when malformed."""
    if doc.get("format") != COLORS_FORMAT or doc.get("version") != COLORS_VERSION:
        raise ValueError(f'expected "format": "{COLORS_FORMAT}", "version": {COLORS_VERSION}')
    space = doc["space"]
    if space not in SPACES:
        raise ValueError(f"'space' must be one of {SPACES}, not {space!r}")
    entries = doc["colors"]
    if not isinstance(entries, dict) or set(entries) != set(COLOR_NAMES):
        raise ValueError(f"'colors' must hold exactly {', '.join(COLOR_NAMES)}")
    classes = []
    for name in COLOR_NAMES:
        entry = entries[name]
        ranges = {s: tuple(_check_range(r, s, f"{name} {s} range {i}") for i, r in enumerate(entry[s])) for s in SPACES}
        if not ranges[space]:
            raise ValueError(f"{name}: no {space} range")
        classes.append(ColorClass(name, _check_bgr(entry["bgr"], name), ranges["HSV"], ranges["YCrCb"]))
    return ColorTable(space, tuple(classes))


def colors_to_dict(table: ColorTable) -> dict:
    """The JSON document of a ColorTable."""

    def ranges(rs):
        return [[list(lo), list(hi)] for lo, hi in rs]

    return {
        "format": COLORS_FORMAT,
        "version": COLORS_VERSION,
        "space": table.space,
        "about": ABOUT,
        "colors": {c.name: {"bgr": list(c.bgr), "HSV": ranges(c.hsv), "YCrCb": ranges(c.ycrcb)}
                   for c in table.classes},
    }


def load_colors(path: str | Path | None = None) -> ColorTable:
    """The colour table in ``path`` (default: the shipped ``resources/colors.json``).

    Raises BadFileError naming the file when it is missing, not JSON or invalid; nothing is loaded then.
    """
    path = Path(path) if path is not None else DEFAULT_COLORS_PATH
    try:
        return colors_from_dict(json.loads(path.read_text()))
    except FileNotFoundError as error:
        raise BadFileError(f"colour file {path} does not exist; give an existing file or omit it for the "
                           "defaults") from error
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
        raise BadFileError(f"colour file {path} is not a valid colour table ({error}); it was left untouched "
                           "— fix it or save it again from the colour tuner") from error


@lru_cache(maxsize=1)
def default_colors() -> ColorTable:
    """The shipped colour table (read once)."""
    return load_colors(DEFAULT_COLORS_PATH)


def save_colors(path: str | Path, table: ColorTable) -> None:
    """Write a colour table atomically as JSON."""
    write_json_atomic(Path(path), colors_to_dict(table))

"""Block colour classes from an editable file: per-colour ranges in HSV or YCrCb and a reference colour.

File format (``resources/colors.json``)::

    {"format": "armlab-colors", "version": 2, "space": "HSV", "balance": "board",
     "colors": {"red": {"bgr": [B, G, R],
                        "HSV": [[[lo1, lo2, lo3], [hi1, hi2, hi3]], ...],
                        "YCrCb": [[[lo1, lo2, lo3], [hi1, hi2, hi3]], ...]}, ...}}

Ranges are inclusive, in OpenCV's 8-bit units (HSV: H 0–179, S and V 0–255; YCrCb 0–255 each); ``space``
names the set used to classify. With ``"balance": "board"`` the ranges hold pixels white-balanced by the frame's
board (``color_balance``), so one table serves stations under different light; ``"none"`` (every version-1 file)
classifies the camera's pixels as they are. A region's colour is the class whose ranges hold most of its pixels
(at least ``MAJORITY`` of them, or ``PLURALITY`` and twice the next class); otherwise it is ``OTHER``: not one of
the six (a cyan, pink, black or grey piece, the board).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from pathlib import Path

import cv2
import numpy as np

from armlab.errors import BadFileError
from armlab.file_reading import MB, read_json
from armlab.files import write_json_atomic
from armlab.json_values import array, choice, integer, mapping

COLORS_FORMAT = "armlab-colors"
COLORS_VERSION = 2
COLORS_VERSIONS = (1, 2)
BALANCES = ("board", "none")
SPACES = ("HSV", "YCrCb")
COLOR_NAMES = ("red", "orange", "yellow", "green", "blue", "purple")
"""The block colours, in rainbow order."""
OTHER = "other"
"""The colour of a region no class holds: not a block's."""
UNKNOWN = "unknown"
"""The colour of a block that cannot be seen (under others, its sides out of view)."""
MAX_FILE_BYTES = MB
"""Largest colour table read (the shipped one holds 6 kB)."""
OTHER_BGR = (200, 200, 200)
"""How ``OTHER`` and ``UNKNOWN`` are drawn."""
DEFAULT_COLORS_PATH = Path(__file__).resolve().parents[2] / "resources" / "colors.json"
CHANNEL_MAX = {"HSV": (179, 255, 255), "YCrCb": (255, 255, 255)}
CONVERSIONS = {"HSV": cv2.COLOR_BGR2HSV, "YCrCb": cv2.COLOR_BGR2YCrCb}
MAJORITY = 0.5
"""Share of a region's pixels a class's ranges must hold to win outright."""
PLURALITY = 0.3
"""Share a class must hold, with twice any other class's, to win when none holds a majority."""
SHADE_FLOOR = (50, 30)
"""Saturation and value (HSV, 0–255) a shaded pixel (a block's side) needs to be classed by its hue alone."""
ABOUT = (
    "Block colour classes. 'space' picks the ranges used to classify: 'HSV' (OpenCV 8-bit: H 0-179, S and V "
    "0-255) or 'YCrCb' (0-255 each). Each range is [[lower c1, c2, c3], [upper c1, c2, c3]], inclusive; a colour "
    "may have several ranges (red wraps around H = 0). 'balance': 'board' means the ranges apply to pixels "
    "white-balanced so that the frame's board is neutral grey 120 (one table for every station and light); 'none' "
    "applies them to the camera's pixels. 'bgr' is the colour's reference appearance (B, G, R 0-255), used for "
    "drawing. A region none of the six holds is 'other': not a block."
)
"""The explanation every saved colour file carries."""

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
    balance: str = "board"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.classes)

    def get(self, name: str) -> ColorClass:
        return self.classes[self.names.index(name)]

    def drawing_bgr(self, name: str) -> tuple[int, int, int]:
        """The colour to draw a region of class ``name`` (``OTHER`` included) in."""
        return tuple(int(v) for v in self.get(name).bgr) if name in self.names else OTHER_BGR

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
        """256³ int8 table: the class index of every 8-bit colour in the active space (−1: none). Where the
        ranges of two classes overlap, the overlap is split halfway between their centres along the axis they
        differ most on."""
        table = np.full((256, 256, 256), -1, np.int8)
        boxes = [(index, np.array(lower), np.array(upper)) for index, cls in enumerate(self.classes)
                 for lower, upper in cls.ranges(self.space)]
        for index, lower, upper in boxes:
            table[lower[0] : upper[0] + 1, lower[1] : upper[1] + 1, lower[2] : upper[2] + 1] = index
        for i, (a, lower_a, upper_a) in enumerate(boxes):
            for b, lower_b, upper_b in boxes[i + 1 :]:
                low, high = np.maximum(lower_a, lower_b), np.minimum(upper_a, upper_b)
                if a == b or np.any(low > high):
                    continue
                centre_a, centre_b = (lower_a + upper_a) / 2.0, (lower_b + upper_b) / 2.0
                axis = int(np.argmax(np.abs(centre_a - centre_b)))
                middle = int(np.floor((centre_a[axis] + centre_b[axis]) / 2.0))
                first, second = (a, b) if centre_a[axis] <= centre_b[axis] else (b, a)
                region = [slice(lo, hi + 1) for lo, hi in zip(low, high, strict=True)]
                for owner, span in ((first, slice(low[axis], min(middle, high[axis]) + 1)),
                                    (second, slice(max(middle + 1, low[axis]), high[axis] + 1))):
                    region[axis] = span
                    table[tuple(region)] = owner
        return table

    @cached_property
    def _shade_lookup(self) -> np.ndarray:
        """256³ int8 table over HSV: the class whose hue range holds a colour that clears ``SHADE_FLOOR``."""
        table = np.full((256, 256, 256), -1, np.int8)
        saturation, value = SHADE_FLOOR
        for index in range(len(self.classes) - 1, -1, -1):
            for lower, upper in self.classes[index].hsv:
                table[lower[0] : upper[0] + 1, saturation:, value:] = index
        return table

    def shade_labels(self, hsv: np.ndarray) -> np.ndarray:
        """int8 class index of HSV pixels by hue alone (−1: too grey or dark, or no hue range holds it): for the
        shaded sides of blocks, darker and greyer than the tops the ranges were made for."""
        return self._shade_lookup.ravel().take(_cells(hsv))

    def labels(self, converted: np.ndarray) -> np.ndarray:
        """int8 class index of every pixel of an image already in the active space (−1 where no range holds
        it; overlapping ranges share their overlap halfway between their centres)."""
        return self._lookup.ravel().take(_cells(converted))

    def hsv_labels(self, bgr: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """An image's HSV, its class labels and its labels by hue alone (``labels``, ``shade_labels``), the HSV
        converted and looked up once."""
        hsv = cv2.cvtColor(np.ascontiguousarray(bgr, dtype=np.uint8), cv2.COLOR_BGR2HSV)
        cells = _cells(hsv)
        labels = self._lookup.ravel().take(cells) if self.space == "HSV" else self.labels(self.convert(bgr))
        return hsv, labels, self._shade_lookup.ravel().take(cells)

    def classify(self, bgr_pixels: np.ndarray | None, labels: np.ndarray | None = None) -> tuple[str, float]:
        """The colour of a region from its (balanced, where the table says so) BGR pixels (N×3), or from their
        ``labels`` when already known (the pixels are then not needed): (name or ``OTHER``, confidence 0–1)."""
        if labels is None:
            pixels = np.asarray(bgr_pixels, np.uint8).reshape(-1, 3)
            labels = self.labels(self.convert(pixels))
        if len(labels) == 0:
            return OTHER, 0.0
        shares = np.bincount(labels.astype(np.int64) + 1, minlength=len(self.classes) + 1)[1:] / len(labels)
        best, second = np.argsort(shares)[::-1][:2]
        if shares[best] >= MAJORITY or (shares[best] >= PLURALITY and shares[best] >= 2.0 * shares[second]):
            return self.names[best], float(shares[best])
        return OTHER, float(1.0 - shares[best])


def _cells(converted: np.ndarray) -> np.ndarray:
    """Flat indices into a 256³ lookup table of 8-bit three-channel pixels (…×3 → …)."""
    c = np.asarray(converted).astype(np.int32)
    return (c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]


def _check_range(value, space: str, what: str) -> Range:
    """An inclusive range ``[[3 lower], [3 upper]]`` of whole channel values within ``space``'s bounds."""
    lower, upper = (_channels(bound, space, f"{what} {side}")
                    for side, bound in zip(("lower", "upper"), array(value, what, 2), strict=True))
    if any(lo > hi for lo, hi in zip(lower, upper, strict=True)):
        raise ValueError(f"{what}: bounds {list(lower)}–{list(upper)} must satisfy 0 ≤ lower ≤ upper ≤ "
                         f"{list(CHANNEL_MAX[space])} in {space}")
    return lower, upper


def _channels(value, space: str, what: str) -> tuple[int, int, int]:
    """Three whole channel values, each within 0 … its maximum in ``space``."""
    bounds = CHANNEL_MAX[space]
    return tuple(integer(v, f"{what}[{i}]", 0, bounds[i]) for i, v in enumerate(array(value, what, 3)))


def _check_bgr(value, what: str) -> tuple[int, int, int]:
    return tuple(integer(v, f"{what} 'bgr'[{i}]", 0, 255) for i, v in enumerate(array(value, f"{what} 'bgr'", 3)))


def colors_from_dict(doc: dict) -> ColorTable:
    """A ColorTable from its JSON document; raises ValueError when malformed."""
    mapping(doc, "a colour table")
    if doc.get("format") != COLORS_FORMAT or doc.get("version") not in COLORS_VERSIONS:
        raise ValueError(f'expected "format": "{COLORS_FORMAT}", "version": {COLORS_VERSION}')
    balance = choice(doc.get("balance", "board" if doc["version"] >= 2 else "none"), BALANCES, "'balance'")
    space = choice(doc.get("space"), SPACES, "'space'")
    entries = mapping(doc.get("colors"), "'colors'")
    if set(entries) != set(COLOR_NAMES):
        raise ValueError(f"'colors' must hold exactly {', '.join(COLOR_NAMES)}")
    classes = []
    for name in COLOR_NAMES:
        entry = mapping(entries[name], name)
        ranges = {s: tuple(_check_range(r, s, f"{name} {s} range {i}")
                           for i, r in enumerate(array(entry.get(s), f"{name} {s}"))) for s in SPACES}
        if not ranges[space]:
            raise ValueError(f"{name}: no {space} range")
        classes.append(ColorClass(name, _check_bgr(entry.get("bgr"), name), ranges["HSV"], ranges["YCrCb"]))
    return ColorTable(space, tuple(classes), balance)


def colors_to_dict(table: ColorTable) -> dict:
    """The JSON document of a ColorTable."""

    def ranges(rs):
        return [[list(lo), list(hi)] for lo, hi in rs]

    return {
        "format": COLORS_FORMAT,
        "version": COLORS_VERSION,
        "space": table.space,
        "balance": table.balance,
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
        return colors_from_dict(read_json(path, MAX_FILE_BYTES, "colour table"))
    except FileNotFoundError as error:
        raise BadFileError(f"colour file {path} does not exist; give an existing file or omit it for the "
                           "defaults") from error
    except (OSError, ValueError) as error:
        raise BadFileError(f"colour file {path} is not a valid colour table ({error}); it was left untouched "
                           "— fix it or save it again from the colour tuner") from error


@lru_cache(maxsize=1)
def default_colors() -> ColorTable:
    """The shipped colour table (read once)."""
    return load_colors(DEFAULT_COLORS_PATH)


def save_colors(path: str | Path, table: ColorTable) -> None:
    """Write a colour table atomically as JSON."""
    write_json_atomic(Path(path), colors_to_dict(table))

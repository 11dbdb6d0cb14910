"""Learning a colour table from labelled top faces: each colour's hue range spans its pixels and reaches toward its
neighbours, stopping short of the colours the six do not use."""

import cv2
import numpy as np

from armlab.vision.color_learning import Samples, learn_colors
from armlab.vision.colors import OTHER, default_colors

HUES = {"red": 178, "orange": 10, "yellow": 23, "green": 70, "blue": 106, "purple": 135}


def _pixels(hue: int, rng) -> np.ndarray:
    hsv = np.column_stack([(hue + rng.integers(-2, 3, 400)) % 180, rng.integers(170, 240, 400),
                           rng.integers(60, 200, 400)]).astype(np.uint8)
    return cv2.cvtColor(hsv.reshape(-1, 1, 3), cv2.COLOR_HSV2BGR).reshape(-1, 3)


def test_learned_ranges_hold_their_colours_and_leave_cyan_and_magenta_out():
    rng = np.random.default_rng(0)
    table = learn_colors(Samples({name: _pixels(h, rng) for name, h in HUES.items()}), default_colors())
    for name, hue in HUES.items():
        assert table.classify(_pixels(hue, rng))[0] == name
    for gap_hue in (93, 163):
        assert table.classify(_pixels(gap_hue, rng))[0] == OTHER, gap_hue
    assert table.classify(_pixels(45, rng))[0] == "green", "a yellowish green is green"
    assert table.balance == "board"

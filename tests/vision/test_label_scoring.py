"""Scoring detections against hand labels: one-to-one matching in the image, stacks by level, what counts."""

import numpy as np

from armlab.vision.blocks import Block, Detections, Distractor
from armlab.vision.label_scoring import score_frame
from armlab.vision.truth import Piece, Truth


class Straight:
    """A camera looking straight down from 1 m: world (x, y, z) mm → pixel (640 + x, 360 − y) (z ignored)."""

    def world_to_pixel(self, points):
        p = np.asarray(points, float).reshape(-1, 3)
        return np.column_stack([640.0 + p[:, 0], 360.0 - p[:, 1]])


def _block(color, size, x, y, level=0, below=()):
    return Block(color, size, x, y, 38.0 * (level + 1), 0.0, level, 0.9, 38.0, below=below)


def test_stacks_match_by_level_and_every_figure_counts_what_it_says():
    under = (_block("blue", "large", 0, 0, 0), _block("unknown", "large", 0, 0, 1))
    detections = Detections((_block("red", "large", 0, 0, 2, under), _block("orange", "small", 100, 0),
                             _block("green", "large", -100, 50), _block("yellow", "large", 200, 200)),
                            (Distractor("other", 300.0, -100.0, 20.0, 1.0, "other"),))
    truth = Truth((
        Piece(640, 360, "cube", "red", "large", 2), Piece(640, 360, "cube", "green", "large", 1),
        Piece(641, 361, "cube", "blue", "large", 0),
        Piece(745, 362, "cube", "yellow", "small", 0),
        Piece(540, 310, "cube", "other", "large", 0),
        Piece(840, 160, "distractor", "green", None, 0),
        Piece(940, 460, "distractor", "other", None, 0),
        Piece(300, 300, "cube", "violet", "small", 0),
    ))
    score = score_frame(detections, Straight(), truth, "frame")
    assert (score.cubes, score.blocks, score.matched, score.false_blocks) == (5, 6, 4, 1)
    figures = score.figures()
    assert figures["recall"] == 4 / 5 and figures["precision"] == 4 / 5
    assert (score.colour_ok, score.size_ok, score.level_ok) == (2, 4, 4)
    assert score.distractors == 2 and score.distractors_found == 1
    assert score.misses == ["frame: missed cube violet small level 0 at px (300, 300)"]
    assert any("yellow large level 0 at px (840, 160)" in f and "distractor" in f for f in score.false_positives)
    assert len(score.mislabels) == 2

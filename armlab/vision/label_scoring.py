"""Block detections scored against a frame's hand labels (``truth.json``; image pixels, world mm).

Each detected block is projected into the image with the calibration — a visible top by the centre of its top
face, a block under it (``Block.below``) by the pixel of the top it stands under, as the labels carry hidden
blocks — and matched one to one to the labelled pieces within ``MATCH_PX``, preferring pieces of the same stack
level (a stack's blocks share a pixel). Scored: six-colour cubes on the board (``Piece.scored_cube``).

- recall: scored cubes matched by a block; precision: blocks matched to a scored cube over blocks that matched
  a scored cube, a distractor, an off-board piece or nothing (blocks at ``unsure`` pieces and at cubes of other
  colours do not count either way);
- colour, size and stack level: the share of matched pairs that agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from armlab.vision.truth import LABEL_COLOR, Piece, Truth

MATCH_PX = 20.0
"""Largest image distance (px) between a detection and the piece it matches."""
LEVEL_COST_PX = 25.0
"""Matching cost of one stack level of difference, in px."""
FIGURES = ("recall", "precision", "colour", "size", "stack_level")


@dataclass(frozen=True)
class Detected:
    """A detected block as scored: its label-vocabulary colour, size, level, image pixel, world point."""

    color: str
    size: str
    stack_level: int
    u: float
    v: float
    world: tuple[float, float, float]

    def describe(self) -> str:
        x, y, z = self.world
        return (f"{self.color} {self.size} level {self.stack_level} at px ({self.u:.0f}, {self.v:.0f}), "
                f"({x:.0f}, {y:.0f}, {z:.0f}) mm")


def describe_piece(p: Piece) -> str:
    size = f" {p.size}" if p.size else ""
    return f"{p.kind} {p.color}{size} level {p.stack_level} at px ({p.u:.0f}, {p.v:.0f})"


@dataclass
class Score:
    """Counts of one frame or of several pooled, and what went wrong."""

    cubes: int = 0
    blocks: int = 0
    matched: int = 0
    false_blocks: int = 0
    colour_ok: int = 0
    size_ok: int = 0
    level_ok: int = 0
    distractors: int = 0
    distractors_found: int = 0
    misses: list = field(default_factory=list)
    mislabels: list = field(default_factory=list)
    false_positives: list = field(default_factory=list)

    def add(self, other: Score) -> Score:
        for name in ("cubes", "blocks", "matched", "false_blocks", "colour_ok", "size_ok", "level_ok", "distractors",
                     "distractors_found"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.misses += other.misses
        self.mislabels += other.mislabels
        self.false_positives += other.false_positives
        return self

    def figures(self) -> dict[str, float]:
        """recall, precision, colour, size, stack_level (1.0 where nothing was there to get wrong)."""
        matched = max(self.matched, 1)
        counted = self.matched + self.false_blocks
        return {
            "recall": self.matched / self.cubes if self.cubes else 1.0,
            "precision": self.matched / counted if counted else 1.0,
            "colour": self.colour_ok / matched if self.matched else 1.0,
            "size": self.size_ok / matched if self.matched else 1.0,
            "stack_level": self.level_ok / matched if self.matched else 1.0,
        }

    def to_dict(self) -> dict:
        return {
            "figures": {k: round(v, 4) for k, v in self.figures().items()},
            "counts": {"labelled_cubes": self.cubes, "detected_blocks": self.blocks, "matched": self.matched,
                       "false_blocks": self.false_blocks, "colour_right": self.colour_ok, "size_right": self.size_ok,
                       "level_right": self.level_ok, "labelled_distractors": self.distractors,
                       "distractors_found": self.distractors_found},
            "misses": self.misses, "mislabels": self.mislabels, "false_positives": self.false_positives,
        }


def detected_blocks(detections, calibration) -> list[Detected]:
    """Every block of ``detections`` with the pixel it is scored at (tops: their face centre; blocks under a top:
    the top's)."""
    out = []
    for top in detections.blocks:
        u, v = calibration.world_to_pixel([(top.x, top.y, top.z)])[0]
        for block in (*getattr(top, "below", ()), top):
            out.append(Detected(LABEL_COLOR.get(block.color, block.color), block.size, block.stack_level,
                                float(u), float(v), (block.x, block.y, block.z)))
    return out


def _assign(detected: list[Detected], pieces: list[Piece]) -> list[tuple[int, int]]:
    """One-to-one pairs (detection index, piece index) within MATCH_PX, cheapest overall."""
    if not detected or not pieces:
        return []
    cost = np.full((len(detected), len(pieces)), 1e6)
    for i, d in enumerate(detected):
        for j, p in enumerate(pieces):
            distance = math.hypot(d.u - p.u, d.v - p.v)
            if distance <= MATCH_PX:
                cost[i, j] = distance + LEVEL_COST_PX * abs(d.stack_level - p.stack_level)
    rows, cols = linear_sum_assignment(cost)
    return [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if cost[i, j] < 1e6]


def score_frame(detections, calibration, truth: Truth, name: str = "") -> Score:
    """The detections of one frame against its labels."""
    detected = detected_blocks(detections, calibration)
    pieces = list(truth.pieces)
    prefix = f"{name}: " if name else ""
    score = Score(cubes=sum(p.scored_cube for p in pieces), blocks=len(detected),
                  distractors=sum(p.kind == "distractor" and p.on_board for p in pieces))
    pairs = _assign(detected, pieces)
    matched_pieces = {j for _, j in pairs}
    for i, j in pairs:
        d, p = detected[i], pieces[j]
        if p.scored_cube:
            score.matched += 1
            score.colour_ok += d.color == p.color
            score.size_ok += d.size == p.size
            score.level_ok += d.stack_level == p.stack_level
            if (d.color, d.size, d.stack_level) != (p.color, p.size, p.stack_level):
                score.mislabels.append(f"{prefix}{describe_piece(p)} read as {d.describe()}")
        elif p.kind == "distractor" or not p.on_board:
            score.false_blocks += 1
            score.false_positives.append(f"{prefix}{d.describe()} on the {describe_piece(p)}")
    for i, d in enumerate(detected):
        if i not in {i for i, _ in pairs}:
            score.false_blocks += 1
            score.false_positives.append(f"{prefix}{d.describe()} where nothing is labelled")
    score.misses += [f"{prefix}missed {describe_piece(p)}" for j, p in enumerate(pieces)
                     if p.scored_cube and j not in matched_pieces]
    score.distractors_found = _distractors_found(detections, calibration, pieces)
    return score


def _distractors_found(detections, calibration, pieces: list[Piece]) -> int:
    """Labelled distractors on the board with a detected distractor within MATCH_PX (one to one)."""
    labelled = [p for p in pieces if p.kind == "distractor" and p.on_board]
    if not labelled or not detections.distractors:
        return 0
    pixels = calibration.world_to_pixel([(d.x, d.y, d.z) for d in detections.distractors])
    found = [Detected("other", "", 0, float(u), float(v), (0.0, 0.0, 0.0)) for u, v in pixels]
    return len(_assign(found, [Piece(p.u, p.v, stack_level=0) for p in labelled]))

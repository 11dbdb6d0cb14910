"""The labelling tool's logic, without Qt: one frame folder, its calibration and the hand labels being edited.

Pieces are placed by the colour-image pixel of the centre of their top face (u right, v down, px); a block
hidden under a stack carries the pixel of the stack's top (``armlab.vision.truth``). Without a ``truth.json``
the labels start from the station's own detections (world mm, projected into the image by the calibration),
so labelling a frame means correcting them. Every edit replaces the immutable ``Truth`` and can be undone;
nothing is written until ``save``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from armlab.errors import CalibrationError, HardwareError
from armlab.hardware.frame_folder import load_frame
from armlab.vision.blocks import Detections, detect_blocks
from armlab.vision.calibration import Calibration, calibrate
from armlab.vision.truth import COLORS, KINDS, LABEL_COLOR, SIZES, TRUTH_FILE, Piece, Truth, load_truth, save_truth

EDITABLE_FIELDS = ("kind", "color", "size", "stack_level", "on_board", "touching", "note")
PIXEL_DECIMALS = 1
"""Pixels are kept to a tenth of a pixel, as truth.json stores them (so saving and loading gives the same labels)."""
PICK_RADIUS_PX = 12
"""How far (image px) from a piece's pixel a click still picks it."""
MARKER_BGR = {"red": (40, 40, 230), "orange": (0, 140, 255), "yellow": (0, 230, 255), "green": (60, 200, 60),
              "blue": (255, 120, 30), "violet": (220, 60, 180), "other": (200, 200, 200)}
"""Marker and text colour of each label colour (BGR)."""
DISTRACTOR_BGR = (255, 255, 255)
SELECTED_BGR = (255, 255, 0)
OUTLINE_BGR = (0, 0, 0)
FONT = cv2.FONT_HERSHEY_SIMPLEX
FONT_SCALE = 0.5
LINE_HEIGHT_PX = 16
SELECTED_RING_PX = 14


class LabellingModel:
    """The labels of one frame folder being edited: the frame, its calibration (or why there is none), the
    current ``Truth``, the selected piece and the undo history."""

    def __init__(self, folder: str | Path, frame, calibration: Calibration | None = None):
        """Start from ``folder/truth.json`` when there is one (raises its BadFileError when invalid), else
        from the detections of ``frame`` with ``calibration`` (default: calibrated from the frame's own tags)."""
        self.folder = Path(folder)
        self.frame = frame
        self.selected: int | None = None
        self._history: list[tuple[Truth, int | None]] = []
        self._last_moved: int | None = None
        """The piece the last edit moved, if that edit was a move (a drag continues it)."""
        existing = load_truth(self.folder) if (self.folder / TRUTH_FILE).exists() else None
        self.calibration, self.calibration_error = _calibration_of(frame, calibration)
        if existing is not None:
            self.truth = existing
            self.start_message = f"Loaded {self.folder / TRUTH_FILE} ({len(existing.pieces)} pieces)"
        else:
            self.truth, self.start_message = self._truth_from_detections()
        self._saved_truth = self.truth

    @classmethod
    def open(cls, folder: str | Path, calibration: Calibration | None = None) -> LabellingModel:
        """The model of a frame folder read from disk (raises BadFileError for a bad folder or truth.json)."""
        return cls(folder, load_frame(folder), calibration)

    def _truth_from_detections(self) -> tuple[Truth, str]:
        """The station's detections as a first Truth, and what the status line should say about it."""
        if self.calibration is None:
            return Truth(calibration_ok=False), f"No detections to start from: {self.calibration_error}"
        try:
            detections = detect_blocks(self.frame, self.calibration)
        except (CalibrationError, HardwareError) as error:
            self.calibration_error = str(error)
            return Truth(calibration_ok=True), f"No detections to start from: {error}"
        pieces = pieces_from_detections(detections, self.calibration)
        return Truth(pieces, calibration_ok=True), f"{len(pieces)} pieces from the station's detections; " \
                                                   "correct them and save"

    # --- reading ----------------------------------------------------------------------------------------------

    @property
    def pieces(self) -> tuple[Piece, ...]:
        return self.truth.pieces

    @property
    def dirty(self) -> bool:
        """Whether the labels differ from those loaded or last saved."""
        return self.truth != self._saved_truth

    @property
    def can_undo(self) -> bool:
        return bool(self._history)

    @property
    def path(self) -> Path:
        """Where ``save`` writes: ``folder/truth.json``."""
        return self.folder / TRUTH_FILE

    def piece_at(self, u: float, v: float, radius: float = PICK_RADIUS_PX) -> int | None:
        """Index of the piece nearest to image pixel (u, v) within ``radius`` px (of equally near ones — a stack —
        the selected one, else the first), or None."""
        best, best_key = None, None
        for index, piece in enumerate(self.pieces):
            distance = math.hypot(piece.u - u, piece.v - v)
            key = (distance, index != self.selected, index)
            if distance <= radius and (best_key is None or key < best_key):
                best, best_key = index, key
        return best

    def caption(self, index: int) -> str:
        """The short text of a piece: index, then "blu L1" (colour, Large/Small, stack level), "distr" or "unsure"."""
        piece = self.pieces[index]
        if piece.kind == "distractor":
            return f"{index} distr"
        if piece.kind == "unsure":
            return f"{index} unsure"
        size = piece.size[0].upper() if piece.size else "-"
        return f"{index} {piece.color[:3]} {size}{piece.stack_level}"

    # --- editing ----------------------------------------------------------------------------------------------

    def select(self, index: int | None) -> None:
        if index is not None:
            self._check_index(index)
        self.selected = index

    def add(self, u: float, v: float, kind: str = "cube", color: str = "red", size: str | None = "large",
            stack_level: int = 0) -> None:
        """Add a piece at image pixel (u, v) and select it; raises ValueError for an invalid value."""
        piece = _checked(Piece(_px(u), _px(v), kind, color, size, stack_level))
        self._commit(replace(self.truth, pieces=(*self.pieces, piece)), len(self.pieces))

    def move(self, index: int, u: float, v: float, merge: bool = False) -> None:
        """Put piece ``index`` at image pixel (u, v); ``merge`` folds this move into the previous edit when that
        moved the same piece too (one undo step for a whole drag)."""
        self._check_index(index)
        if not (math.isfinite(u) and math.isfinite(v)):
            raise ValueError(f"u and v must be finite pixels, got ({u}, {v})")
        truth = self._with_piece(index, self.pieces[index].moved(_px(u), _px(v)))
        if merge and self._last_moved == index:
            self.truth = truth
        else:
            self._commit(truth, self.selected)
        self._last_moved = index

    def set(self, index: int, **fields) -> None:
        """Change fields of piece ``index`` (kind, color, size, stack_level, on_board, touching, note); raises
        ValueError naming the field for an unknown field or an invalid value. A distractor's size is None."""
        self._check_index(index)
        unknown = sorted(set(fields) - set(EDITABLE_FIELDS))
        if unknown:
            raise ValueError(f"cannot set {', '.join(unknown)}: the fields of a piece are {', '.join(EDITABLE_FIELDS)}")
        self._commit(self._with_piece(index, _checked(replace(self.pieces[index], **fields))), self.selected)

    def delete(self, index: int) -> None:
        """Remove piece ``index``; the selection follows the pieces that remain."""
        self._check_index(index)
        pieces = self.pieces[:index] + self.pieces[index + 1:]
        selected = self.selected
        if selected == index:
            selected = None
        elif selected is not None and selected > index:
            selected -= 1
        self._commit(replace(self.truth, pieces=pieces), selected)

    def undo(self) -> None:
        """Go back one edit (and to the selection before it); nothing happens when there is none."""
        if self._history:
            self.truth, self.selected = self._history.pop()
            self._last_moved = None

    def save(self) -> Path:
        """Write the labels to ``folder/truth.json`` atomically; returns the path."""
        path = save_truth(self.folder, self.truth)
        self._saved_truth = self.truth
        return path

    def _with_piece(self, index: int, piece: Piece) -> Truth:
        """The current Truth with piece ``index`` replaced by ``piece``."""
        return replace(self.truth, pieces=(*self.pieces[:index], piece, *self.pieces[index + 1:]))

    def _commit(self, truth: Truth, selected: int | None) -> None:
        """Make ``truth`` current, keeping the previous one for undo (an edit that changes nothing is none)."""
        if truth == self.truth:
            return
        self._history.append((self.truth, self.selected))
        self.truth, self.selected = truth, selected
        self._last_moved = None

    def _check_index(self, index: int) -> None:
        if not 0 <= index < len(self.pieces):
            raise IndexError(f"no piece {index}; there are {len(self.pieces)}")

    # --- drawing ----------------------------------------------------------------------------------------------

    def overlay(self) -> np.ndarray:
        """The frame's colour image (BGR uint8) with every piece drawn: a marker at its pixel and its caption
        (the pieces of a stack, sharing a pixel, as lines top first); the selected piece highlighted."""
        image = np.ascontiguousarray(self.frame.color).copy()
        for (u, v), indices in _stacks(self.pieces).items():
            ordered = sorted(indices, key=lambda i: -self.pieces[i].stack_level)
            _draw_marker(image, (u, v), self._marker_color(ordered[0]), self.selected in indices)
            for line, index in enumerate(ordered):
                color = SELECTED_BGR if index == self.selected else self._marker_color(index)
                _outlined_text(image, self.caption(index), (u + 10, v - 8 + LINE_HEIGHT_PX * line), color)
        return image

    def _marker_color(self, index: int) -> tuple[int, int, int]:
        piece = self.pieces[index]
        return DISTRACTOR_BGR if piece.kind == "distractor" else MARKER_BGR[piece.color]


def _calibration_of(frame, calibration: Calibration | None) -> tuple[Calibration | None, str | None]:
    """The calibration given, or one made from the frame's own tags; with the error message when none."""
    if calibration is not None:
        return calibration, None
    try:
        return calibrate(frame), None
    except CalibrationError as error:
        return None, str(error)


def pieces_from_detections(detections: Detections, calibration: Calibration) -> tuple[Piece, ...]:
    """The station's detections as labelled pieces: each block at the pixel of its top-face centre, the blocks
    under it at the same pixel, each distractor at the pixel of its centre."""
    pieces = []
    for top in detections.blocks:
        u, v = calibration.world_to_pixel([(top.x, top.y, top.z)])[0]
        for block in (*top.below, top):
            pieces.append(Piece(_px(u), _px(v), "cube", label_color(block.color), block.size, block.stack_level))
    for thing in detections.distractors:
        u, v = calibration.world_to_pixel([(thing.x, thing.y, thing.z)])[0]
        pieces.append(Piece(_px(u), _px(v), "distractor", label_color(thing.color), None))
    return tuple(pieces)


def label_color(station_color: str) -> str:
    """The label colour of a station colour name ("purple" → "violet"; "unknown" and others → "other")."""
    color = LABEL_COLOR.get(station_color, station_color)
    return color if color in COLORS else "other"


def _px(coordinate: float) -> float:
    """An image coordinate (px) at the resolution truth.json keeps."""
    return round(float(coordinate), PIXEL_DECIMALS)


def _checked(piece: Piece) -> Piece:
    """``piece`` with a distractor's size cleared; raises ValueError naming the first invalid field."""
    if piece.kind not in KINDS:
        raise ValueError(f"kind {piece.kind!r} is not one of {', '.join(KINDS)}")
    if piece.color not in COLORS:
        raise ValueError(f"color {piece.color!r} is not one of {', '.join(COLORS)}")
    if piece.size is not None and piece.size not in SIZES:
        raise ValueError(f"size {piece.size!r} is not one of {', '.join(SIZES)} or None")
    level = piece.stack_level
    if isinstance(level, bool) or not isinstance(level, int) or level < 0:
        raise ValueError(f"stack_level must be a whole number ≥ 0, got {level!r}")
    for name in ("on_board", "touching"):
        if not isinstance(getattr(piece, name), bool):
            raise ValueError(f"{name} must be True or False, got {getattr(piece, name)!r}")
    if not isinstance(piece.note, str):
        raise ValueError(f"note must be text, got {piece.note!r}")
    if not (math.isfinite(piece.u) and math.isfinite(piece.v)):
        raise ValueError(f"u and v must be finite pixels, got ({piece.u}, {piece.v})")
    return replace(piece, size=None) if piece.kind == "distractor" else piece


def _stacks(pieces) -> dict[tuple[int, int], list[int]]:
    """Indices of the pieces grouped by their whole image pixel (u, v)."""
    groups: dict[tuple[int, int], list[int]] = {}
    for index, piece in enumerate(pieces):
        groups.setdefault((round(piece.u), round(piece.v)), []).append(index)
    return groups


def _draw_marker(image: np.ndarray, at: tuple[int, int], color, selected: bool) -> None:
    """A cross at image pixel ``at`` with a dark outline; a ring around it when selected."""
    cv2.drawMarker(image, at, OUTLINE_BGR, cv2.MARKER_CROSS, 14, 4, cv2.LINE_AA)
    cv2.drawMarker(image, at, color, cv2.MARKER_CROSS, 14, 2, cv2.LINE_AA)
    if selected:
        cv2.circle(image, at, SELECTED_RING_PX, OUTLINE_BGR, 4, cv2.LINE_AA)
        cv2.circle(image, at, SELECTED_RING_PX, SELECTED_BGR, 2, cv2.LINE_AA)


def _outlined_text(image: np.ndarray, text: str, at: tuple[int, int], color) -> None:
    cv2.putText(image, text, at, FONT, FONT_SCALE, OUTLINE_BGR, 3, cv2.LINE_AA)
    cv2.putText(image, text, at, FONT, FONT_SCALE, color, 1, cv2.LINE_AA)

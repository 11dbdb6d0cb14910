"""Hand labels of a frame folder: ``truth.json``, the ground truth a lab grows to score its block detection on.

Format (one object)::

    {"calibration_ok": true,
     "pieces": [{"u": 523.2, "v": 187.7, "kind": "cube", "color": "red", "size": "large", "stack_level": 0,
                 "on_board": true, "touching": false, "note": "rotated"}],
     "excluded": ["the RX200 arm (bottom centre)"],
     "labeller_notes": "how the labels were made"}

``u, v``: colour-image pixel of the centre of the piece's top face (a block hidden under others carries the pixel
of its stack's top). ``kind``: ``cube``, ``distractor`` (anything that is not one of the six-colour cubes) or
``unsure`` (not scored). ``color``: red, orange, yellow, green, blue, violet or other (labels say violet where
the station says purple). ``size``: large (38 mm) or small (25 mm), null for distractors. ``stack_level``: 0 on
the board, 1 on one block, … ``on_board``: false for pieces off the board. ``calibration_ok``: at least three
board tags fully visible.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from armlab.camera_intrinsics import MAX_IMAGE_SIDE
from armlab.errors import BadFileError
from armlab.file_reading import MB, read_json
from armlab.files import write_json_atomic
from armlab.json_values import array, choice, flag, integer, mapping, number, text

TRUTH_FILE = "truth.json"
MAX_FILE_BYTES = 10 * MB
"""Largest truth.json read (a piece takes about 200 bytes)."""
KINDS = ("cube", "distractor", "unsure")
COLORS = ("red", "orange", "yellow", "green", "blue", "violet", "other")
SIZES = ("large", "small")
STATION_COLOR = {"violet": "purple"}
"""Label colour → the station's colour name, where they differ."""
LABEL_COLOR = {station: label for label, station in STATION_COLOR.items()}


@dataclass(frozen=True)
class Piece:
    """One labelled piece: top-face centre pixel (u, v), kind, colour, size (None for distractors), stack level,
    whether it is on the board and touches another piece, and a free note."""

    u: float
    v: float
    kind: str = "cube"
    color: str = "other"
    size: str | None = "large"
    stack_level: int = 0
    on_board: bool = True
    touching: bool = False
    note: str = ""

    @property
    def scored_cube(self) -> bool:
        """A six-colour cube on the board: what detection is scored on (a cube of another colour is not one)."""
        return self.kind == "cube" and self.color != "other" and self.on_board

    @property
    def station_color(self) -> str:
        return STATION_COLOR.get(self.color, self.color)

    def moved(self, u: float, v: float) -> Piece:
        return replace(self, u=float(u), v=float(v))


@dataclass(frozen=True)
class Truth:
    """A frame's labels."""

    pieces: tuple[Piece, ...] = ()
    calibration_ok: bool = True
    excluded: tuple[str, ...] = ()
    labeller_notes: str = ""
    extra: dict = field(default_factory=dict)
    """Other keys of the file, kept so that saving does not lose them."""


def _piece(doc, index: int) -> Piece:
    what = f"piece {index}"
    mapping(doc, what)
    u, v = (number(doc.get(key), f"{what}: {key}", 0.0, MAX_IMAGE_SIDE) for key in ("u", "v"))
    return Piece(u, v, choice(doc.get("kind", "cube"), KINDS, f"{what}: kind"),
                 choice(doc.get("color", "other"), COLORS, f"{what}: color"),
                 choice(doc.get("size"), (*SIZES, None), f"{what}: size"),
                 integer(doc.get("stack_level", 0), f"{what}: stack_level", 0),
                 flag(doc.get("on_board", True), f"{what}: on_board"),
                 flag(doc.get("touching", False), f"{what}: touching"), text(doc.get("note", ""), f"{what}: note"))


def truth_from_dict(doc) -> Truth:
    """A Truth from its JSON document; raises ValueError when malformed."""
    mapping(doc, "truth.json")
    pieces = array(doc.get("pieces", []), "'pieces'")
    excluded = array(doc.get("excluded", []), "'excluded'")
    known = {"pieces", "calibration_ok", "excluded", "labeller_notes"}
    return Truth(tuple(_piece(p, i) for i, p in enumerate(pieces)),
                 flag(doc.get("calibration_ok", True), "'calibration_ok'"),
                 tuple(text(e, f"'excluded'[{i}]") for i, e in enumerate(excluded)),
                 text(doc.get("labeller_notes", ""), "'labeller_notes'"),
                 {k: v for k, v in doc.items() if k not in known})


def truth_to_dict(truth: Truth) -> dict:
    """The JSON document of a Truth (keys in the order of the format)."""
    return {
        "calibration_ok": truth.calibration_ok,
        "pieces": [{"u": round(p.u, 1), "v": round(p.v, 1), "kind": p.kind, "color": p.color, "size": p.size,
                    "stack_level": p.stack_level, "on_board": p.on_board, "touching": p.touching, "note": p.note}
                   for p in truth.pieces],
        "excluded": list(truth.excluded),
        "labeller_notes": truth.labeller_notes,
        **truth.extra,
    }


def load_truth(frame_dir: str | Path) -> Truth:
    """The labels of a frame folder; raises BadFileError naming the file when missing or invalid."""
    path = Path(frame_dir) / TRUTH_FILE
    try:
        return truth_from_dict(read_json(path, MAX_FILE_BYTES, "truth file"))
    except FileNotFoundError as error:
        raise BadFileError(f"{path} does not exist; label the frame first (armlab label {frame_dir})") from error
    except (OSError, ValueError) as error:
        raise BadFileError(f"{path} is not a valid truth file ({error}); it was left untouched — fix it or label "
                           "the frame again") from error


def save_truth(frame_dir: str | Path, truth: Truth) -> Path:
    """Write the labels into ``frame_dir/truth.json`` atomically; returns the path."""
    path = Path(frame_dir) / TRUTH_FILE
    write_json_atomic(path, truth_to_dict(truth))
    return path

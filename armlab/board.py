"""The board: AprilTag family and positions, the grid and the board's extent (world frame, mm, rad), shared by
vision and simulation.

A tag lies flat on its ``z``; ``yaw`` 0 means its top edge faces +y. Its ``size_mm`` is the detection square
(the black-border edge). On the lab's board the grid's vertical lines lie at x multiples of 50 mm and its
horizontal lines 25 mm off the origin (y = −175, −125, …, 475). Layouts are data: ``resources/boards/NAME.json``
(``rob550``, the lab's, is the default); ``load_board`` takes such a name or the path of a layout file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armlab.errors import BadFileError
from armlab.file_reading import MB, read_json
from armlab.json_values import array, choice, integer, mapping, number, text

BOARD_FORMAT = "armlab-board"
BOARD_VERSION = 2
BOARD_VERSIONS = (1, 2)
"""Versions read: 1 had no name, tag family or extent."""
BOARDS_DIR = Path(__file__).resolve().parents[1] / "resources" / "boards"
DEFAULT_BOARD_NAME = "rob550"
MAX_FILE_BYTES = MB
"""Largest layout file read (the lab's holds 2 kB)."""
MAX_BOARD_MM = 2000.0
"""Largest distance of a tag, grid line, extent or fixture from the world origin (mm)."""
GRID_PITCH_RANGE_MM = (10.0, 500.0)
"""Grid pitches read (mm); a finer grid would have too many corners to check."""
TAG_SIZE_RANGE_MM = (5.0, 500.0)
"""Detection-square edges read (mm)."""
TAG_FAMILIES = ("tag16h5", "tag25h9", "tag36h11", "tagCircle21h7", "tagCircle49h12", "tagCustom48h12",
                "tagStandard41h12", "tagStandard52h13")
"""The AprilTag families pupil-apriltags detects."""
MOUNT_X_MM = (-75.0, 75.0)
MOUNT_Y_MM = (-200.0, 75.0)
"""The rectangle (world x and y ranges, mm) round the arm's base where nothing may be placed."""


def in_mount_area(x: float, y: float, margin: float = 0.0, mount_x=MOUNT_X_MM, mount_y=MOUNT_Y_MM) -> bool:
    """True when (x, y) mm lies within ``margin`` mm of the mount area (``mount_x``, ``mount_y`` ranges, mm)."""
    return mount_x[0] - margin <= x <= mount_x[1] + margin and mount_y[0] - margin <= y <= mount_y[1] + margin


@dataclass(frozen=True)
class TagSpec:
    """A known AprilTag: id, centre (x, y, z) mm, yaw rad, detection-square edge mm."""

    id: int
    x: float
    y: float
    z: float = 0.0
    yaw: float = 0.0
    size_mm: float = 25.0

    @property
    def center(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z])

    @property
    def printed_mm(self) -> float:
        """Edge of the printed tag including its white ring (9/5 of the detection square), mm."""
        return self.size_mm * 9.0 / 5.0

    def corners(self, quarter_turns: int = 0) -> np.ndarray:
        """World corners (4×3) in detection order (tag frame (−1,+1), (+1,+1), (+1,−1), (−1,−1), y down).

        ``quarter_turns`` rotates the assignment by 90° steps, for a tag stuck on the board turned.
        """
        half = self.size_mm / 2.0
        local = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
        angle = self.yaw + quarter_turns * math.pi / 2
        c, s = math.cos(angle), math.sin(angle)
        xy = local @ np.array([[c, s], [-s, c]])
        return np.column_stack([xy[:, 0] + self.x, xy[:, 1] + self.y, np.full(4, self.z)])


@dataclass(frozen=True)
class Fixture:
    """Hardware fixed to the board (a rail, a clamp): a rectangle x0…x1, y0…y1 (world mm) up to ``top_mm`` above
    the board, where nothing is looked for."""

    name: str
    x: tuple[float, float]
    y: tuple[float, float]
    top_mm: float

    def covers(self, x, y, z):
        """True (elementwise) where world points (arrays, mm) lie in the fixture's box."""
        return (x >= self.x[0]) & (x <= self.x[1]) & (y >= self.y[0]) & (y <= self.y[1]) & (z <= self.top_mm)


@dataclass(frozen=True)
class BoardLayout:
    """Known tags (of one AprilTag family), the grid whose corners validate a calibration, and the board's extent
    (the rectangle on which pieces count as on the board)."""

    tags: tuple[TagSpec, ...]
    name: str = DEFAULT_BOARD_NAME
    tag_family: str = "tagStandard41h12"
    grid_x: tuple[float, float] = (-450.0, 450.0)
    grid_y: tuple[float, float] = (-175.0, 475.0)
    grid_pitch: float = 50.0
    extent_x: tuple[float, float] = field(default=(-500.0, 500.0))
    extent_y: tuple[float, float] = field(default=(-175.0, 475.0))
    fixtures: tuple[Fixture, ...] = ()

    def tag(self, tag_id: int) -> TagSpec | None:
        return next((t for t in self.tags if t.id == tag_id), None)

    @property
    def tag_ids(self) -> tuple[int, ...]:
        return tuple(t.id for t in self.tags)

    def grid_points(self) -> np.ndarray:
        """Grid corners (N×3, z = 0): x from grid_x, y from grid_y, every ``grid_pitch`` mm."""
        xs = np.arange(self.grid_x[0], self.grid_x[1] + 1e-9, self.grid_pitch)
        ys = np.arange(self.grid_y[0], self.grid_y[1] + 1e-9, self.grid_pitch)
        gx, gy = np.meshgrid(xs, ys)
        return np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])


def board_names() -> list[str]:
    """The layouts shipped in ``resources/boards``."""
    return sorted(p.stem for p in BOARDS_DIR.glob("*.json"))


def board_path(name_or_path: str | Path) -> Path:
    """The file of a shipped layout's name, or the path itself."""
    text = str(name_or_path)
    if text in board_names():
        return BOARDS_DIR / f"{text}.json"
    return Path(text)


def _pair(doc: dict, key: str, default: tuple[float, float]) -> tuple[float, float]:
    """``doc[key]`` as [low, high] (mm, within ±``MAX_BOARD_MM``, low < high), or ``default`` when absent."""
    if key not in doc:
        return default
    low, high = (_board_mm(v, f"{key!r}[{i}]") for i, v in enumerate(array(doc[key], repr(key), 2)))
    if low >= high:
        raise ValueError(f"{key!r} must be [low, high] with low < high")
    return low, high


def _board_mm(value, what: str) -> float:
    """A world coordinate on the board (mm)."""
    return number(value, what, -MAX_BOARD_MM, MAX_BOARD_MM)


def _tag(doc, index: int) -> TagSpec:
    what = f"tag {index + 1}"
    mapping(doc, what)
    return TagSpec(integer(doc.get("id"), f"{what} 'id'", 0), _board_mm(doc.get("x"), f"{what} 'x'"),
                   _board_mm(doc.get("y"), f"{what} 'y'"), _board_mm(doc.get("z", 0.0), f"{what} 'z'"),
                   math.radians(number(doc.get("yaw_deg", 0.0), f"{what} 'yaw_deg'", -360.0, 360.0)),
                   number(doc.get("size_mm", 25.0), f"{what} 'size_mm'", *TAG_SIZE_RANGE_MM))


def _fixture(doc, index: int) -> Fixture:
    what = f"fixture {index + 1}"
    mapping(doc, what)
    return Fixture(text(doc.get("name", what), f"{what} 'name'"), _pair(doc, "x", (0.0, 0.0)),
                   _pair(doc, "y", (0.0, 0.0)), number(doc.get("top_mm"), f"{what} 'top_mm'", 0.0, MAX_BOARD_MM))


def board_from_dict(doc: dict, name: str = DEFAULT_BOARD_NAME) -> BoardLayout:
    """A layout from its JSON document; raises ValueError when malformed."""
    mapping(doc, "a board layout")
    if doc.get("format") != BOARD_FORMAT or doc.get("version") not in BOARD_VERSIONS:
        raise ValueError(f'expected "format": "{BOARD_FORMAT}", "version": {BOARD_VERSION}')
    tags = tuple(_tag(t, i) for i, t in enumerate(array(doc.get("tags"), "'tags'")))
    if len(tags) < 3:
        raise ValueError("at least 3 tags are needed")
    if len({t.id for t in tags}) != len(tags):
        raise ValueError("tag ids must differ")
    fixtures = tuple(_fixture(f, i) for i, f in enumerate(array(doc.get("fixtures", []), "'fixtures'")))
    pitch = number(doc.get("grid_pitch", 50.0), "'grid_pitch'", *GRID_PITCH_RANGE_MM)
    grid_x, grid_y = _pair(doc, "grid_x", (-450.0, 450.0)), _pair(doc, "grid_y", (-175.0, 475.0))
    return BoardLayout(
        tags=tags, name=text(doc.get("name", name), "'name'"),
        tag_family=choice(doc.get("tag_family", "tagStandard41h12"), TAG_FAMILIES, "'tag_family'"),
        grid_x=grid_x, grid_y=grid_y, grid_pitch=pitch,
        extent_x=_pair(doc, "extent_x", (grid_x[0] - pitch, grid_x[1] + pitch)),
        extent_y=_pair(doc, "extent_y", grid_y), fixtures=fixtures,
    )


def board_to_dict(board: BoardLayout) -> dict:
    """The JSON document of a layout (what ``resources/boards/*.json`` hold)."""
    return {
        "format": BOARD_FORMAT, "version": BOARD_VERSION, "name": board.name, "tag_family": board.tag_family,
        "tags": [{"id": t.id, "x": t.x, "y": t.y, "z": t.z, "yaw_deg": math.degrees(t.yaw), "size_mm": t.size_mm}
                 for t in board.tags],
        "grid_pitch": board.grid_pitch, "grid_x": list(board.grid_x), "grid_y": list(board.grid_y),
        "extent_x": list(board.extent_x), "extent_y": list(board.extent_y),
        "fixtures": [{"name": f.name, "x": list(f.x), "y": list(f.y), "top_mm": f.top_mm} for f in board.fixtures],
    }


def load_board(name_or_path: str | Path) -> BoardLayout:
    """A board layout by shipped name (``rob550``) or from a JSON file; raises BadFileError naming the file."""
    path = board_path(name_or_path)
    try:
        return board_from_dict(read_json(path, MAX_FILE_BYTES, "board layout"), name=path.stem)
    except FileNotFoundError as error:
        raise BadFileError(f"board layout {path} does not exist; give a layout file or one of {board_names()}") \
            from error
    except (OSError, ValueError) as error:
        raise BadFileError(f"board layout {path} is not a valid layout ({error}); fix the file or choose another "
                           f"(shipped: {board_names()})") from error


DEFAULT_BOARD = load_board(DEFAULT_BOARD_NAME)
"""The lab's board, ``resources/boards/rob550.json``."""

"""The board: AprilTag positions and the 50 mm grid (world frame, mm, rad), shared by vision and simulation.

A tag lies flat on its ``z``; ``yaw`` 0 means its top edge faces +y. Its ``size_mm`` is the detection square
(the black-border edge). The grid's vertical lines lie at x multiples of 50 mm, its horizontal lines 25 mm off
the origin (y = −175, −125, …, 475). The default layout is the lab's; ``load_board`` reads another from JSON.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armlab.errors import BadFileError

BOARD_FORMAT = "armlab-board"
BOARD_VERSION = 1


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
class BoardLayout:
    """Known tags and the grid whose corners validate a calibration."""

    tags: tuple[TagSpec, ...]
    grid_x: tuple[float, float] = (-450.0, 450.0)
    grid_y: tuple[float, float] = (-175.0, 475.0)
    grid_pitch: float = 50.0
    extent_x: tuple[float, float] = field(default=(-500.0, 500.0))
    extent_y: tuple[float, float] = field(default=(-175.0, 475.0))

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


DEFAULT_BOARD = BoardLayout(
    tags=(
        TagSpec(1, -250.0, -25.0),
        TagSpec(2, 250.0, -25.0),
        TagSpec(3, 250.0, 275.0),
        TagSpec(4, -250.0, 275.0),
    )
)


def load_board(path: str | Path) -> BoardLayout:
    """A board layout from JSON ({"format": "armlab-board", "version": 1, "tags": [{id, x, y, z, yaw_deg,
    size_mm}], optional "grid_x", "grid_y", "grid_pitch"}); raises BadFileError naming the file."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
        if doc.get("format") != BOARD_FORMAT or doc.get("version") != BOARD_VERSION:
            raise ValueError(f'expected "format": "{BOARD_FORMAT}", "version": {BOARD_VERSION}')
        tags = tuple(
            TagSpec(int(t["id"]), float(t["x"]), float(t["y"]), float(t.get("z", 0.0)),
                    math.radians(float(t.get("yaw_deg", 0.0))), float(t.get("size_mm", 25.0)))
            for t in doc["tags"]
        )
        if len(tags) < 3:
            raise ValueError("at least 3 tags are needed")
        extra = {k: tuple(doc[k]) for k in ("grid_x", "grid_y") if k in doc}
        if "grid_pitch" in doc:
            extra["grid_pitch"] = float(doc["grid_pitch"])
        return BoardLayout(tags=tags, **extra)
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise BadFileError(f"board layout {path}: {error}; fix or remove the file") from error

"""Where each event puts its blocks: target slots and buffer spots on the board (world frame, mm).

A ``Slot`` is one place a block must end up: its centre, how many blocks lie under it, the size it takes and
the colour (None: any colour). Slots of one stack share (x, y) and rise by ``level``; slots of a line share y.
Buffer spots are where blocks in the way (pre-stacked tops, wrong blocks on a target) are set aside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.board import DEFAULT_BOARD, in_mount_area

RAINBOW = ("red", "orange", "yellow", "green", "blue", "purple")
REACH = (150.0, 330.0)
"""Radii (mm) between which buffer spots are offered."""
TAG_KEEP_OUT = 45.0
BUFFER_MIN_Y = -60.0
"""Buffer spots keep to y above this (mm), well inside the camera's view."""


@dataclass(frozen=True)
class Slot:
    """A target: centre (x, y) mm, ``level`` blocks below it, block ``size`` and ``color`` (None: any)."""

    x: float
    y: float
    size: str
    level: int = 0
    color: str | None = None

    @property
    def support_z(self) -> float:
        """Height (mm) of the surface the block rests on, for a stack of equal blocks."""
        return self.level * CUBE_EDGE_MM[self.size]


def rainbow(colors) -> list[str]:
    """The given colours in rainbow order (red first)."""
    return sorted(colors, key=RAINBOW.index)


def stack(x: float, y: float, size: str, colors) -> list[Slot]:
    """A stack at (x, y) of ``colors`` from the bottom up (None entries take any colour)."""
    return [Slot(x, y, size, level, color) for level, color in enumerate(colors)]


def line(y: float, x0: float, pitch: float, size: str, colors) -> list[Slot]:
    """A line along x at ``y``, starting at ``x0``, ``pitch`` mm apart, in the order of ``colors``."""
    return [Slot(x0 + i * pitch, y, size, 0, color) for i, color in enumerate(colors)]


SORT_LARGE = ((140.0, -55.0), (200.0, -65.0), (310.0, -70.0), (140.0, -125.0), (200.0, -130.0),
              (260.0, -125.0), (320.0, -130.0))
"""Spots in the negative half-plane, right of the arm, for large blocks (clear of tag 2 and the mount)."""
SORT_SMALL = tuple((-x, y) for x, y in SORT_LARGE)


def buffer_spots(keep_out=()) -> list[tuple[float, float]]:
    """Spots within reach on the board, off the tags and the arm's mount, away from ``keep_out`` (x, y, r)."""
    spots = []
    for radius in (180.0, 240.0, 290.0, 150.0):
        for k in range(-12, 13):
            angle = math.pi / 2 + k * 0.22
            x, y = radius * math.cos(angle), radius * math.sin(angle)
            if y < BUFFER_MIN_Y or in_mount_area(x, y, margin=30.0):
                continue
            if any(math.hypot(x - t.x, y - t.y) < TAG_KEEP_OUT for t in DEFAULT_BOARD.tags):
                continue
            if any(math.hypot(x - kx, y - ky) < kr + 30.0 for kx, ky, kr in keep_out):
                continue
            spots.append((x, y))
    return spots

"""The simulated board beside its layout (``armlab.board.BoardLayout`` holds the geometry: grid, extent, tags):
how the simulator draws it and the elevated tags that stand on pedestals (world frame, mm, BGR).

The board drawn is the layout's extent, as on the lab's boards, whose grey surface ends there (real frames show
its edges at y −175 and 475 mm and a few mm beyond the x = ±500 mm grid lines). Its grid lines are the
layout's grid continued across the extent, so a line may lie on the board's edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from armlab.board import BoardLayout, TagSpec
from armlab.hardware.sim.objects import SimObject, default_dims


@dataclass(frozen=True)
class BoardLook:
    """How the simulator draws a board: its surface, its grid lines ``line_width_mm`` wide and the arm's mount
    area (colours BGR)."""

    line_width_mm: float = 2.0
    line_bgr: tuple[int, int, int] = (45, 45, 45)
    board_bgr: tuple[int, int, int] = (120, 129, 125)
    """The lab's mid-grey board as real stations' cameras see it."""
    mount_bgr: tuple[int, int, int] = (40, 40, 40)


def _lines(start: float, pitch: float, span: tuple[float, float]) -> tuple[float, ...]:
    """``start`` + k·``pitch`` (mm) for every whole k that puts it within ``span``."""
    first = math.ceil((span[0] - start) / pitch - 1e-9)
    last = math.floor((span[1] - start) / pitch + 1e-9)
    return tuple(start + k * pitch for k in range(first, last + 1))


def vertical_lines(board: BoardLayout) -> tuple[float, ...]:
    """x (mm) of the board's grid lines parallel to y."""
    return _lines(board.grid_x[0], board.grid_pitch, board.extent_x)


def horizontal_lines(board: BoardLayout) -> tuple[float, ...]:
    """y (mm) of the board's grid lines parallel to x."""
    return _lines(board.grid_y[0], board.grid_pitch, board.extent_y)


ELEVATED_TAG_SPOTS = {
    5: (-475.0, -100.0, 150.0),
    6: (475.0, 400.0, 150.0),
    7: (-450.0, 425.0, 90.0),
    8: (450.0, -125.0, 60.0),
}
"""Default (x, y, height) mm of the optional elevated tags 5–8; all lie beyond the arm's 400 mm working radius."""
PEDESTAL_ID_BASE = 1000
"""A pedestal carrying tag n has object id PEDESTAL_ID_BASE + n."""


def elevated_tag(tag_id: int, x: float, y: float, height: float) -> tuple[TagSpec, SimObject]:
    """An elevated tag: the tag at ``height`` mm on the top face of a grey pedestal box centred at (x, y)."""
    dx, dy, _ = default_dims("pedestal")
    pedestal = SimObject(PEDESTAL_ID_BASE + tag_id, "pedestal", "gray", "large", x, y, 0.0, 0.0, (dx, dy, height))
    return TagSpec(tag_id, x, y, height), pedestal


def elevated_tags(spots: dict[int, tuple[float, float, float]] | None = None):
    """(tags, pedestals) for ``spots`` {tag id: (x, y, height) mm} (default ``ELEVATED_TAG_SPOTS``)."""
    pairs = [elevated_tag(i, *xyz) for i, xyz in sorted((spots or ELEVATED_TAG_SPOTS).items())]
    return tuple(t for t, _ in pairs), tuple(p for _, p in pairs)

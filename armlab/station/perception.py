"""The station's block perception: the detection settings and colour table in force, and the live block tracks.

One ``Perception`` per station serves everyone who detects blocks: the GUI's detection thread (``track``, and
``latest`` for the overlays: smoothed over frames, restarted on every new calibration) and the planner
(``detect``: one fresh, untracked detection per frame). The colour table is the one saved in the station's data
folder (``COLORS_FILE``) when there is one, else the shipped table; ``set_colors`` puts another in force and can
save it there for the next start.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.errors import ArmLabError
from armlab.vision.block_tracker import BlockTracker
from armlab.vision.blocks import DetectionConfig, Detections, detect_blocks
from armlab.vision.calibration import Calibration
from armlab.vision.colors import ColorTable, load_colors, save_colors

log = logging.getLogger(__name__)

COLORS_FILE = "colors.json"
"""The station's colour table, in its data folder (saved by the colour tuner; the shipped one when absent)."""


@dataclass(frozen=True)
class Tracked:
    """Smoothed detections of frame ``frame_number``, classified with the ColorTable ``colors``."""

    detections: Detections
    frame_number: int
    colors: ColorTable


class Perception:
    """Block detection for one station. ``calibration`` is called for the calibration in force; ``colors_path``
    is where the station's colour table is kept. Safe to use from several threads."""

    def __init__(self, calibration: Callable[[], Calibration | None], colors_path: str | Path,
                 board: BoardLayout = DEFAULT_BOARD):
        self.calibration = calibration
        self.colors_path = Path(colors_path)
        self.config = DetectionConfig(board=board)
        self.colors_note = "using the shipped colour table"
        self._tracker = BlockTracker()
        self._tracked_under: Calibration | None = None
        self._latest: Tracked | None = None
        self._lock = threading.Lock()

    @property
    def colors(self) -> ColorTable:
        """The colour table in force."""
        return self.config.colors

    def load_saved_colors(self) -> None:
        """Put the saved colour table in force if there is one; a bad file is reported in ``colors_note`` and the
        log, left as it is, and the shipped table stays in force."""
        if not self.colors_path.exists():
            return
        try:
            self.set_colors(load_colors(self.colors_path))
            self.colors_note = f"colour table {self.colors_path} loaded"
        except ArmLabError as error:
            self.colors_note = f"{error}; using the shipped colour table"
            log.warning("%s", self.colors_note)

    def set_colors(self, table: ColorTable, save: bool = False) -> None:
        """Classify with ``table`` from now on; with ``save``, first write it (atomically) to ``colors_path``."""
        if save:
            save_colors(self.colors_path, table)
        self.config = replace(self.config, colors=table)

    def detect(self, frame) -> Detections:
        """Blocks and distractors in ``frame`` (world frame, mm) with the settings in force; not tracked."""
        return detect_blocks(frame, self.calibration(), self.config)

    def track(self, frame) -> Tracked:
        """Detect in the newest live ``frame`` and update the tracks with it (they start afresh when the
        calibration changed); the result is also ``latest()``."""
        config, calibration = self.config, self.calibration()
        found = detect_blocks(frame, calibration, config)
        with self._lock:
            if calibration is not self._tracked_under:
                self._tracker.reset()
                self._tracked_under = calibration
            self._latest = Tracked(self._tracker.update(found), frame.frame_number, config.colors)
            return self._latest

    def latest(self) -> Tracked | None:
        """The newest tracked detections (None before the first)."""
        return self._latest

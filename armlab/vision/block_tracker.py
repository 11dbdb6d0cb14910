"""Steadier detections over a live stream: smoothed positions and yaws, class decisions with hysteresis.

``BlockTracker.update(detections)`` matches each new block to the nearest track of the previous frames (within
``match_mm`` in x, y and z), moves the track's position and yaw a share ``alpha`` of the way toward the new
measurement (yaw on the circle of period π/2), and keeps its colour, size and stack level until another value
has been seen in ``switch_frames`` consecutive frames. A block that jumps more than ``match_mm`` starts a new
track (it was moved); tracks unseen for ``max_missed`` frames are dropped. Only blocks seen in the current frame
are returned; distractors pass through unchanged. Not thread-safe: one tracker per camera thread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from armlab.vision.blocks import Block, Detections


@dataclass
class _Track:
    block: Block
    pending: dict = field(default_factory=dict)
    missed: int = 0


def _blend_yaw(old: float, new: float, alpha: float) -> float:
    """Move yaw ``old`` a share ``alpha`` toward ``new`` (rad) on the circle of period π/2; result in
    (−π/4, π/4]."""
    delta = (new - old + math.pi / 4) % (math.pi / 2) - math.pi / 4
    return -((-(old + alpha * delta) + math.pi / 4) % (math.pi / 2) - math.pi / 4)


class BlockTracker:
    """Smooths successive ``Detections`` of a scene (mm, rad)."""

    def __init__(self, alpha: float = 0.4, switch_frames: int = 3, match_mm: float = 12.0, max_missed: int = 5):
        self.alpha, self.switch_frames, self.match_mm, self.max_missed = alpha, switch_frames, match_mm, max_missed
        self._tracks: list[_Track] = []

    def reset(self) -> None:
        self._tracks = []

    def update(self, detections: Detections) -> Detections:
        """The smoothed detections of the newest frame."""
        free = list(range(len(self._tracks)))
        seen, out = set(), []
        for block in detections.blocks:
            index = self._nearest(block, free)
            if index is None:
                track = _Track(block)
                self._tracks.append(track)
            else:
                free.remove(index)
                track = self._tracks[index]
                track.block = self._merge(track, block)
                track.missed = 0
            seen.add(id(track))
            out.append(track.block)
        for track in self._tracks:
            if id(track) not in seen:
                track.missed += 1
        self._tracks = [t for t in self._tracks if t.missed <= self.max_missed]
        return Detections(tuple(out), detections.distractors)

    def _nearest(self, block: Block, candidates: list[int]) -> int | None:
        best, best_d = None, self.match_mm
        for i in candidates:
            b = self._tracks[i].block
            d = math.dist((b.x, b.y, b.z), (block.x, block.y, block.z))
            if d < best_d:
                best, best_d = i, d
        return best

    def _merge(self, track: _Track, new: Block) -> Block:
        old, a = track.block, self.alpha
        classes = {}
        for name in ("color", "size", "stack_level"):
            current, seen = getattr(old, name), getattr(new, name)
            if seen == current:
                track.pending.pop(name, None)
                continue
            value, count = track.pending.get(name, (seen, 0))
            count = count + 1 if value == seen else 1
            track.pending[name] = (seen, count)
            if count >= self.switch_frames:
                classes[name] = seen
                track.pending.pop(name)
        position = (1 - a) * np.array([old.x, old.y, old.z]) + a * np.array([new.x, new.y, new.z])
        return replace(
            old, x=float(position[0]), y=float(position[1]), z=float(position[2]),
            yaw=float(_blend_yaw(old.yaw, new.yaw, a)), edge_mm=(1 - a) * old.edge_mm + a * new.edge_mm,
            confidence=(1 - a) * old.confidence + a * new.confidence, **classes,
        )

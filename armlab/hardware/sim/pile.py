"""A pile held by its base block: how the tip accelerates over simulated time, whether the part of the pile above
each block stays on it, and the small offsets with which a block comes to rest on another (world frame, mm, s,
rad).

A pile stays together while, at every level, the line from the centre of mass of what lies above that level
along the effective gravity (gravity less the tip's acceleration, seen in the pile's own frame) meets the level
inside the hull of its contacts. For a straight pile of width w and height h above the level that is a
horizontal acceleration below g·(w/2)/(h/2) and a tilt below atan((w/2)/(h/2)).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from armlab.hardware.sim.objects import SimObject
from armlab.hardware.sim.polygons import inside_depth, polygon_centroid
from armlab.hardware.sim.support import contact_hull

GRAVITY_MM_S2 = 9810.0
SAMPLE_S = 0.03
"""The tip's positions are sampled at least this far apart in simulated time (s) ..."""
SAMPLES = 5
"""... and its acceleration is the curvature of a quadratic fitted to this many of the latest samples."""
LEVEL_MM = 1.0
"""Objects whose bottom and top are this close (mm) touch."""
STACKING_SIGMA_MM = 1.0
"""A block set on another comes to rest off where it was let go by a normal offset of this σ per axis (mm) ..."""
STACKING_LIMIT_MM = 3.0
"""... at most this much per axis (mm) ..."""
STACKING_SIGMA_YAW = np.radians(0.7)
"""... and turned by a normal angle of this σ (rad) ..."""
STACKING_LIMIT_YAW = np.radians(2.0)
"""... at most this much (rad)."""


class TipMotion:
    """The tip's acceleration (world mm/s²) from its positions over simulated time."""

    def __init__(self):
        self._times: deque[float] = deque(maxlen=SAMPLES)
        self._points: deque[np.ndarray] = deque(maxlen=SAMPLES)

    def restart(self) -> None:
        """Forget the positions so far (the load, and so the arm's sag, has just changed)."""
        self._times.clear()
        self._points.clear()

    def add(self, now: float, tip: np.ndarray) -> None:
        """Record the tip at world position ``tip`` (mm) at simulated time ``now`` (s)."""
        if self._times and now - self._times[-1] < SAMPLE_S:
            return
        self._times.append(float(now))
        self._points.append(np.array(tip[:3], dtype=float))

    def acceleration(self) -> np.ndarray:
        """The tip's acceleration (3-vector, mm/s²); zero until ``SAMPLES`` positions are known."""
        if len(self._times) < SAMPLES:
            return np.zeros(3)
        t = np.array(self._times) - self._times[-1]
        basis = np.column_stack([np.ones_like(t), t, t * t])
        coefficients = np.linalg.lstsq(basis, np.array(self._points), rcond=None)[0]
        return 2.0 * coefficients[2]


@dataclass(frozen=True)
class PileFailure:
    """The part of a pile that falls: the ids of the objects above ``level`` (world z, mm), which tip over
    ``pivot`` (x, y mm, on the edge of their contacts) toward ``direction`` (a horizontal unit 2-vector)."""

    ids: tuple[int, ...]
    level: float
    pivot: np.ndarray
    direction: np.ndarray


def pile_failure(pile: list[SimObject], ground: list[SimObject], down: np.ndarray) -> PileFailure | None:
    """The lowest level at which the objects of ``pile`` (moving together) above it do not stay on what is below
    it, with the effective gravity along ``down`` (any length, in the frame the pile's poses are given in);
    ``ground`` are the objects under the pile that stay put. None when the whole pile stays."""
    below_all = [*pile, *ground]
    levels = sorted({round(o.bottom, 1) for o in pile if any(abs(s.top - o.bottom) < LEVEL_MM for s in below_all)})
    for level in levels:
        upper = [o for o in pile if o.bottom > level - LEVEL_MM]
        resting = [o for o in upper if abs(o.bottom - level) < LEVEL_MM]
        supporters = [o for o in below_all if o not in upper and abs(o.top - level) < LEVEL_MM]
        hull = contact_hull(resting, supporters)
        centre = _centre_of_mass(upper)
        if hull is None:
            return _falling(upper, level, centre[:2], np.mean([[s.x, s.y] for s in supporters], axis=0), down)
        if down[2] >= 0.0:
            return _falling(upper, level, hull.mean(axis=0), polygon_centroid(hull), down)
        landing = centre[:2] + down[:2] * (centre[2] - level) / -down[2]
        if inside_depth(hull, landing) < 0.0:
            return _falling(upper, level, landing, polygon_centroid(hull), down, hull)
    return None


def stacking_offset(rng: np.random.Generator) -> tuple[float, float, float]:
    """A random (dx, dy mm, dyaw rad) with which a block set down on another comes to rest."""
    dx, dy = np.clip(rng.normal(0.0, STACKING_SIGMA_MM, 2), -STACKING_LIMIT_MM, STACKING_LIMIT_MM)
    dyaw = float(np.clip(rng.normal(0.0, STACKING_SIGMA_YAW), -STACKING_LIMIT_YAW, STACKING_LIMIT_YAW))
    return float(dx), float(dy), dyaw


def _centre_of_mass(objects: list[SimObject]) -> np.ndarray:
    """The centre of mass (world mm) of upright ``objects``, each taken at the middle of its bounding height."""
    masses = np.array([o.mass() for o in objects])
    centres = np.array([[o.x, o.y, (o.bottom + o.top) / 2.0] for o in objects])
    return masses @ centres / masses.sum()


def _falling(upper: list[SimObject], level: float, towards: np.ndarray, support_centre: np.ndarray,
             down: np.ndarray, hull: np.ndarray | None = None) -> PileFailure:
    """``upper`` falling from ``level``, away from ``support_centre`` toward ``towards`` (or along ``down``
    when the two coincide), over the edge of ``hull`` (at ``support_centre`` when there is none)."""
    direction = np.asarray(towards, float) - support_centre
    if np.linalg.norm(direction) < 1e-6:
        direction = down[:2] if np.linalg.norm(down[:2]) > 1e-6 else np.array([1.0, 0.0])
    direction = direction / np.linalg.norm(direction)
    pivot = support_centre if hull is None else support_centre + direction * float(np.max(
        (hull - support_centre) @ direction))
    return PileFailure(tuple(o.id for o in upper), level, pivot, direction)

"""The arm's systematic tip error over the board, learned from where placed blocks land (world frame, mm).

The tip error e(p) (where the tip really is − where it was sent, in x and y) comes from joint offsets, link sag
and the camera-to-arm registration, so it is smooth over the workspace. It is modelled in the polar frame of
the waist axis, at radius r and height h of the tip (both in units of ``RADIUS_UNIT``) with radial and
tangential unit vectors u_r and u_t:

    e(p) = (a + b·r + c·h)·u_r + (d + k·r)·u_t + (f, g)

linear in the seven parameters θ = (a, b, c, d, k, f, g) (mm): a waist offset turns the tip tangentially in
proportion to the radius; shoulder and elbow offsets and sag turn the arm in its vertical plane, which moves
the tip radially by an amount that grows with its height; the registration shifts it.

One placement tells the error at both ends. The tip was sent to c₁ to grasp a block seen at b, so it closed at
c₁ + e(b); the fingers centre the block along the finger axis, and along the pad axis P₁ (across the fingers,
horizontal) the block stays where it was, at s = (b − c₁ − e(b))·P₁ from the tip. Sent to c₂ to place, the
block lands at L = c₂ + e(t) + s·P₂, so

    L − c₂ − ((b − c₁)·P₁)·P₂ = e(t) − (e(b)·P₁)·P₂

is linear in θ. The fit is a ridge regression (prior ``PRIOR_MM`` per parameter), so one placement already
gives a sensible correction and many pin it down; samples the model cannot explain are dropped as outliers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

RADIUS_UNIT = 300.0
"""Radius and height (mm) at which the r- and h-proportional terms equal their parameter."""
PARAMETERS = 7
PRIOR_MM = 10.0
"""Prior spread (mm) of each parameter: the size of error an uncalibrated RX200 shows."""
NOISE_MM = 1.5
"""Spread (mm) of a landing measured by the camera, grasp and release included."""
OUTLIER_MM = 12.0
"""A sample whose landing the fitted model misses by more than this (mm) is dropped (a block that slid)."""
RIDGE = (NOISE_MM / PRIOR_MM) ** 2
CAP_MM = 25.0
"""Largest correction applied (mm)."""


def _basis(x: float, y: float, z: float) -> np.ndarray:
    """2 × 7 matrix M with e(x, y, z) = M·θ for a tip at (x, y, z) mm."""
    r = math.hypot(x, y)
    ur = np.array([x, y]) / r if r > 1e-6 else np.array([1.0, 0.0])
    ut = np.array([-ur[1], ur[0]])
    rn, hn = r / RADIUS_UNIT, z / RADIUS_UNIT
    return np.column_stack([ur, rn * ur, hn * ur, ut, rn * ut, (1.0, 0.0), (0.0, 1.0)])


@dataclass(frozen=True)
class Sample:
    """One placement: the tip sent to ``sent`` (x, y, z mm) with pad axis ``pad_place``, the block landing at
    ``landed`` (x, y); picked up from ``seen`` (x, y) with the tip sent to ``grasp`` (x, y, z) and pad axis
    ``pad_pick`` (None when the block was not picked by the planner: then it is taken as centred)."""

    sent: np.ndarray
    landed: np.ndarray
    pad_place: np.ndarray
    seen: np.ndarray | None = None
    grasp: np.ndarray | None = None
    pad_pick: np.ndarray | None = None

    def equations(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, y): two rows of A·θ = y."""
        A = _basis(*self.sent)
        y = self.landed - self.sent[:2]
        if self.seen is not None:
            A = A - np.outer(self.pad_place, self.pad_pick @ _basis(*self.seen, self.grasp[2]))
            y = y - float((self.seen - self.grasp[:2]) @ self.pad_pick) * self.pad_place
        return A, y


@dataclass
class Correction:
    """The fitted tip-error model; ``command`` turns a target into where to send the tip."""

    samples: list[Sample] = field(default_factory=list)
    theta: np.ndarray = field(default_factory=lambda: np.zeros(PARAMETERS))

    def error_at(self, x: float, y: float, z: float) -> np.ndarray:
        """Expected tip error (mm, x and y) for a tip at (x, y, z) mm, capped at ``CAP_MM``."""
        error = _basis(x, y, z) @ self.theta
        norm = float(np.linalg.norm(error))
        return error * (CAP_MM / norm) if norm > CAP_MM else error

    def command(self, x: float, y: float, z: float) -> tuple[float, float]:
        """Where to send the tip in x and y (mm) so that it arrives at (x, y) at height z."""
        ex, ey = self.error_at(x, y, z)
        return x - ex, y - ey

    def uncertainty_mm(self, x: float, y: float, z: float) -> float:
        """Spread (mm, root of the summed x and y variances) of the error expected at (x, y, z) mm."""
        M = _basis(x, y, z)
        return math.sqrt(float(np.trace(M @ self._covariance() @ M.T)))

    def _covariance(self) -> np.ndarray:
        """Posterior covariance (mm²) of θ."""
        A = self._design()[0]
        return NOISE_MM**2 * np.linalg.inv(A.T @ A + RIDGE * np.eye(PARAMETERS))

    def _design(self) -> tuple[np.ndarray, np.ndarray]:
        rows = [s.equations() for s in self.samples]
        if not rows:
            return np.zeros((0, PARAMETERS)), np.zeros(0)
        return np.vstack([a for a, _ in rows]), np.concatenate([b for _, b in rows])

    def learn(self, sample: Sample, measured: bool = False) -> None:
        """Add a placement and refit; a sample the model misses by more than ``OUTLIER_MM`` is dropped, unless
        it was ``measured``: set down to show an error the model has not seen."""
        A, y = sample.equations()
        if self.samples and not measured and float(np.linalg.norm(A @ self.theta - y)) > OUTLIER_MM:
            return
        self.samples.append(sample)
        A, y = self._design()
        self.theta = np.linalg.solve(A.T @ A + RIDGE * np.eye(PARAMETERS), A.T @ y)


def pad_axis(T_world_tip: np.ndarray) -> np.ndarray:
    """Unit horizontal direction across the fingers (the tip's z axis seen from above) of a tip pose."""
    z = T_world_tip[:2, 2]
    norm = float(np.linalg.norm(z))
    if norm < 1e-6:  # gripper horizontal with fingers one above the other: use the approach direction
        z = T_world_tip[:2, 0]
        norm = float(np.linalg.norm(z))
    return z / norm

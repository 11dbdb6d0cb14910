"""Dynamixel motion profiles as piecewise constant-acceleration segments (counts, counts/s, counts/s², s).

``time_based`` plans what Drive Mode bit 2 selects (Profile Velocity = total time, Profile Acceleration =
acceleration time); ``velocity_based`` plans the trapezoid from a velocity limit and an acceleration limit.
Both start from the present position and velocity, so a goal that arrives mid-move re-plans smoothly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TRAPEZOIDAL = 0x30
TRIANGULAR = 0x20
RECTANGULAR = 0x10
STEP = 0x00
"""Profile types as Moving Status (123) bits 4-5 report them."""


@dataclass(frozen=True)
class Segment:
    """Constant acceleration ``a`` for ``duration`` s, starting at position ``x`` with velocity ``v``."""

    duration: float
    x: float
    v: float
    a: float

    def at(self, tau: float) -> tuple[float, float]:
        """Position and velocity ``tau`` s into the segment."""
        return self.x + self.v * tau + 0.5 * self.a * tau * tau, self.v + self.a * tau


class Profile:
    """A planned move starting at time ``t0`` (s) and ending at rest on ``goal`` (counts)."""

    def __init__(self, t0: float, goal: float, segments: list[Segment], kind: int):
        self.t0 = t0
        self.goal = goal
        self.segments = [s for s in segments if s.duration > 0]
        self.kind = kind
        self.end = t0 + sum(s.duration for s in self.segments)

    def state(self, t: float) -> tuple[float, float, float]:
        """Position, velocity and acceleration at time ``t``; at rest on the goal once the profile ends."""
        tau = t - self.t0
        for seg in self.segments:
            if tau < seg.duration:
                x, v = seg.at(max(tau, 0.0))
                return x, v, seg.a
            tau -= seg.duration
        return self.goal, 0.0, 0.0


def _chain(x: float, v: float, phases: list[tuple[float, float]]) -> list[Segment]:
    """Segments for consecutive (duration, acceleration) phases starting at position x, velocity v."""
    segments = []
    for duration, a in phases:
        seg = Segment(duration, x, v, a)
        segments.append(seg)
        x, v = seg.at(duration)
    return segments


def time_based(t0: float, x0: float, v0: float, goal: float, total: float, accel: float) -> Profile:
    """Move from (x0, v0) to rest at ``goal`` in exactly ``total`` s, accelerating and decelerating for ``accel``.

    ``total`` must be positive. ``accel`` is clamped to half of ``total``; ``accel`` = 0 gives a rectangular
    profile (velocity jumps). Already resting on the goal gives an empty profile.
    The cruise velocity solves goal − x0 = v0·ta/2 + vp·(total − ta).
    """
    if goal == x0 and v0 == 0.0:
        return Profile(t0, goal, [], STEP)
    ta = min(max(accel, 0.0), total / 2.0)
    vp = (goal - x0 - v0 * ta / 2.0) / (total - ta)
    if ta == 0.0:
        return Profile(t0, goal, [Segment(total, x0, vp, 0.0)], RECTANGULAR)
    phases = [(ta, (vp - v0) / ta), (total - 2.0 * ta, 0.0), (ta, -vp / ta)]
    return Profile(t0, goal, _chain(x0, v0, phases), TRAPEZOIDAL)


def velocity_based(t0: float, x0: float, v0: float, goal: float, vmax: float, amax: float) -> Profile:
    """Fastest move from (x0, v0) to rest at ``goal`` with |v| ≤ ``vmax`` and |a| ≤ ``amax`` (math.inf allowed).

    A start velocity pointing away from the goal, or too fast to stop before it, first brakes to rest and then
    plans again from there.
    """
    distance = goal - x0
    if distance == 0.0 and v0 == 0.0:
        return Profile(t0, goal, [], STEP)
    direction = 1.0 if distance > 0 or (distance == 0.0 and v0 < 0) else -1.0
    d, u0 = abs(distance), v0 * direction
    stopping = 0.0 if math.isinf(amax) else u0 * u0 / (2.0 * amax)
    if u0 < 0.0 or stopping > d:
        if math.isinf(amax):
            return velocity_based(t0, x0, 0.0, goal, vmax, amax)
        brake = Segment(abs(v0) / amax, x0, v0, -math.copysign(amax, v0))
        x1, _ = brake.at(brake.duration)
        rest = velocity_based(t0 + brake.duration, x1, 0.0, goal, vmax, amax)
        return Profile(t0, goal, [brake, *rest.segments], rest.kind)
    if math.isinf(amax):
        cruise = Segment(d / vmax, x0, direction * vmax, 0.0)
        return Profile(t0, goal, [cruise], RECTANGULAR)
    vp = min(vmax, math.sqrt((2.0 * amax * d + u0 * u0) / 2.0))
    t1 = abs(vp - u0) / amax
    d1 = (vp + u0) / 2.0 * t1
    t3 = vp / amax
    d2 = max(d - d1 - vp * t3 / 2.0, 0.0)
    t2 = d2 / vp if vp > 0 else 0.0
    a1 = math.copysign(amax, vp - u0) * direction
    phases = [(t1, a1), (t2, 0.0), (t3, -amax * direction)]
    kind = TRAPEZOIDAL if t2 > 0 else TRIANGULAR
    return Profile(t0, goal, _chain(x0, v0, phases), kind)

"""Travel routes that keep the tip and what it carries clear of what stands on the board (world frame, mm, rad).

The driver moves every joint on one time profile, so a move between two joint poses follows the straight line
between them in joint space. ``obstruction`` samples that line and reports the first thing seen that the tip
would hit; ``self_collision_on_way``, what of the arm would run into its own base or shoulder. The ways round:
``rise_first`` goes straight up to the goal's height (or over what is in the way, then across and down onto the
goal); ``hub_route`` draws in toward the waist axis at the present height, turns the waist there, rises to the
height of the goal, then goes out to it level.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.kinematics.collision import self_collision
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.ik import solve_ik
from armlab.kinematics.pose import approach_angles

PASS_BY_MM = 55.0
"""The tip passes this far (mm, horizontally) from the centre of a block or object to miss it with open fingers."""
PASS_OVER_MM = 10.0
"""The tip (or the bottom of what it holds) passes this far (mm) above anything it goes over."""
CLOSER_MM = 20.0
"""A move starting beside something (below its top) may pass this much closer to it than it is there (mm):
leaving it or swinging past it, not sweeping into it."""
END_CLOSER_MM = 5.0
"""A move ending beside something (below its top) may pass this much closer to it than it ends (mm): coming
down beside it, not sweeping in on the way (a held block reaches 27 mm from the tip)."""
WAY_SAMPLES = 16
"""Points along a move (its ends included) at which the arm is checked against what stands on the board and
against itself."""
HUB_RADIUS_MM = 110.0
"""Distance from the waist axis (mm) at which the tip turns round: inside every block and tower."""
TILT_STEP = math.radians(18.0)
"""Pitch step (rad) by which a route pose tilts up when the pitch it keeps is out of reach."""


def way_poses(q_from, q_to) -> list[np.ndarray]:
    """The joint poses (rad) strictly between ``q_from`` and ``q_to`` at which a move between them is checked."""
    q_from, q_to = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    return [q_from + s * (q_to - q_from) for s in np.linspace(0.0, 1.0, WAY_SAMPLES)[1:-1]]


def self_collision_on_way(q_from, q_to) -> str | None:
    """What of the arm would run into its own base or shoulder (``collision``) at ``q_to`` or on the joint-space
    move there from ``q_from`` (rad), e.g. "at the goal, the tip would be inside the arm's base"; None when it
    keeps clear. From a pose that already runs into it (one the arm was left in by hand) only the goal counts,
    so the arm can always be moved out."""
    problem = self_collision(q_to)
    if problem:
        return f"at the goal, {problem}"
    if self_collision(q_from) is None:
        for q in way_poses(q_from, q_to):
            problem = self_collision(q)
            if problem:
                return f"on the way, {problem}"
    return None


def obstruction(q_from, q_to, things, hanging_mm: float = 0.0):
    """The first of ``things`` (anything with x, y and top z, mm) that the tip, with ``hanging_mm`` of block
    below it, would hit on the joint-space move from ``q_from`` to ``q_to`` (rad); None when the way is clear.
    Where the move starts below the top of something, it may come up to ``CLOSER_MM`` nearer to it than it
    starts, and where it ends below its top, up to ``END_CLOSER_MM`` nearer than it ends: leaving it, swinging
    past it or coming down beside it is allowed, sweeping into it is not; a move that ends over a thing
    (setting a block on it) never counts it."""

    def below_top(tip, thing) -> bool:
        return tip[2] - hanging_mm < thing.z + PASS_OVER_MM

    def distance(tip, thing) -> float:
        return math.hypot(tip[0] - thing.x, tip[1] - thing.y)

    def reach(thing) -> float:
        ends = [distance(p, thing) - closer for p, closer in ((start, CLOSER_MM), (end, END_CLOSER_MM))
                if below_top(p, thing)]
        return min([PASS_BY_MM, *ends])

    q_from, q_to = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    start, end = fk_pox(q_from)[:3, 3], fk_pox(q_to)[:3, 3]
    ahead = [(thing, reach(thing)) for thing in things]
    for q in way_poses(q_from, q_to):
        tip = fk_pox(q)[:3, 3]
        for thing, radius in ahead:
            if below_top(tip, thing) and distance(tip, thing) < radius:
                return thing
    return None


def rise_first(current, goal, clear_z: float | None = None) -> list[np.ndarray]:
    """Joint poses (rad) from ``current`` to just before ``goal``: straight up to the goal's height, or to
    ``clear_z`` (mm, over what is in the way) when that is higher, and then across to above the goal (each left
    out when not reachable or not needed)."""
    T, T_goal = fk_pox(np.asarray(current, dtype=float)), fk_pox(goal)
    height = max(T_goal[2, 3], -math.inf if clear_z is None else clear_z)
    route = []
    if height > T[2, 3] + 10.0:
        risen = reach_tilting((T[0, 3], T[1, 3], height), T, current)
        route += [] if risen is None else [risen]
    if height > T_goal[2, 3] + 1.0:
        above = reach_tilting((T_goal[0, 3], T_goal[1, 3], height), T_goal, route[-1] if route else current)
        route += [] if above is None else [above]
    return route


def hub_route(current, goal) -> list[np.ndarray]:
    """Joint poses (rad) from ``current`` round by the hub to just before ``goal``: drawn in, turned, risen
    (each left out when no pitch reaches it)."""
    current = np.asarray(current, dtype=float)
    route = []
    T = fk_pox(current)
    start = T[:3, 3]
    r = math.hypot(start[0], start[1])
    if r > HUB_RADIUS_MM + 10.0:
        inward = reach_tilting((start[0] * HUB_RADIUS_MM / r, start[1] * HUB_RADIUS_MM / r, start[2]), T, current)
        if inward is not None:
            route.append(inward)
    turned = np.array(route[-1] if route else current, dtype=float)
    turned[0] = goal[0]
    route.append(turned)
    T_goal = fk_pox(goal)
    end = T_goal[:3, 3]
    if end[2] > fk_pox(turned)[2, 3] + 10.0:
        heading = math.atan2(end[1], end[0])
        risen = reach_tilting((HUB_RADIUS_MM * math.cos(heading), HUB_RADIUS_MM * math.sin(heading), end[2]),
                              T_goal, turned)
        if risen is not None:
            route.append(risen)
    return route


def reach_tilting(point, T_like, current) -> np.ndarray | None:
    """Joint angles (rad) putting the tip at ``point`` (mm) with the pitch and roll of the pose ``T_like``, or
    tilted up from it in steps toward horizontal; None when no pitch reaches."""
    pitch, roll = approach_angles(T_like)
    for tilt in np.arange(pitch, -1e-9, -TILT_STEP):
        solution = solve_ik(point, float(tilt), roll, current=current)
        if solution.ok:
            return solution.best
    return None

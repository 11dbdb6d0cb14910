"""Analytic inverse kinematics of the RX200 (world frame, mm, rad).

A 5-DOF arm can place its tip at a position with a chosen approach **pitch** (gripper axis below horizontal,
π/2 = straight down) and wrist **roll**, both measured as ``pose.approach_angles`` defines them. The waist
either faces the target or turns half a turn away and reaches back over the base; for each, the shoulder and
elbow form a planar two-link chain (elbow up or down) to the wrist centre. That gives up to four solutions;
those inside the joint limits, clear of the arm's own base and shoulder (``collision``) and, by default, with the
tip and joints above the board are returned, nearest to the current configuration first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.errors import UnreachableError
from armlab.kinematics.arm_plane import arm_plane
from armlab.kinematics.collision import self_collision
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.geometry import (
    FOREARM,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    RX200,
    UPPER_ARM,
    UPPER_ARM_ANGLE,
    WRIST_TO_TIP,
    ArmGeometry,
)
from armlab.kinematics.transforms import wrap_angle

_ON_AXIS_MM = 1e-6
_LOWER = tuple(float(a) for a in JOINT_LOWER)
_UPPER = tuple(float(a) for a in JOINT_UPPER)
_REACH_SLACK = 1e-12
SOLUTION_TOLERANCE_MM = 1.0
"""Farthest (mm) FK may put a solution's tip from its target for the solution to be given as an answer."""


@dataclass(frozen=True)
class IKResult:
    """IK outcome: ``solutions`` (5 joint angles each, nearest to ``current`` first) or why there is none.

    ``note`` carries a remark on a degenerate target (a tip on the waist axis keeps the current waist).
    """

    solutions: tuple[np.ndarray, ...]
    reason: str = ""
    note: str = ""

    @property
    def ok(self) -> bool:
        return bool(self.solutions)

    @property
    def best(self) -> np.ndarray:
        """The solution nearest to the current configuration; raises if there is none."""
        if not self.solutions:
            raise UnreachableError(self.reason)
        return self.solutions[0]


def _planar_two_link(x: float, z: float) -> tuple[list[tuple[float, float]], float]:
    """Shoulder and elbow angles placing the wrist axis at (x, z) mm from the shoulder in the arm plane.

    x is forward along the arm's heading, z up. Returns the (q2, q3) pairs (elbow up first) and the cosine of
    the inner elbow angle, whose magnitude above 1 says how far out of reach the wrist is.
    """
    dist_sq = x * x + z * z
    cos_t2 = (dist_sq - UPPER_ARM**2 - FOREARM**2) / (2.0 * UPPER_ARM * FOREARM)
    if abs(cos_t2) > 1.0 + _REACH_SLACK:
        return [], cos_t2
    cos_t2 = max(-1.0, min(1.0, cos_t2))
    sin_abs = math.sqrt(1.0 - cos_t2 * cos_t2)
    pairs = []
    for sin_t2 in (-sin_abs, sin_abs) if sin_abs > 0.0 else (0.0,):
        t2 = math.atan2(sin_t2, cos_t2)
        t1 = math.atan2(z, x) - math.atan2(FOREARM * sin_t2, UPPER_ARM + FOREARM * cos_t2)
        pairs.append((UPPER_ARM_ANGLE - t1, -t2 - UPPER_ARM_ANGLE))
    return pairs, cos_t2


def _links_above(q, floor_z: float, geometry: ArmGeometry) -> bool:
    """True when the elbow and wrist axes (world z) stay above ``floor_z`` (mm) at joint angles ``q`` (rad)."""
    plane = arm_plane(q, geometry)
    return plane.elbow[1] >= floor_z and plane.wrist[1] >= floor_z


def solve_ik(
    position,
    pitch: float,
    roll: float = 0.0,
    current=None,
    geometry: ArmGeometry = RX200,
    floor_z: float | None = 0.0,
) -> IKResult:
    """All joint solutions placing the tip at ``position`` (world, mm) with approach ``pitch`` and ``roll``.

    ``current`` (rad, default home) orders the solutions and fixes the waist for a target on the waist axis.
    ``floor_z`` (mm) rejects targets and solutions whose tip, elbow or wrist would go below it; None
    disables that check. Solutions that would run the arm into its own base or shoulder are always dropped.
    Never raises: an unreachable target gives an empty result with the reason.
    """
    current = (0.0,) * 5 if current is None else tuple(float(a) for a in current)
    x = float(position[0]) - geometry.base_offset[0]
    y = float(position[1]) - geometry.base_offset[1]
    z = float(position[2])
    if not all(math.isfinite(v) for v in (x, y, z, pitch, roll)):
        return IKResult((), reason="target or angles are not finite numbers")
    if floor_z is not None and z < floor_z:
        return IKResult((), reason=f"target z = {z:.1f} mm is below the board (z ≥ {floor_z:.1f} mm)")

    radius = math.hypot(x, y)
    note = ""
    if radius < _ON_AXIS_MM:
        heading = math.pi / 2 + current[0]
        note = "target on the waist axis: waist kept at its current angle"
    else:
        heading = math.atan2(y, x)

    shoulder_z = geometry.shoulder_height
    candidates = []
    worst_cos = 0.0
    limit_hits = set()
    below_floor = False
    collisions = set()
    for flip in (False, True):
        waist = heading + (math.pi / 2 if flip else -math.pi / 2)
        radial = -radius if flip else radius
        s = math.pi - pitch if flip else pitch
        wrist_roll = roll + math.pi if flip else roll
        wrist_x = radial - WRIST_TO_TIP * math.cos(s)
        wrist_z = z + WRIST_TO_TIP * math.sin(s) - shoulder_z
        pairs, cos_t2 = _planar_two_link(wrist_x, wrist_z)
        if abs(cos_t2) > abs(worst_cos):
            worst_cos = cos_t2
        for q2, q3 in pairs:
            q = (wrap_angle(waist), wrap_angle(q2), wrap_angle(q3), wrap_angle(s - q2 - q3), wrap_angle(wrist_roll))
            limits = zip(JOINT_NAMES, q, _LOWER, _UPPER, strict=True)
            outside = [name for name, a, lo, hi in limits if not lo <= a <= hi]
            if outside:
                limit_hits.update(outside)
                continue
            if floor_z is not None and not _links_above(q, floor_z, geometry):
                below_floor = True
                continue
            collision = self_collision(q, geometry)
            if collision:
                collisions.add(collision)
                continue
            candidates.append(q)

    if candidates:
        candidates.sort(key=lambda q: sum((a - b) ** 2 for a, b in zip(q, current, strict=True)))
        return IKResult(tuple(np.array(q) for q in candidates), note=note)
    if limit_hits or below_floor or collisions:
        problems = sorted(collisions)
        if limit_hits:
            problems.append("outside the joint limits of " + ", ".join(sorted(limit_hits)))
        if below_floor:
            problems.append("the elbow or wrist would hit the board")
        return IKResult((), reason="no solution: " + "; ".join(problems), note=note)
    side = "far" if worst_cos > 0 else "close to the shoulder"
    return IKResult(
        (),
        reason=f"out of reach: the wrist centre would be too {side} for the arm "
        f"at ({position[0]:.1f}, {position[1]:.1f}, {position[2]:.1f}) mm with pitch {math.degrees(pitch):.1f}°",
        note=note,
    )


def check_solution(q, position, geometry: ArmGeometry = RX200) -> None:
    """Raise UnreachableError unless FK puts the tip of ``q`` (rad) within ``SOLUTION_TOLERANCE_MM`` of
    ``position`` (world, mm): the last check before a solution is given as an answer."""
    miss = float(np.linalg.norm(fk_pox(q, geometry)[:3, 3] - np.asarray(position, dtype=float)))
    if not miss <= SOLUTION_TOLERANCE_MM:
        joints = ", ".join(f"{math.degrees(a):.1f}" for a in q)
        raise UnreachableError(
            f"the solution ({joints})° puts the tip {miss:.1f} mm from the target ({position[0]:.1f}, "
            f"{position[1]:.1f}, {position[2]:.1f}) mm, more than {SOLUTION_TOLERANCE_MM:g} mm; no answer is given: "
            "check the target and angles"
        )

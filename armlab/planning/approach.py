"""Approach geometry: how a piece is held, and the IK-checked poses that bring the tip onto a target (world
frame, mm, rad). Pure functions of the target, the arm's joints and the travel height; nothing moves here.

A pick or a place comes down along the gripper axis for the last ``APPROACH_MM``. Straight down is tried first;
near the edge of reach and on tall towers the gripper tilts, down to a horizontal side placement. Every pose is
solved before the arm moves, so an unreachable target raises UnreachableError saying why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import UnreachableError
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.grasp import CUBE_PERIOD, GraspPlan, face_aligned_roll, plan_grasp
from armlab.kinematics.ik import solve_ik
from armlab.kinematics.pose import approach_angles

GRASP_DEPTH_MM = {"large": 14.0, "small": 7.0}
"""How far below a block's top face the tip goes to grasp it (mm); leaves room for the arm's sag."""
RELEASE_CLEARANCE_MM = 4.0
"""Gap left under a block when it is released (mm)."""
APPROACH_MM = 45.0
"""Distance along the gripper axis covered slowly before a grasp or a release (mm)."""
TILT_STEP = math.radians(6.0)
"""Pitch step (rad) by which an approach tilts when the straight one is out of reach."""
PITCH_SLACK = 1e-9
"""Rounding allowed (rad) below the least pitch an approach may tilt to."""
HIGH_STEP_MM = 20.0
"""Step (mm) by which the travel pose comes down when the travel height is out of reach."""
TRAVEL_ABOVE_MM = 5.0
"""A travel pose is added only when it is more than this (mm) above the approach's first pose."""
UNSEEN_SAG_MM = 15.0
"""The worst an RX200 sags (mm) at ``FULL_REACH_MM``: how low the arm is taken to stand there when the camera
cannot see its wrist to measure it (beyond the image, or hidden under the arm's own links)."""
FULL_REACH_MM = 450.0
"""Horizontal reach (mm from the waist axis) of the board's far edge, where the arm sags most. The gravity torque
at the shoulder, and so the sag, grows with reach: an unseen arm is taken to sag ``UNSEEN_SAG_MM`` in proportion
to its reach (a folded arm near the base sags a few mm; assuming the worst there lifts the fingers off a small
block)."""
LOOK_TIP = (0.0, 80.0, 200.0)
"""Where the tip waits while the camera looks: high over the arm's mount, out of the board's view (mm)."""


@dataclass(frozen=True)
class Grip:
    """How a piece is held (mm): width between the fingers, height, how far below its top the tip goes to
    grasp it, and the gap left under it when it is released."""

    width: float
    height: float
    depth: float
    clearance: float = RELEASE_CLEARANCE_MM


PIECES = {"arch": Grip(38.0, 38.0, 6.0, 8.0), "semicircle": Grip(38.0, 22.0, 8.0, 8.0)}
"""The large arch and semicircle, each held by its two ends. Both are held high and let go higher than a cube:
the fingertips then stay above the semicircle under an arch, and above the arch under a semicircle, whose ends
are flush with the fingers' (the arm's sag makes every grasp deeper than sent)."""


def grip(kind: str, size: str) -> Grip:
    """How a piece of ``kind`` (cube, arch, semicircle) and ``size`` is held."""
    if kind == "cube":
        return Grip(CUBE_EDGE_MM[size], CUBE_EDGE_MM[size], GRASP_DEPTH_MM[size])
    return PIECES[kind]


def unseen_sag(x: float, y: float) -> float:
    """How low (mm) the arm is taken to stand over (x, y) (world mm) when the camera cannot measure it."""
    return UNSEEN_SAG_MM * min(1.0, math.hypot(x, y) / FULL_REACH_MM)


@dataclass(frozen=True)
class Path:
    """Joint poses (rad) of one approach, from the travel pose down to the final one; ``slow`` of them at the
    approach speed."""

    poses: tuple[np.ndarray, ...]
    slow: int = 1


LOOK = solve_ik(LOOK_TIP, math.pi / 2).best
"""Joint angles (rad) of the pose the arm takes while the camera looks."""


def straight_approach(x: float, y: float, z: float, yaw: float, current, face_period: float = CUBE_PERIOD,
                      min_pitch: float = 0.0) -> tuple[GraspPlan, np.ndarray, np.ndarray]:
    """The steepest pose at (x, y, z) mm with the fingers along ``yaw`` rad whose approach ``APPROACH_MM`` back
    along the gripper axis is reachable too, solved near the joints ``current`` (rad): (grasp plan, approach
    joints rad, unit gripper axis). Raises UnreachableError saying why, before anything moves."""
    first = plan_grasp(x, y, z, yaw, current, min_pitch=min_pitch, face_period=face_period)
    if not first.ok:
        raise UnreachableError(f"cannot reach ({x:.0f}, {y:.0f}, {z:.0f}) mm: {first.reason}; nothing moved")
    heading = math.atan2(y, x)
    target = np.array([x, y, z])
    pitch = first.pitch
    while pitch >= min_pitch - PITCH_SLACK:
        roll = face_aligned_roll(heading, pitch, yaw, face_period)
        final = solve_ik(target, pitch, roll, current=current)
        axis = np.array([math.cos(pitch) * math.cos(heading), math.cos(pitch) * math.sin(heading), -math.sin(pitch)])
        if final.ok:
            pre = solve_ik(target - APPROACH_MM * axis, pitch, roll, current=final.best)
            if pre.ok:
                return GraspPlan(final.best, pitch, roll), pre.best, axis
        pitch -= TILT_STEP
    raise UnreachableError(f"no straight approach to ({x:.0f}, {y:.0f}, {z:.0f}) mm at any pitch from "
                           f"{math.degrees(first.pitch):.0f}° down; nothing moved")


def path_to(x: float, y: float, z: float, yaw: float, current, travel_z: float, face_period: float = CUBE_PERIOD,
            min_pitch: float = 0.0) -> Path:
    """IK-checked poses, from the joints ``current`` (rad), to put the tip at (x, y, z) mm with the fingers along
    ``yaw`` rad, tilted no further than ``min_pitch`` rad: from a travel pose as high as reachable up to
    ``travel_z`` mm, down along the gripper axis. Raises UnreachableError."""
    final, pre, axis = straight_approach(x, y, z, yaw, current, face_period, min_pitch)
    target = np.array([x, y, z])
    poses = [pre, final.q]
    above = target - APPROACH_MM * axis
    for z_high in np.arange(travel_z, above[2] + TRAVEL_ABOVE_MM, -HIGH_STEP_MM):
        high = solve_ik((above[0], above[1], z_high), final.pitch, final.roll, current=pre)
        if high.ok:
            poses.insert(0, high.best)
            break
    return Path(tuple(poses))


def check_reachable(x: float, y: float, z: float, current, min_pitch: float = 0.0) -> None:
    """Raise UnreachableError (before anything moves) when no approach from the joints ``current`` (rad), tilted
    no further than ``min_pitch`` rad, puts the tip at (x, y, z) mm."""
    straight_approach(x, y, z, math.atan2(y, x) + math.pi / 2, current, min_pitch=min_pitch)


def retargeted(q, x: float, y: float, z: float) -> np.ndarray | None:
    """Joint angles (rad) of pose ``q``'s pitch and roll with the tip at (x, y, z) mm instead; None when out of
    reach."""
    pitch, roll = approach_angles(fk_pox(q))
    solution = solve_ik((x, y, z), pitch, roll, current=q)
    return solution.best if solution.ok else None

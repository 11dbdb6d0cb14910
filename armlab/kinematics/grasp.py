"""Grasp planning for a cube: top-down when possible, tilted toward horizontal only as far as needed.

The fingers close along the tip's y axis. A cube's faces repeat every 90° of yaw, so of the wrist rolls that put
the fingers across a pair of faces the one with the least wrist rotation is chosen (world frame, mm, rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.kinematics.geometry import RX200, ArmGeometry
from armlab.kinematics.ik import solve_ik
from armlab.kinematics.transforms import wrap_angle

TOP_DOWN = math.pi / 2
CUBE_PERIOD = math.pi / 2
PITCH_STEP = math.radians(2.0)


@dataclass(frozen=True)
class GraspPlan:
    """A grasp: joint angles ``q`` (rad) or ``reason`` when there is none, and the pitch and roll used."""

    q: np.ndarray | None
    pitch: float
    roll: float
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.q is not None

    @property
    def top_down(self) -> bool:
        return self.ok and abs(self.pitch - TOP_DOWN) < 1e-9


def face_aligned_roll(heading: float, pitch: float, block_yaw: float, face_period: float = CUBE_PERIOD) -> float:
    """Wrist roll (rad) that lines the fingers up along ``block_yaw`` (or a turn of it by ``face_period``) with
    the least rotation.

    ``heading`` is the world direction from the waist axis to the block. The fingers' horizontal direction is
    (sin(pitch)·sin(roll), cos(roll)) in the heading frame, so for a face-normal direction α relative to the
    heading the roll is atan2(cos α, sin(pitch)·sin α). A cube's faces repeat every 90°; for a block that must be
    taken across one pair of faces (an arch across its width) pass ``face_period`` = π.
    """
    best = None
    for k in range(round(2 * math.pi / face_period)):
        alpha = block_yaw - heading + k * face_period
        roll = wrap_angle(math.atan2(math.cos(alpha), math.sin(pitch) * math.sin(alpha)))
        if best is None or abs(roll) < abs(best) - 1e-12:
            best = roll
    return best


def plan_grasp(
    x: float,
    y: float,
    z: float,
    yaw: float = 0.0,
    current=None,
    geometry: ArmGeometry = RX200,
    min_pitch: float = 0.0,
    floor_z: float | None = 0.0,
    face_period: float = CUBE_PERIOD,
) -> GraspPlan:
    """Joint angles that put the tip at (x, y, z) mm with the fingers along ``yaw`` rad (see
    ``face_aligned_roll`` for ``face_period``).

    Tries straight down first, then tilts toward horizontal in 2° steps down to ``min_pitch``; the plan says
    which pitch it used. ``floor_z`` is passed to the IK.
    """
    dx, dy = x - geometry.base_offset[0], y - geometry.base_offset[1]
    heading = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-6 else math.pi / 2
    steps = max(0, int(math.floor((TOP_DOWN - min_pitch) / PITCH_STEP + 1e-9)))
    pitches = [TOP_DOWN - i * PITCH_STEP for i in range(steps + 1)]
    if pitches[-1] > min_pitch + 1e-9:
        pitches.append(min_pitch)
    first_reason = ""
    for pitch in pitches:
        roll = face_aligned_roll(heading, pitch, yaw, face_period)
        result = solve_ik((x, y, z), pitch, roll, current=current, geometry=geometry, floor_z=floor_z)
        if result.ok:
            return GraspPlan(result.best, pitch, roll)
        first_reason = first_reason or result.reason
    return GraspPlan(
        None,
        min_pitch,
        0.0,
        reason=f"no grasp at ({x:.1f}, {y:.1f}, {z:.1f}) mm from straight down to "
        f"{math.degrees(min_pitch):.0f}° pitch; straight down: {first_reason}",
    )

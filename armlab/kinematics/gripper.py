"""RX200 gripper linkage: gripper servo angle ↔ distance between the finger pads (mm, rad).

A horn of radius 14 mm on the servo drives two 24 mm arms that slide the fingers in opposite directions
(Interbotix ``horn_radius``/``arm_length``). One finger sits ``r·sin θ + √(L² − (r·cos θ)²)`` from the centre,
so the opening between the pads is twice that: 30 mm closed (θ ≈ −0.378 rad) to 74 mm open (θ ≈ 1.268 rad).
Positive PWM opens the gripper.
"""

from __future__ import annotations

import math

HORN_RADIUS = 14.0
ARM_LENGTH = 24.0
MIN_OPENING = 30.0
MAX_OPENING = 74.0


def opening_from_angle(theta: float) -> float:
    """Distance between the finger pads (mm) at gripper servo angle ``theta`` (rad)."""
    a1 = HORN_RADIUS * math.sin(theta)
    c = HORN_RADIUS * math.cos(theta)
    return 2.0 * (a1 + math.sqrt(ARM_LENGTH**2 - c * c))


def angle_from_opening(opening: float) -> float:
    """Gripper servo angle (rad) giving ``opening`` mm between the pads; inverse of ``opening_from_angle``."""
    half = opening / 2.0
    cos_arg = (HORN_RADIUS**2 + half**2 - ARM_LENGTH**2) / (2.0 * HORN_RADIUS * half)
    return math.pi / 2 - math.acos(max(-1.0, min(1.0, cos_arg)))


CLOSED_ANGLE = angle_from_opening(MIN_OPENING)
OPEN_ANGLE = angle_from_opening(MAX_OPENING)

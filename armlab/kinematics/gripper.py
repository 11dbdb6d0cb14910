"""RX200 gripper linkage: gripper servo angle ↔ distance between the finger pads (mm, rad).

A horn of radius 14 mm on the servo drives two 24 mm arms that slide the fingers in opposite directions
(Interbotix ``horn_radius``/``arm_length``). Each finger sits ``r·sin θ + √(L² − (r·cos θ)²)`` from the centre:
15 mm closed (θ ≈ −0.378 rad) to 37 mm open (θ ≈ 1.268 rad), so the stock fingers open 30–74 mm. The lab's
modified fingers carry 10 mm pads, which bring the gap between the pads to 10–54 mm — small (25 mm) blocks can
be held, large (38 mm) ones still fit. Positive PWM opens the gripper.
"""

from __future__ import annotations

import math

HORN_RADIUS = 14.0
ARM_LENGTH = 24.0
PAD_MM = 10.0
"""Thickness of the pad on each finger (mm)."""
FINGER_CLOSED = 15.0
FINGER_OPEN = 37.0
"""Finger travel limits, distance of one finger from the gripper centre (mm), Interbotix URDF."""
MIN_OPENING = 2.0 * (FINGER_CLOSED - PAD_MM)
MAX_OPENING = 2.0 * (FINGER_OPEN - PAD_MM)


def opening_from_angle(theta: float) -> float:
    """Distance between the finger pads (mm) at gripper servo angle ``theta`` (rad)."""
    a1 = HORN_RADIUS * math.sin(theta)
    c = HORN_RADIUS * math.cos(theta)
    return 2.0 * (a1 + math.sqrt(ARM_LENGTH**2 - c * c) - PAD_MM)


def angle_from_opening(opening: float) -> float:
    """Gripper servo angle (rad) giving ``opening`` mm between the pads; inverse of ``opening_from_angle``."""
    finger = opening / 2.0 + PAD_MM
    cos_arg = (HORN_RADIUS**2 + finger**2 - ARM_LENGTH**2) / (2.0 * HORN_RADIUS * finger)
    return math.pi / 2 - math.acos(max(-1.0, min(1.0, cos_arg)))


CLOSED_ANGLE = angle_from_opening(MIN_OPENING)
OPEN_ANGLE = angle_from_opening(MAX_OPENING)

"""The RX200 in its own plane: the vertical plane through the waist axis along the arm's heading, in which
shoulder, elbow and wrist_angle move the links (world frame, mm, rad).

A point of the plane is (s, z): s along the heading from the waist axis (negative behind it), z the world height.
Positive shoulder, elbow and wrist_angle tip the links forward and down, as in ``geometry``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from armlab.kinematics.geometry import FOREARM, RX200, UPPER_ARM_FORWARD, UPPER_ARM_RISE, ArmGeometry


@dataclass(frozen=True)
class ArmPlane:
    """The arm's plane at one configuration: its ``heading`` (world direction of +s, rad from +x toward +y), the
    (s, z) mm of the shoulder, elbow and wrist_angle axes, and the forearm's and the gripper's angles below
    horizontal (rad)."""

    heading: float
    shoulder: tuple[float, float]
    elbow: tuple[float, float]
    wrist: tuple[float, float]
    forearm_pitch: float
    gripper_pitch: float

    def along_forearm(self, distances):
        """(s, z) mm of the points (a number or an array) ``distances`` mm from the elbow axis along the
        forearm."""
        return _along(self.elbow, self.forearm_pitch, distances)

    def along_gripper(self, distances):
        """(s, z) mm of the points (a number or an array) ``distances`` mm from the wrist_angle axis along the
        gripper."""
        return _along(self.wrist, self.gripper_pitch, distances)


def _along(start: tuple[float, float], pitch: float, distances):
    return start[0] + distances * math.cos(pitch), start[1] - distances * math.sin(pitch)


def arm_plane(q, geometry: ArmGeometry = RX200) -> ArmPlane:
    """The arm's plane at joint angles ``q`` (rad)."""
    T = geometry.T_world_base
    heading = math.atan2(T[1, 0], T[0, 0]) + q[0]
    shoulder = (0.0, geometry.shoulder_height)
    elbow = (shoulder[0] + UPPER_ARM_FORWARD * math.cos(q[1]) + UPPER_ARM_RISE * math.sin(q[1]),
             shoulder[1] - UPPER_ARM_FORWARD * math.sin(q[1]) + UPPER_ARM_RISE * math.cos(q[1]))
    forearm_pitch = q[1] + q[2]
    wrist = (elbow[0] + FOREARM * math.cos(forearm_pitch), elbow[1] - FOREARM * math.sin(forearm_pitch))
    return ArmPlane(heading, shoulder, elbow, wrist, forearm_pitch, forearm_pitch + q[3])

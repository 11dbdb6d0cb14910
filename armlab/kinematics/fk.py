"""Forward kinematics of the RX200 by product of exponentials and by a DH table (world frame, mm, rad).

Both return ``T_world_tip``, the 4×4 pose of the gripper tip (Interbotix ``ee_gripper_link``: x along the
gripper, y across the fingers, z up at home). ``joint_frames`` gives the frame of every link for drawing and
simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.kinematics.geometry import (
    FOREARM,
    RX200,
    SHOULDER_HEIGHT,
    UPPER_ARM,
    UPPER_ARM_ANGLE,
    WRIST_TO_TIP,
    ArmGeometry,
)
from armlab.kinematics.transforms import matrix_exp6, rot_y, transform


def fk_pox(q, geometry: ArmGeometry = RX200) -> np.ndarray:
    """T_world_tip = e^[S1]q1 ⋯ e^[S5]q5 · M (space-frame PoX, Modern Robotics eq. 4.14)."""
    T = np.eye(4)
    for screw, angle in zip(geometry.screws, q, strict=True):
        T = T @ matrix_exp6(screw, angle)
    return T @ geometry.M


def joint_frames(q, geometry: ArmGeometry = RX200) -> list[np.ndarray]:
    """World frames of shoulder_link, upper_arm_link, forearm_link, wrist_link, gripper_link and the tip.

    Frame i is the link moved by joint i, placed at that joint's origin; the last is ``fk_pox(q)``.
    """
    frames = []
    T = np.eye(4)
    for screw, angle, home in zip(geometry.screws, q, geometry.joint_homes, strict=True):
        T = T @ matrix_exp6(screw, angle)
        frames.append(T @ home)
    frames.append(T @ geometry.M)
    return frames


@dataclass(frozen=True)
class DHRow:
    """One standard DH row: T = Rz(θ) Tz(d) Tx(a) Rx(α), with θ = q + theta_offset (mm, rad)."""

    a: float
    alpha: float
    d: float
    theta_offset: float


DH_TABLE = (
    DHRow(0.0, math.pi / 2, SHOULDER_HEIGHT, -math.pi / 2),
    DHRow(UPPER_ARM, 0.0, 0.0, math.pi - UPPER_ARM_ANGLE),
    DHRow(FOREARM, 0.0, 0.0, UPPER_ARM_ANGLE),
    DHRow(0.0, math.pi / 2, 0.0, math.pi / 2),
    DHRow(0.0, 0.0, WRIST_TO_TIP, 0.0),
)
"""The RX200 in standard DH form. Frame 0 is the world frame moved to the base; z1–z3 point along world −x at
home (so positive shoulder, elbow and wrist_angle tip the arm forward and down) and z4 along the gripper."""

T_DH5_TIP = transform(rot_y(-math.pi / 2))
"""Fixed rotation from DH frame 5 (z along the gripper) to the tip frame (x along the gripper)."""


def dh_transform(row: DHRow, angle: float) -> np.ndarray:
    """The 4×4 transform of one DH row at joint angle ``angle`` (rad)."""
    theta = angle + row.theta_offset
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(row.alpha), math.sin(row.alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, row.a * ct],
            [st, ct * ca, -ct * sa, row.a * st],
            [0.0, sa, ca, row.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def fk_dh(q, geometry: ArmGeometry = RX200) -> np.ndarray:
    """T_world_tip from the DH table; equal to ``fk_pox`` for every q."""
    T = transform(translation=geometry.base_offset)
    for row, angle in zip(DH_TABLE, q, strict=True):
        T = T @ dh_transform(row, angle)
    return T @ T_DH5_TIP

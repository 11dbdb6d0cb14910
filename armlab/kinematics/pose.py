"""Pose helpers: ZYZ Euler angles (the handout's convention), roll-pitch-yaw, and the arm's approach angles.

All angles in rad, positions in mm, frames as in docs/architecture.md.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.kinematics.transforms import rot_x, rot_y, rot_z, transform

_GIMBAL_EPS = 1e-9


def pose_from_T(T: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """(x, y, z, φ, θ, ψ) with R = Rz(φ) Ry(θ) Rz(ψ), θ ∈ [0, π].

    At gimbal lock (θ = 0 or π) only φ ± ψ is defined; φ is then reported as 0 and ψ carries the rotation.
    """
    R = T[:3, :3]
    sin_theta = math.hypot(R[0, 2], R[1, 2])
    theta = math.atan2(sin_theta, R[2, 2])
    if sin_theta > _GIMBAL_EPS:
        phi = math.atan2(R[1, 2], R[0, 2])
        psi = math.atan2(R[2, 1], -R[2, 0])
    elif R[2, 2] > 0:
        phi, psi = 0.0, math.atan2(R[1, 0], R[0, 0])
    else:
        phi, psi = 0.0, math.atan2(R[1, 0], R[1, 1])
    x, y, z = T[:3, 3]
    return float(x), float(y), float(z), phi, theta, psi


def T_from_pose(x: float, y: float, z: float, phi: float, theta: float, psi: float) -> np.ndarray:
    """Inverse of ``pose_from_T``: the transform with R = Rz(φ) Ry(θ) Rz(ψ) at (x, y, z)."""
    return transform(rot_z(phi) @ rot_y(theta) @ rot_z(psi), (x, y, z))


def rpy_from_R(R: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll) (static x-y-z axes); pitch ∈ [−π/2, π/2]."""
    cos_pitch = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cos_pitch)
    if cos_pitch > _GIMBAL_EPS:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:
        roll, yaw = 0.0, math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def R_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def approach_angles(T_world_tip: np.ndarray, base_xy=(0.0, 0.0)) -> tuple[float, float]:
    """(pitch, roll) of a tip pose as the IK takes them.

    With u the horizontal direction from the waist axis to the tip, the tip rotation is
    R = Rz(atan2(u) ) · Ry(pitch) · Rx(roll) in a frame whose x is u and z is up: pitch is the angle of the
    gripper axis below horizontal toward u (π/2 straight down, beyond π/2 pointing back over the base) and
    roll the turn about the gripper axis (0 = fingers horizontal). A tip on the waist axis has no u; the
    gripper's own horizontal heading is used instead.
    """
    R = T_world_tip[:3, :3]
    dx = T_world_tip[0, 3] - base_xy[0]
    dy = T_world_tip[1, 3] - base_xy[1]
    heading = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-9 else math.atan2(R[1, 0], R[0, 0])
    local = rot_z(-heading) @ R
    pitch = math.atan2(-local[2, 0], local[0, 0])
    local_no_pitch = rot_y(-pitch) @ local
    roll = math.atan2(local_no_pitch[2, 1], local_no_pitch[1, 1])
    return pitch, roll

"""Rigid-body helpers: rotations, homogeneous transforms and the screw exponential.

Transforms are 4×4 numpy arrays named ``T_a_b`` (mapping frame-b coordinates into frame a); lengths in mm,
angles in rad.
"""

from __future__ import annotations

import math

import numpy as np


def rot_x(angle: float) -> np.ndarray:
    """3×3 rotation by ``angle`` (rad) about x."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """3×3 rotation by ``angle`` (rad) about y."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """3×3 rotation by ``angle`` (rad) about z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4×4 homogeneous transform from a 3×3 rotation (identity if None) and a translation (mm)."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4×4 transform (``T_b_a`` from ``T_a_b``)."""
    R, p = T[:3, :3], T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ p
    return Ti


def skew(w) -> np.ndarray:
    """The 3×3 skew-symmetric matrix [w] with [w] v = w × v."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def matrix_exp6(screw: np.ndarray, theta: float) -> np.ndarray:
    """e^([S]θ) for a revolute screw axis S = (ω, v) with ‖ω‖ = 1 (Modern Robotics eq. 3.88).

    Example: ``matrix_exp6(np.array([0, 0, 1, 0, 0, 0]), pi/2)`` is a quarter turn about z.
    """
    w, v = screw[:3], screw[3:]
    W = skew(w)
    W2 = W @ W
    s, c = math.sin(theta), math.cos(theta)
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + s * W + (1.0 - c) * W2
    T[:3, 3] = (theta * np.eye(3) + (1.0 - c) * W + (theta - s) * W2) @ v
    return T


def adjoint(T: np.ndarray) -> np.ndarray:
    """6×6 adjoint of a transform, mapping screws (ω, v) from its child frame into its parent frame."""
    R, p = T[:3, :3], T[:3, 3]
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = R
    Ad[3:, 3:] = R
    Ad[3:, :3] = skew(p) @ R
    return Ad


def wrap_angle(angle: float) -> float:
    """``angle`` (rad) wrapped into [−π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi

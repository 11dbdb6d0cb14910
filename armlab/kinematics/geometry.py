"""RX200 geometry in the world frame, from the Interbotix V2 description (mm, rad).

World frame (the board's): origin on the board surface at the waist axis, +x right, +y forward, +z up. The
Interbotix ``base_link`` has x forward, so the base sits in the world rotated +90° about z and shifted by
``base_offset``. At zero joint angles the arm points along +y and the gripper tip (``ee_gripper_link``,
between the finger pads) is at (0, 408.575, 304.57) mm.

Joint order: waist, shoulder, elbow, wrist_angle, wrist_rotate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from armlab.kinematics.transforms import rot_z, transform

JOINT_NAMES = ("waist", "shoulder", "elbow", "wrist_angle", "wrist_rotate")

SHOULDER_HEIGHT = 104.57
"""Shoulder axis above the bottom of ``base_link`` (65.66 + 38.91 mm)."""
UPPER_ARM_RISE = 200.0
"""Shoulder-to-elbow, along the arm's vertical at zero angles (mm)."""
UPPER_ARM_FORWARD = 50.0
"""Shoulder-to-elbow, forward at zero angles (mm)."""
FOREARM = 200.0
"""Elbow to wrist_angle axis (mm)."""
WRIST_TO_GRIPPER = 65.0
"""wrist_angle axis to the origin of ``gripper_link`` (the wrist_rotate servo's output) (mm)."""
WRIST_TO_TIP = 158.575
"""wrist_angle axis to ``ee_gripper_link`` (65 + 43 + 23 + 27.575 mm)."""
UPPER_ARM = math.hypot(UPPER_ARM_RISE, UPPER_ARM_FORWARD)
"""Straight-line shoulder-to-elbow distance, √(200² + 50²) ≈ 206.155 mm."""
UPPER_ARM_ANGLE = math.atan2(UPPER_ARM_RISE, UPPER_ARM_FORWARD)
"""Elevation of the shoulder→elbow line above the forward direction at zero angles, atan(4) ≈ 75.96°."""

JOINT_LOWER = np.array([-math.pi + 1e-5, math.radians(-108), math.radians(-108), math.radians(-100), -math.pi + 1e-5])
"""Lower joint limits (rad), URDF."""
JOINT_UPPER = np.array([math.pi - 1e-5, math.radians(113), math.radians(93), math.radians(123), math.pi - 1e-5])
"""Upper joint limits (rad), URDF."""
VELOCITY_LIMIT = np.array([math.pi, 1.0, math.pi, math.pi, math.pi])
"""Joint speed limits (rad/s), URDF; the shoulder is the slow one."""

HOME = np.zeros(5)
"""Home pose (rad): arm straight out along +y."""
SLEEP = np.array([0.0, -1.80, 1.55, 0.8, 0.0])
"""Sleep pose (rad), Interbotix ``sleep_positions``."""

# Home-pose data in base_link coordinates (x forward, mm), Interbotix mr_descriptions scaled to mm.
_M_BASE = transform(translation=(408.575, 0.0, 304.57))
_SCREWS_BASE = np.array(
    [
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, -104.57, 0.0, 0.0],
        [0.0, 1.0, 0.0, -304.57, 0.0, 50.0],
        [0.0, 1.0, 0.0, -304.57, 0.0, 250.0],
        [1.0, 0.0, 0.0, 0.0, 304.57, 0.0],
    ]
)
# Origins of the links that each joint moves, at home, in base_link (mm): shoulder_link, upper_arm_link,
# forearm_link, wrist_link, gripper_link.
_JOINT_ORIGINS_BASE = np.array(
    [
        [0.0, 0.0, 65.66],
        [0.0, 0.0, SHOULDER_HEIGHT],
        [UPPER_ARM_FORWARD, 0.0, SHOULDER_HEIGHT + UPPER_ARM_RISE],
        [UPPER_ARM_FORWARD + FOREARM, 0.0, SHOULDER_HEIGHT + UPPER_ARM_RISE],
        [UPPER_ARM_FORWARD + FOREARM + WRIST_TO_GRIPPER, 0.0, SHOULDER_HEIGHT + UPPER_ARM_RISE],
    ]
)


def base_to_world(base_offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """``T_world_base``: the Interbotix base_link placed in the world (+90° about z, then ``base_offset`` mm)."""
    return transform(rot_z(math.pi / 2), base_offset)


def _adjoint_screws(T: np.ndarray, screws: np.ndarray) -> np.ndarray:
    """Express screw axes (rows of ω, v) given in frame b in frame a, for ``T = T_a_b``."""
    R, p = T[:3, :3], T[:3, 3]
    w = screws[:, :3] @ R.T
    v = screws[:, 3:] @ R.T + np.cross(p, w)
    return np.hstack([w, v])


@dataclass(frozen=True)
class ArmGeometry:
    """The RX200 as the world sees it: home tip pose M, space screw axes, joint frames, limits (mm, rad)."""

    base_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    T_world_base: np.ndarray = field(init=False, repr=False, compare=False)
    M: np.ndarray = field(init=False, repr=False, compare=False)
    screws: np.ndarray = field(init=False, repr=False, compare=False)
    joint_homes: tuple[np.ndarray, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        T_wb = base_to_world(self.base_offset)
        object.__setattr__(self, "T_world_base", T_wb)
        object.__setattr__(self, "M", T_wb @ _M_BASE)
        object.__setattr__(self, "screws", _adjoint_screws(T_wb, _SCREWS_BASE))
        homes = tuple(T_wb @ transform(translation=origin) for origin in _JOINT_ORIGINS_BASE)
        object.__setattr__(self, "joint_homes", homes)

    @property
    def shoulder_height(self) -> float:
        """World z of the shoulder axis (mm)."""
        return self.base_offset[2] + SHOULDER_HEIGHT


RX200 = ArmGeometry()
"""The default RX200, base_link on the board at the world origin."""

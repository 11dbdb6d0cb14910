"""RX200 kinematics: geometry, forward kinematics (PoX and DH), analytic IK, grasp planning, pose helpers."""

from armlab.kinematics.fk import fk_dh, fk_pox, joint_frames
from armlab.kinematics.geometry import HOME, JOINT_NAMES, RX200, SLEEP, ArmGeometry
from armlab.kinematics.ik import IKResult, solve_ik
from armlab.kinematics.pose import approach_angles, pose_from_T

__all__ = [
    "HOME",
    "JOINT_NAMES",
    "RX200",
    "SLEEP",
    "ArmGeometry",
    "IKResult",
    "approach_angles",
    "fk_dh",
    "fk_pox",
    "joint_frames",
    "pose_from_T",
    "solve_ik",
]

"""The RX200's volume as a handful of boxes and cylinders attached to its link frames (world frame, mm, rad).

Used to draw the arm in the simulated camera, to mask its silhouette in block detection and to keep the arm
out of its own column (``collision``). Sizes are a plausible envelope of the real arm (brackets, servos,
gripper), not a CAD model.

Link frames come from ``joint_frames(q)``: every link frame has x along the arm at home, y along the joint
axes (to the arm's left) and z up; the tip frame has x along the gripper and y across the fingers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from armlab.kinematics.fk import joint_frames
from armlab.kinematics.geometry import FOREARM, RX200, UPPER_ARM, UPPER_ARM_ANGLE, ArmGeometry
from armlab.kinematics.transforms import rot_y, transform


@dataclass(frozen=True, eq=False)
class Solid:
    """A box or a cylinder: ``pose`` is T_world_solid at its centre; a cylinder's axis is its local z.

    ``half_extents`` (mm) are half the box's size along local x, y, z; for a cylinder (radius, radius,
    height / 2).
    """

    name: str
    kind: str
    pose: np.ndarray
    half_extents: np.ndarray

    @property
    def radius(self) -> float:
        """Cylinder radius (mm)."""
        return float(self.half_extents[0])

    @property
    def height(self) -> float:
        """Cylinder height, or box extent along local z (mm)."""
        return float(2.0 * self.half_extents[2])


FINGER_LENGTH = 52.0
"""Finger extent along the gripper (mm)."""
PAD_BEYOND_TIP_MM = 8.0
"""How far the finger pads reach beyond the tip point along the gripper (mm)."""
FINGER_THICKNESS = 8.0
"""Finger thickness across the gripper, outside its pad (mm)."""
FINGER_WIDTH = 20.0
"""Finger extent along the tip frame's z (mm)."""


class Part(NamedTuple):
    """A solid fixed to one link: ``link`` indexes ``joint_frames`` (-1: the base); centre (mm, link frame)."""

    link: int
    name: str
    kind: str
    centre: tuple[float, float, float]
    half_extents: tuple[float, float, float]


PARTS = {
    part.name: part
    for part in (
        Part(-1, "base", "box", (-10.0, 0.0, 32.0), (62.0, 60.0, 32.0)),
        Part(0, "shoulder", "cylinder", (0.0, 0.0, 22.0), (45.0, 45.0, 22.0)),
        Part(1, "shoulder_bracket", "box", (0.0, 0.0, 0.0), (26.0, 46.0, 28.0)),
        Part(2, "forearm", "box", (FOREARM / 2 + 10.0, 0.0, 0.0), (FOREARM / 2 - 10.0, 16.0, 16.0)),
        Part(3, "wrist", "box", (30.0, 0.0, 0.0), (32.0, 22.0, 20.0)),
        Part(4, "gripper_body", "box", (30.0, 0.0, 0.0), (28.0, 40.0, 20.0)),
    )
}
"""The arm's solids other than the upper arm and the fingers, by name."""


def _upper_arm(T_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose and half extents of the upper arm: a box along the shoulder→elbow line (tilted forward 14°)."""
    lean = math.pi / 2 - UPPER_ARM_ANGLE
    centre = (UPPER_ARM / 2) * np.array([math.sin(lean), 0.0, math.cos(lean)])
    return T_upper @ transform(rot_y(lean), centre), np.array([20.0, 18.0, UPPER_ARM / 2 + 12.0])


def arm_solids(q, gripper_mm: float, geometry: ArmGeometry = RX200) -> list[Solid]:
    """The arm's solids at joint angles ``q`` (5, rad) with ``gripper_mm`` between the finger pads.

    Returns base, shoulder, shoulder bracket, upper arm, forearm, wrist, gripper body and the two fingers.
    """
    frames = joint_frames(q, geometry)
    solids = []
    for link, name, kind, centre, half in PARTS.values():
        T_link = geometry.T_world_base if link < 0 else frames[link]
        solids.append(Solid(name, kind, T_link @ transform(translation=centre), np.array(half)))
    pose, half = _upper_arm(frames[1])
    solids.insert(3, Solid("upper_arm", "box", pose, half))
    finger_half = np.array([FINGER_LENGTH / 2, FINGER_THICKNESS / 2, FINGER_WIDTH / 2])
    for side, name in ((1.0, "finger_left"), (-1.0, "finger_right")):
        centre = (PAD_BEYOND_TIP_MM - FINGER_LENGTH / 2, side * (gripper_mm + FINGER_THICKNESS) / 2, 0.0)
        solids.append(Solid(name, "box", frames[5] @ transform(translation=centre), finger_half))
    return solids

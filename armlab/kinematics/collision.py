"""Self-collision of the RX200: what folds back must keep out of the column the arm stands on (world frame, mm,
rad).

The column is the base, the shoulder and the shoulder bracket of ``arm_shape``; what can fold into it is the
forearm, the wrist, the gripper body and the fingers out to their pads. ``arm_shape``'s solids are a generous
envelope of the real parts, so each folding part is taken as its centre line, which hits the column when it
comes within ``CLEARANCE_MM`` of a column solid; the bracket, a U round the shoulder servos, is taken as the
cylinder about the shoulder axis inside its box. The sleep pose keeps every line at least 10 mm clear.

The centre lines lie in the arm's plane (``arm_plane``), where the shoulder's and the bracket's distances are
plane geometry: IK checks every candidate solution, so the check stays cheap.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from armlab.kinematics.arm_plane import ArmPlane, arm_plane
from armlab.kinematics.arm_shape import FINGER_LENGTH, PAD_BEYOND_TIP_MM, PARTS
from armlab.kinematics.geometry import RX200, WRIST_TO_GRIPPER, WRIST_TO_TIP, ArmGeometry
from armlab.kinematics.transforms import transform

CLEARANCE_MM = 5.0
"""Closest (mm) the centre line of a folding part may come to the column's envelope."""
SAMPLE_MM = 5.0
"""Spacing (mm) of the points checked along each centre line."""


def _along(start: float, end: float) -> np.ndarray:
    """Distances (mm) from ``start`` to ``end`` at most ``SAMPLE_MM`` apart, both ends included."""
    return np.linspace(start, end, max(2, math.ceil((end - start) / SAMPLE_MM) + 1))


def _span(name: str, offset: float = 0.0) -> np.ndarray:
    """Distances (mm) along the centre line of the ``arm_shape`` part ``name``, from a point ``offset`` mm
    behind its link's origin."""
    part = PARTS[name]
    centre, half = offset + part.centre[0], part.half_extents[0]
    return _along(centre - half, centre + half)


# name in messages, then the distances (mm) of its points from the wrist_angle axis along the gripper; the tip
# comes first, as ``self_collision`` looks for it inside the column before anything else
_GRIPPER_LINES = (
    ("tip", np.array([WRIST_TO_TIP])),
    ("fingers", WRIST_TO_TIP + _along(PAD_BEYOND_TIP_MM - FINGER_LENGTH, PAD_BEYOND_TIP_MM)),
    ("gripper", _span("gripper_body", WRIST_TO_GRIPPER)),
    ("wrist", _span("wrist")),
)
_FOREARM_LINE = _span("forearm")
"""Distances (mm) of the forearm's points from the elbow axis."""
_NAMES = np.array([name for name, d in _GRIPPER_LINES for _ in d] + ["forearm"] * len(_FOREARM_LINE))
_GRIPPER_DISTANCES = np.concatenate([d for _, d in _GRIPPER_LINES])
_ENDS = ((float(_FOREARM_LINE[0]), float(_FOREARM_LINE[-1])),
         (float(_GRIPPER_DISTANCES.min()), float(_GRIPPER_DISTANCES.max())))
"""Where the forearm's line and the gripper's line (wrist to finger pads) begin and end (mm)."""


@dataclass(frozen=True)
class _Column:
    """The column's solids in the numbers the check uses (mm): the base box (its axes as seen from the world, the
    waist axis and the box's height from its centre, its half extents), the shoulder cylinder about the waist
    axis, the bracket's radius about the shoulder axis, and how far (plus ``CLEARANCE_MM``) the column reaches
    from the waist axis and up."""

    base_axes: np.ndarray
    base_start: np.ndarray
    base_centre_z: float
    base_half: np.ndarray
    shoulder_centre_z: float
    shoulder_radius: float
    shoulder_half_height: float
    bracket_radius: float
    reach: float
    top: float


@functools.cache
def _column(geometry: ArmGeometry) -> _Column:
    base, shoulder, bracket = PARTS["base"], PARTS["shoulder"], PARTS["shoulder_bracket"]
    T_base = geometry.T_world_base @ transform(translation=base.centre)
    axes = T_base[:2, :2].T  # the base stands upright: it turns only about z
    shoulder_centre_z = geometry.joint_homes[0][2, 3] + shoulder.centre[2]
    bracket_radius = min(bracket.half_extents[0], bracket.half_extents[2])
    reach = max(math.hypot(abs(base.centre[0]) + base.half_extents[0], abs(base.centre[1]) + base.half_extents[1]),
                shoulder.half_extents[0], bracket_radius)
    top = max(T_base[2, 3] + base.half_extents[2], shoulder_centre_z + shoulder.half_extents[2],
              geometry.shoulder_height + bracket_radius)
    return _Column(axes, axes @ (np.asarray(geometry.base_offset[:2]) - T_base[:2, 3]), T_base[2, 3],
                   np.array(base.half_extents), shoulder_centre_z, shoulder.half_extents[0],
                   shoulder.half_extents[2], bracket_radius, reach + CLEARANCE_MM, top + CLEARANCE_MM)


def _far_from_column(plane: ArmPlane, column: _Column) -> bool:
    """True when the forearm's and the gripper's lines both keep outside the column's bounds: above its top, or
    beyond its reach on one side of the waist axis."""
    for along, (first, last) in ((plane.along_forearm, _ENDS[0]), (plane.along_gripper, _ENDS[1])):
        (s0, z0), (s1, z1) = along(first), along(last)
        if not (min(z0, z1) > column.top or min(s0, s1) > column.reach or max(s0, s1) < -column.reach):
            return False
    return True


def _distances(plane: ArmPlane, s: np.ndarray, z: np.ndarray, column: _Column) -> dict[str, np.ndarray]:
    """Distance (mm) from each point (s, z) of the arm's plane to the base (a box fixed in the world), the
    shoulder (a cylinder about the waist axis) and the shoulder bracket (a cylinder about the shoulder axis,
    whose width the plane runs through the middle of)."""
    direction = column.base_axes @ (math.cos(plane.heading), math.sin(plane.heading))
    beyond_base = [np.maximum(np.abs(column.base_start[i] + s * direction[i]) - column.base_half[i], 0.0)
                   for i in (0, 1)]  # how far outside the box each point is along the box's x and y
    beyond_base.append(np.maximum(np.abs(z - column.base_centre_z) - column.base_half[2], 0.0))
    shoulder = np.hypot(np.maximum(np.abs(s) - column.shoulder_radius, 0.0),
                        np.maximum(np.abs(z - column.shoulder_centre_z) - column.shoulder_half_height, 0.0))
    bracket = np.hypot(s - plane.shoulder[0], z - plane.shoulder[1]) - column.bracket_radius
    return {
        "base": np.sqrt(sum(b * b for b in beyond_base)),
        "shoulder": shoulder,
        "shoulder bracket": np.maximum(bracket, 0.0),
    }


def self_collision(q, geometry: ArmGeometry = RX200) -> str | None:
    """What of the arm would run into its own column at joint angles ``q`` (rad), as a phrase ("the tip would be
    inside the arm's base", "the forearm would hit the arm's shoulder"); None when it keeps clear."""
    plane, column = arm_plane(q, geometry), _column(geometry)
    if _far_from_column(plane, column):
        return None
    gripper_s, gripper_z = plane.along_gripper(_GRIPPER_DISTANCES)
    forearm_s, forearm_z = plane.along_forearm(_FOREARM_LINE)
    distances = _distances(plane, np.concatenate([gripper_s, forearm_s]), np.concatenate([gripper_z, forearm_z]),
                           column)
    for solid, d in distances.items():
        if d[0] == 0.0:
            return f"the tip would be inside the arm's {solid}"
    for solid, d in distances.items():
        hits = np.flatnonzero(d < CLEARANCE_MM)
        if hits.size:
            return f"the {_NAMES[hits[0]]} would hit the arm's {solid}"
    return None

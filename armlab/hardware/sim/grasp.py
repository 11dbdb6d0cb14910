"""The gripper against the world's objects: when an object lies between the fingers, how wide it is across them,
where the fingers and palm are checked for contact, and how a held object rides with the tip (world frame, mm,
rad).

The fingers close along the tip's y axis (``T_world_tip[:3, 1]``, the finger axis); the gripper points along
the tip's x axis.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from armlab.hardware.sim.objects import SimObject
from armlab.hardware.sim.polygons import inside_depth, polygon_centroid
from armlab.kinematics.transforms import rot_z, wrap_angle

GRIP_DEPTH_MM = 3.0
"""The tip must be at least this far below an object's top for the finger pads to hold it."""
GRASP_SLACK_MM = 1.5
"""An object is grasped once the opening is within this of its width."""
RELEASE_SLACK_MM = 3.0
"""A held object is released once the opening exceeds its width by this much."""
CONTACT_MARGIN_MM = 1.0
"""A finger point must be this far inside an object to count as touching it."""
FINGER_SAMPLES_MM = (-5.0, 0.0, 12.0, 24.0, 36.0)
"""Distances back from the tip, along the gripper, at which each finger is checked for contact."""
PALM = (45.0, 22.0)
"""The palm (gripper bar) lies this far back from the tip and spans ± this much across the fingers (mm)."""


def tip_heading(T_world_tip: np.ndarray) -> float:
    """World yaw (rad) of the finger axis (the tip's y axis) seen from above; for fingers pointing up or down,
    the yaw of the gripper axis turned by +π/2."""
    y_axis, x_axis = T_world_tip[:3, 1], T_world_tip[:3, 0]
    if math.hypot(y_axis[0], y_axis[1]) > 0.3:
        return math.atan2(y_axis[1], y_axis[0])
    return math.atan2(x_axis[1], x_axis[0]) + math.pi / 2


def width_across(obj: SimObject, axis: np.ndarray) -> float:
    """Extent (mm) of ``obj`` along a unit direction (world), e.g. the finger axis."""
    if obj.upright:
        horizontal = math.hypot(axis[0], axis[1])
        spread = 0.0
        if horizontal > 1e-9:
            spread = float(np.ptp(obj.footprint @ (axis[:2] / horizontal))) * horizontal
        return spread + obj.dims[2] * abs(axis[2])
    return float(np.ptp(obj.corners @ axis))


def between_faces(obj: SimObject, tip: np.ndarray, fingers: np.ndarray) -> bool:
    """True when the tip is deep enough below ``obj``'s top for finger pads to hold it and the line through the
    tip along the finger axis ``fingers`` (unit, world) crosses ``obj``'s footprint, so closing pads meet it;
    for fingers one above the other, when the tip is inside the footprint."""
    if obj.fixed or not obj.bottom - 1.0 <= tip[2] <= obj.top - GRIP_DEPTH_MM:
        return False
    horizontal = math.hypot(fingers[0], fingers[1])
    if horizontal < 1e-6:
        return inside_depth(obj.footprint, tip) >= 0.0
    across = np.array([-fingers[1], fingers[0]]) / horizontal
    spread = obj.footprint @ across
    return float(spread.min()) <= float(tip[:2] @ across) <= float(spread.max())


def offset_along(obj: SimObject, tip: np.ndarray, fingers: np.ndarray) -> float:
    """Horizontal distance (mm) of ``obj``'s footprint centre from the tip along the finger axis."""
    return abs(float((polygon_centroid(obj.footprint) - tip[:2]) @ fingers[:2]))


def pads_clear(obj: SimObject, tip: np.ndarray, fingers: np.ndarray, opening: float) -> bool:
    """True when ``obj`` fits between the pads of fingers ``opening`` mm apart without either pad on it."""
    return offset_along(obj, tip, fingers) + width_across(obj, fingers) / 2.0 <= opening / 2.0 + CONTACT_MARGIN_MM


def centring_shift(obj: SimObject, tip: np.ndarray, fingers: np.ndarray, opening: float) -> np.ndarray | None:
    """How far (a horizontal 2-vector, mm) fingers closing to ``opening`` mm push ``obj`` along their axis until
    it fits between them; None when they do not move it."""
    fh = fingers[:2]
    norm = float(np.linalg.norm(fh))
    if norm < 1e-6:
        return None
    fh = fh / norm
    half = width_across(obj, fingers) / 2.0
    e = float((polygon_centroid(obj.footprint) - tip[:2]) @ fh)
    room = max(opening / 2.0 - half, 0.0)
    shift = min(max(e, -room), room) - e
    if abs(shift) < 1e-9:
        return None
    return shift * fh


def finger_points(T_world_tip: np.ndarray, opening: float) -> np.ndarray:
    """The points (N×3 world mm) of the fingers, ``opening`` mm apart, and of the palm checked for contact."""
    tip, x_axis, y_axis = T_world_tip[:3, 3], T_world_tip[:3, 0], T_world_tip[:3, 1]
    points = [tip - s * x_axis + side * opening / 2.0 * y_axis for s in FINGER_SAMPLES_MM for side in (-1, 1)]
    points += [tip - PALM[0] * x_axis + k * PALM[1] * y_axis for k in (-1, 0, 1)]
    return np.array(points)


class Grip:
    """The held object and what rides on it, fixed to the tip: ``width`` (mm) of the held object across the
    fingers, per id ``offsets`` (yaw offset from the tip's heading rad, offset in the tip-heading frame mm), and
    the tip's ``heading`` (rad) and ``rotation`` (3×3, world) at the grasp."""

    def __init__(self, width: float, members, T_world_tip: np.ndarray):
        """Hold ``members`` (the held object first, then its riders) where they are against the tip."""
        self.width = width
        heading = tip_heading(T_world_tip)
        self.heading = heading
        self.rotation = T_world_tip[:3, :3].copy()
        self.offsets: dict[int, tuple[float, np.ndarray]] = {}
        for member in members:
            local = rot_z(-heading) @ (np.array([member.x, member.y, member.z]) - T_world_tip[:3, 3])
            self.offsets[member.id] = (member.yaw - heading, local)

    def carried(self, objects: dict[int, SimObject], T_world_tip: np.ndarray) -> dict[int, SimObject]:
        """Every held object of ``objects`` (by id) posed rigidly with the tip at ``T_world_tip``."""
        heading = tip_heading(T_world_tip)
        R = rot_z(heading)
        moved = {}
        for oid, (dyaw, local) in self.offsets.items():
            x, y, z = T_world_tip[:3, 3] + R @ local
            moved[oid] = replace(objects[oid], x=float(x), y=float(y), z=float(z), yaw=wrap_angle(heading + dyaw))
        return moved

    def seen(self, objects: dict[int, SimObject], T_world_tip: np.ndarray) -> dict[int, SimObject]:
        """The held objects of ``objects`` (as ``carried`` posed them, upright over the tip for the physics) as
        a camera sees them: each one's centre turned about the tip by the tilt the tip has had since the grasp
        (their faces stay level)."""
        tip = T_world_tip[:3, 3]
        turn = T_world_tip[:3, :3] @ self.rotation.T @ rot_z(self.heading - tip_heading(T_world_tip))
        seen = {}
        for oid in self.offsets:
            x, y, z = tip + turn @ (np.array([objects[oid].x, objects[oid].y, objects[oid].z]) - tip)
            seen[oid] = replace(objects[oid], x=float(x), y=float(y), z=float(z))
        return seen

    def pile_frame(self, T_world_tip: np.ndarray) -> np.ndarray:
        """The rotation (3×3) from world directions into the frame the held objects' poses are kept in: they
        stay upright and turn with the tip's heading, while the tip has also tilted them since the grasp."""
        tilted = T_world_tip[:3, :3] @ self.rotation.T
        return rot_z(tip_heading(T_world_tip) - self.heading) @ tilted.T

    def slip_up(self, moved: dict[int, SimObject], rise: float) -> None:
        """Let what is held slip ``rise`` mm up between the fingers: in ``moved`` (as ``carried`` gave it) and
        against the tip from now on."""
        for oid, (_dyaw, local) in self.offsets.items():
            local[2] += rise
            moved[oid] = replace(moved[oid], z=moved[oid].z + rise)

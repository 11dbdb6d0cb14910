"""How much lower (or higher) the arm really stands than its encoders say, seen by the depth camera (world
frame, mm).

The arm sags under gravity, most at full reach, and its joint offsets tilt it in its vertical plane; neither
shows in the encoders. From above the camera sees the tops of the wrist and the gripper body: the faces of
their solids (``arm_shape.arm_solids`` at the frame's encoder angles) that look up. Each pixel well inside such a
face, and neither under nor beside (``NEARER_MARGINS_PX``) another part of the arm nearer the camera, is turned
into a world point by its depth and compared with the face's plane; the median of those differences is the arm's
height error there. With the gripper pointing down, the tip is off in height by the same amount as the wrist.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from armlab.kinematics.arm_shape import arm_solids
from armlab.vision.calibration import Calibration
from armlab.vision.workspace import solid_points

MEASURED_PARTS = ("wrist", "gripper_body")
"""Solids whose upward faces are measured."""
UPWARD = math.cos(math.radians(25.0))
"""A face looks up when its outward normal is within 25° of world +z."""
FACE_MARGIN_MM = 8.0
"""Only pixels this far inside a face's edges count: the arm's own error moves the face by a few mm."""
NEARER_MARGINS_PX = (8, 4, 0)
"""How far around a nearer part of the arm its depth can spill onto what lies behind it, widest first: real depth
edges ramp over 3.5–8 px onto the far side (stereo depth fattens near surfaces)."""
AGREE_MM = 30.0
"""Pixels seen further than this from the face's plane show something else (the board beside it)."""
MIN_PIXELS = 40


def _upward_face(solid) -> tuple[np.ndarray, np.ndarray] | None:
    """The corners (4×3, mm) of the box face of ``solid`` that looks up, shrunk by ``FACE_MARGIN_MM``, and its
    outward unit normal; None when no face looks up."""
    R, centre, half = solid.pose[:3, :3], solid.pose[:3, 3], np.asarray(solid.half_extents, float)
    axis = int(np.argmax(np.abs(R[2, :])))
    sign = 1.0 if R[2, axis] > 0 else -1.0
    normal = sign * R[:, axis]
    if normal[2] < UPWARD:
        return None
    u, v = (i for i in range(3) if i != axis)
    hu, hv = half[u] - FACE_MARGIN_MM, half[v] - FACE_MARGIN_MM
    if hu <= 0 or hv <= 0:
        return None
    mid = centre + normal * half[axis]
    corners = np.array([mid + su * hu * R[:, u] + sv * hv * R[:, v] for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    return corners, normal


def _silhouette(cal: Calibration, points: np.ndarray) -> np.ndarray:
    """Pixels (uint8 mask) inside the projected convex hull of world ``points``."""
    pixels = np.round(cal.world_to_pixel(points)).astype(np.int32)
    mask = np.zeros((cal.height, cal.width), np.uint8)
    cv2.fillConvexPoly(mask, cv2.convexHull(pixels), 1)
    return mask


def height_error(frame, cal: Calibration) -> float | None:
    """Seen minus expected height (mm) of the arm's upward wrist and gripper faces in ``frame`` (negative: the
    arm stands lower than its encoders say); None when the frame has no joint angles or too few such pixels
    are seen. Pixels beside nearer parts are left out by the widest of ``NEARER_MARGINS_PX`` that leaves enough."""
    if frame.joints is None:
        return None
    solids = arm_solids(np.asarray(frame.joints, float), 30.0 if frame.gripper_mm is None else frame.gripper_mm)
    depth_mm = frame.depth.astype(np.float64) * frame.depth_scale * 1000.0
    faces = []
    for solid in solids:
        face = _upward_face(solid) if solid.name in MEASURED_PARTS else None
        if face is None:
            continue
        corners, normal = face
        face_depth = float(np.max(cal.camera_depth(corners)))
        nearer = np.zeros((cal.height, cal.width), np.uint8)
        for other in solids:
            points = solid_points(other)
            if other is not solid and float(np.min(cal.camera_depth(points))) < face_depth:
                nearer |= _silhouette(cal, points)
        faces.append((corners, normal, _silhouette(cal, corners), nearer))
    for margin in NEARER_MARGINS_PX:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * margin + 1, 2 * margin + 1))
        differences = [_height_differences(corners, normal, mask & (cv2.dilate(nearer, kernel) == 0), depth_mm, cal)
                       for corners, normal, mask, nearer in faces]
        found = np.concatenate(differences) if differences else np.empty(0)
        if found.size >= MIN_PIXELS:
            return float(np.median(found))
    return None


def _height_differences(corners: np.ndarray, normal: np.ndarray, mask: np.ndarray, depth_mm: np.ndarray,
                        cal: Calibration) -> np.ndarray:
    """Heights (mm) above a face's plane of the world points its ``mask`` pixels' depths give, those within
    ``AGREE_MM``."""
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return np.empty(0)
    seen = cal.pixel_to_world(np.column_stack([cols, rows]), depth_mm[rows, cols])
    seen = seen[np.isfinite(seen[:, 2])]
    across = (seen - corners[0]) @ normal / normal[2]  # height above the face's plane
    return across[np.abs(across) < AGREE_MM]

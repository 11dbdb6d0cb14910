"""Scoring block detections against a known world (simulation ground truth; world frame, mm, deg).

The truth a camera overhead can give is each column's top: a cube nothing rests on, with its stack level
(objects under it). Objects are duck-typed like ``tasks.scoring.Piece`` (kind, color, size, x, y, yaw,
top, bottom, footprint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.kinematics.transforms import invert
from armlab.vision.camera_model import project_world

MATCH_RADIUS_MM = 15.0


@dataclass(frozen=True)
class TruthTop:
    """The top of a column: the object, how many objects are under it."""

    obj: object
    stack_level: int


def _rests_on(upper, lower) -> bool:
    return abs(upper.bottom - lower.top) < 2.0 and math.hypot(upper.x - lower.x, upper.y - lower.y) < 20.0


def column_tops(objects, visible_ids=None) -> list[TruthTop]:
    """Every upright object nothing rests on, with its stack level; only ids in ``visible_ids`` when given."""
    objects = [o for o in objects if o.kind != "pedestal" and abs(getattr(o, "tilt", 0.0)) < 1e-6]
    tops = []
    for obj in objects:
        if any(_rests_on(other, obj) for other in objects if other is not obj):
            continue
        if visible_ids is not None and obj.id not in visible_ids:
            continue
        level, current = 0, obj
        while True:
            under = [o for o in objects if o is not current and _rests_on(current, o)]
            if not under:
                break
            level, current = level + 1, under[0]
        tops.append(TruthTop(obj, level))
    return tops


def yaw_error_deg(detected: float, true: float) -> float:
    """Difference (deg, 0–45) of two yaws (rad) modulo 90°."""
    d = (math.degrees(detected) - math.degrees(true)) % 90.0
    return min(d, 90.0 - d)


@dataclass(frozen=True)
class Match:
    """A detected block and the truth it matched (None: a false positive), with its errors (mm; yaw in degrees,
    as reports give it)."""

    block: object
    truth: TruthTop | None
    position_mm: float = float("nan")
    xy_mm: float = float("nan")
    yaw_deg: float = float("nan")


def match_blocks(blocks, tops: list[TruthTop]) -> tuple[list[Match], list[TruthTop]]:
    """Greedy nearest matching within 15 mm (xy): the matches (false positives have truth None) and the
    tops no detection matched."""
    pairs = []
    for i, b in enumerate(blocks):
        for j, t in enumerate(tops):
            d = math.hypot(b.x - t.obj.x, b.y - t.obj.y)
            if d < MATCH_RADIUS_MM:
                pairs.append((d, i, j))
    used_b, used_t, matches = set(), set(), []
    for _d, i, j in sorted(pairs):
        if i in used_b or j in used_t:
            continue
        used_b.add(i)
        used_t.add(j)
        b, t = blocks[i], tops[j]
        error = np.array([b.x - t.obj.x, b.y - t.obj.y, b.z - t.obj.top])
        matches.append(Match(b, t, float(np.linalg.norm(error)), float(np.linalg.norm(error[:2])),
                             yaw_error_deg(b.yaw, t.obj.yaw)))
    matches += [Match(b, None) for i, b in enumerate(blocks) if i not in used_b]
    return matches, [t for j, t in enumerate(tops) if j not in used_t]


def top_face_visible(obj, result, label: int, share: float = 0.9) -> bool:
    """True when at least ``share`` of the pixels of the object's top face, projected with the true (undistorted)
    camera of a render ``result`` (K, T_world_camera, labels), carry the object's ``label`` (not the arm's)."""
    poly = np.column_stack([obj.footprint, np.full(len(obj.footprint), obj.top)])
    uv = project_world(poly, invert(result.T_world_camera), result.K, None)
    mask = np.zeros(result.labels.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(uv).astype(np.int32), 1)
    inside = result.labels[mask > 0]
    return inside.size > 0 and float(np.mean(inside == label)) >= share

"""The labels (``truth.json``, ``armlab.vision.truth``) of a simulated frame, from the world it was rendered
from (image px; world frame, mm).

A column is a piece nothing rests on (its top) and the pieces under it down to the board (through the piece
each rests on most widely, ``contacts.column_below``). Every piece of a column whose top shows is labelled at the
pixel of the top's face centre — the centre of the piece's top face (of its highest part, for a tool; of the
middle piece of cord on the board, for a cable) projected through the frame's camera with its lens distortion —
as real labels carry the blocks hidden under a stack's top. How much of the top face shows is read from the
render's label image: at least ``VISIBLE_SHARE`` of it, the column is labelled as it is; from ``UNSURE_SHARE``,
its pieces are ``unsure`` (most of the top hidden under the arm or a hand); less, it is left out. Six-colour cubes
are ``cube`` with their size; everything else (cubes of other colours, bars, cylinders, tools, cables …) is a
``distractor`` with its colour or ``other``. Hands and elevated-tag pedestals are listed as excluded.
``calibration_ok`` says whether at least three board tags show whole (``TAG_VISIBLE_SHARE`` of their detection
square).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.hardware.sim import props
from armlab.hardware.sim.contacts import TOUCH_MM, column_below, contact, polygon_gap, touching
from armlab.hardware.sim.layout_check import board_outline, on_board, tag_square
from armlab.hardware.sim.objects import COLORS, SimObject
from armlab.hardware.sim.polygons import convex_hull, inside_depth, polygon_centroid
from armlab.hardware.sim.render import LABEL_OBJECT, LABEL_TAG, CameraModel, RenderResult
from armlab.vision.truth import LABEL_COLOR, Piece, Truth

VISIBLE_SHARE = 0.6
UNSURE_SHARE = 0.05
TAG_VISIBLE_SHARE = 0.99
EXCLUDED_KINDS = ("hand", "pedestal")
LABELLER_NOTES = (
    "Simulated frame: labels computed from the world the frame was rendered from, not by hand. u, v = the centre "
    "of each column's top face (a tool's highest part; a cable's middle piece of cord on the board) projected "
    "through the frame's true camera with its lens distortion; the pieces under a top carry the top's pixel. A "
    f"top is labelled when at least {VISIBLE_SHARE:.0%} of its face shows in the render's label image, 'unsure' "
    f"(with the pieces under it) from {UNSURE_SHARE:.0%}, left out below that. Cubes of the six colours are "
    "'cube', every other piece a 'distractor' (its colour when one of the six, else 'other'). touching = a "
    f"piece of another column within {TOUCH_MM:g} mm sideways at an overlapping height. calibration_ok = at "
    f"least three board tags with {TAG_VISIBLE_SHARE:.0%} of their detection square in view."
)


def _camera(result: RenderResult) -> CameraModel:
    height, width = result.labels.shape
    return CameraModel(width, height, result.K, result.distortion, result.T_world_camera)


def _visible_share(camera: CameraModel, labels: np.ndarray, polygon: np.ndarray, label: int) -> float:
    """Share of the pixels inside the projection of a world ``polygon`` (N×3) that show ``label``."""
    uv, z = camera.project(polygon)
    if np.any(z <= 0):
        return 0.0
    mask = np.zeros(labels.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(uv).astype(np.int32), 1)
    inside = labels[mask > 0]
    return float(np.mean(inside == label)) if inside.size else 0.0


def top_patch(obj: SimObject) -> np.ndarray:
    """The polygon (N×3 world mm) of the top face of ``obj`` that its label marks (module docstring)."""
    if obj.kind not in props.PROP_KINDS:
        return np.column_stack([obj.footprint, np.full(len(obj.footprint), obj.top)])
    boxes = props.part_corners(obj)
    if obj.kind == "cable":
        flat = [c for c in boxes if c[:, 2].min() >= -1e-6] or boxes
        box = flat[len(flat) // 2]
    else:
        box = max(boxes, key=lambda c: c[:, 2].max())
    outline = convex_hull(box[:, :2])
    return np.column_stack([outline, np.full(len(outline), box[:, 2].max())])


def _face_centre(face: np.ndarray) -> np.ndarray:
    return np.array([*polygon_centroid(face[:, :2]), face[0, 2]])


def _kind_color_size(obj: SimObject) -> tuple[str, str, str | None]:
    color = LABEL_COLOR.get(obj.color, obj.color) if obj.color in COLORS else "other"
    if obj.kind == "cube" and obj.color in COLORS:
        return "cube", color, obj.size
    return "distractor", color, None


def _describe(obj: SimObject) -> str:
    """E.g. "large violet bar standing (object 7)", in the labels' colour names."""
    color = LABEL_COLOR.get(obj.color, obj.color)
    if obj.kind in props.PROP_KINDS:
        return f"{color} {obj.kind.replace('_', ' ')} (object {obj.id})"
    pose = " lying on its side" if not obj.upright else " standing" if obj.dims[2] > obj.dims[0] else ""
    return f"{obj.size} {color} {obj.kind}{pose} (object {obj.id})"


def _against(obj: SimObject, board: BoardLayout) -> list[str]:
    """Where ``obj`` stands against a tag's edge or the board's edge."""
    where = [f"against tag {t.id}" for t in board.tags if polygon_gap(obj.footprint, tag_square(t)) <= TOUCH_MM]
    poly = obj.footprint
    (x_min, x_max), (y_min, y_max) = board.extent_x, board.extent_y
    edges = {"left": poly[:, 0].min() - x_min, "right": x_max - poly[:, 0].max(),
             "near": poly[:, 1].min() - y_min, "far": y_max - poly[:, 1].max()}
    return where + [f"against the board's {name} edge" for name, d in edges.items() if d <= TOUCH_MM]


def _hand_note(hand: SimObject) -> str:
    direction = (math.cos(hand.yaw), math.sin(hand.yaw))
    edge = ("right" if direction[0] < 0 else "left") if abs(direction[0]) > abs(direction[1]) else "far"
    return f"a hand and forearm reaching in from the board's {edge} edge, {hand.bottom:.0f} mm above the board"


def frame_truth(result: RenderResult, board: BoardLayout = DEFAULT_BOARD) -> Truth:
    """The labels of a rendered frame (module docstring); ``board`` is the world's (its tags the board tags)."""
    camera = _camera(result)
    objects = list(result.objects)
    pieces = [o for o in objects if o.kind not in EXCLUDED_KINDS]
    bodies = [o for o in pieces if not o.scenery]
    tops = [o for o in pieces if not any(len(contact(p, o)) for p in bodies)]
    labelled, hidden, unsure, done = [], 0, 0, set()
    for top in sorted(tops, key=lambda o: o.id):
        column = [o for o in column_below(top, bodies) if o.id not in done]
        done.update(o.id for o in column)
        face = top_patch(top)
        share = _visible_share(camera, result.labels, face, LABEL_OBJECT + top.id)
        if share < UNSURE_SHARE:
            hidden += 1
            continue
        unsure += share < VISIBLE_SHARE
        u, v = camera.project(_face_centre(face)[None])[0][0]
        for depth, obj in enumerate(column):
            labelled.append(_label(obj, column, depth, share, (u, v), camera, pieces, board))
    excluded = ["the RX200 arm (bottom centre)"]
    excluded += [_hand_note(o) for o in objects if o.kind == "hand"]
    excluded += [f"elevated-tag pedestal (object {o.id})" for o in objects if o.kind == "pedestal"]
    notes = LABELLER_NOTES + (f" This frame: {unsure} columns unsure, {hidden} left out as hidden."
                              if unsure or hidden else "")
    return Truth(tuple(labelled), _tags_in_view(camera, result.labels, board.tags) >= 3, tuple(excluded), notes)


def _label(obj: SimObject, column: list[SimObject], depth: int, share: float, uv, camera: CameraModel,
           pieces: list[SimObject], board: BoardLayout) -> Piece:
    """The label of ``obj``, ``depth`` pieces under its column's top (``column[0]``)."""
    kind, color, size = _kind_color_size(obj)
    centre = _face_centre(top_patch(obj))
    notes = [_describe(obj), f"top {obj.top:.0f} mm above the board"]
    notes += _against(obj, board) if on_board(obj, board) else ["runs off the board"]
    if obj.kind == "cube" and obj.upright:
        notes.append(f"turned {(math.degrees(obj.yaw) + 45.0) % 90.0 - 45.0:.0f}°")
    if depth:
        own = camera.project(centre[None])[0][0]
        notes.append(f"under {_describe(column[0])}; its own top centre at px ({own[0]:.0f}, {own[1]:.0f})")
    if share < VISIBLE_SHARE:
        kind = "unsure"
        notes.append(f"only {share:.0%} of its column's top face shows (under the arm or a hand)")
    over_board = inside_depth(board_outline(board), centre) >= -1e-6
    return Piece(float(uv[0]), float(uv[1]), kind, color, size, len(column) - 1 - depth, bool(over_board),
                 any(touching(obj, o) for o in pieces), "; ".join(notes))


def _tags_in_view(camera: CameraModel, labels: np.ndarray, tags) -> int:
    """How many board tags show their whole detection square."""
    return sum(_visible_share(camera, labels, t.corners(), LABEL_TAG + t.id) >= TAG_VISIBLE_SHARE for t in tags)

"""Block labels on a rendered frame: beside the block's top face (never over it), inside the image, light text
on a dark box."""

import math

import cv2
import numpy as np
import pytest

from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.vision.block_drawing import LABEL_BOX_BGR, draw_detections
from armlab.vision.blocks import Block, Detections, detect_blocks
from armlab.vision.calibration import calibrate


@pytest.fixture(scope="module")
def scene(tag_detector):
    """A frame of one large red block turned 30°, its calibration and detections."""
    block = SimObject(1, "cube", "red", "large", 120.0, 200.0, 0.0, math.radians(30.0),
                      default_dims("cube", "large"))
    frame, _ = simulated_frame([block], camera_seed=21)
    cal = calibrate(frame, detector=tag_detector)
    return frame, cal, detect_blocks(frame, cal)


def _face(cal, block, shape) -> np.ndarray:
    """Mask of the block's projected top face."""
    mask = np.zeros(shape[:2], np.uint8)
    cv2.fillPoly(mask, [np.round(cal.world_to_pixel(block.corners())).astype(np.int32)], 255)
    return mask > 0


def _label_box(drawn, original):
    """(x, y, w, h) of the label box: the changed pixels of the box's colour."""
    box = np.all(drawn == LABEL_BOX_BGR, axis=2) & np.any(drawn != original, axis=2)
    assert box.sum() > 100, "a label box is drawn"
    return cv2.boundingRect(box.view(np.uint8))


def _check_label(drawn, original, face):
    x, y, w, h = _label_box(drawn, original)
    height, width = face.shape
    assert x >= 1 and y >= 1 and x + w <= width - 1 and y + h <= height - 1, "the whole box is in the image"
    assert not face[y:y + h, x:x + w].any(), "the label leaves the block's top face clear"
    grey = cv2.cvtColor(drawn[y:y + h, x:x + w], cv2.COLOR_BGR2GRAY)
    assert np.median(grey) < 40 and np.count_nonzero(grey > 200) > 20, "light text on a dark box"
    return x, y, w, h


def test_a_detected_blocks_label_lies_beside_its_face_with_contrast(scene):
    frame, cal, found = scene
    [block] = found.blocks
    drawn = draw_detections(frame.color, found, cal)
    face = _face(cal, block, frame.color.shape)
    _check_label(drawn, frame.color, face)
    interior = cv2.erode(face.view(np.uint8), np.ones((9, 9), np.uint8)) > 0
    u, v = np.round(cal.world_to_pixel([[block.x, block.y, block.z]])[0]).astype(int)
    interior[v - 5:v + 6, u - 5:u + 6] = False
    assert interior.sum() > 500
    assert np.array_equal(drawn[interior], frame.color[interior]), "only the outline and centre dot mark the face"


@pytest.mark.parametrize("edge", ["right", "left", "top", "bottom"])
def test_a_label_at_the_image_edge_stays_inside_and_off_the_face(scene, edge):
    """A block drawn where the image ends on one side: its label stays inside the image, clear of the face (left
    of it at the right edge, right of it elsewhere)."""
    frame, cal, found = scene
    [block] = found.blocks
    height, width = frame.color.shape[:2]
    target = {"right": (width - 25, height / 2), "left": (25, height / 2), "top": (width / 2, 25),
              "bottom": (width / 2, height - 25)}[edge]
    x, y = _world_at(cal, target, block.z)
    near_edge = Block(block.color, block.size, x, y, block.z, block.yaw, 0, 1.0, block.edge_mm)
    drawn = draw_detections(frame.color, Detections((near_edge,)), cal)
    face = _face(cal, near_edge, frame.color.shape)
    assert face.any()
    bx, _, bw, _ = _check_label(drawn, frame.color, face)
    fx, _, fw, _ = cv2.boundingRect(face.view(np.uint8))
    assert bx + bw <= fx if edge == "right" else bx >= fx + fw


def _world_at(cal, pixel, z):
    """World (x, y) mm at height ``z`` seen at ``pixel``, by Newton steps on the projection."""
    xy = np.array([0.0, 200.0])
    for _ in range(20):
        here = cal.world_to_pixel([[*xy, z]])[0]
        step = 1e-3
        jacobian = np.column_stack([(cal.world_to_pixel([[*(xy + d), z]])[0] - here) / step
                                    for d in (np.array([step, 0.0]), np.array([0.0, step]))])
        xy = xy + np.linalg.solve(jacobian, np.asarray(pixel, float) - here)
    return xy

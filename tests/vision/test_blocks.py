"""Block detection on simulated frames against the world's ground truth (mm, deg).

Tolerances: position of a top face ≤ 3 mm (x, y and z), yaw ≤ 3° (modulo 90°), colour, size and stack level
exact. The camera pose is fixed per seed, so one calibration per seed serves every scene.
"""

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.errors import CalibrationError, HardwareError
from armlab.hardware.camera import Frame
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.hardware.sim.render import LABEL_ARM, LABEL_OBJECT, CameraModel, Renderer, lab_camera, lab_extrinsic
from armlab.hardware.sim.scenes import SCENES, checkpoint_stacks, make_scene
from armlab.hardware.sim.sim_board import elevated_tags
from armlab.hardware.sim.station_look import StationLook
from armlab.hardware.sim.world import World
from armlab.kinematics.transforms import invert
from armlab.planning.approach import LOOK
from armlab.vision.block_drawing import draw_detections
from armlab.vision.block_scoring import column_tops, match_blocks
from armlab.vision.block_tracker import BlockTracker
from armlab.vision.blocks import Block, Detections, detect_blocks
from armlab.vision.calibration import calibrate
from armlab.vision.face_candidates import Registration
from armlab.vision.heightmap import world_maps

DEPTH_ERRORS = {"depth_bias_mm": 6.0, "depth_tilt_deg": (-1.3, 0.5)}
"""The depth errors of a real station: an offset and the depth cloud tilted against the colour camera."""
CAMERAS = (None, 21, 33)
REACH_POSE = np.array([0.35, 0.25, 0.35, 0.9, 0.0])
"""The arm stretched forward over the board, gripper down (rad)."""
ASIDE_POSE = np.array([math.pi / 2, -1.80, 1.55, 0.8, 0.0])
"""The sleep pose turned to the side, clear of the tower in front of the arm (rad)."""


@pytest.fixture(scope="module")
def calibration_for(tag_detector):
    """A calibration per camera seed, from an empty board with depth errors, made once."""
    cache = {}

    def get(camera_seed):
        if camera_seed not in cache:
            frame, _ = simulated_frame(camera_seed=camera_seed, **DEPTH_ERRORS)
            cache[camera_seed] = calibrate(frame, detector=tag_detector)
        return cache[camera_seed]

    return get


def _visible(result, min_pixels: int = 100) -> set[int]:
    ids, counts = np.unique(result.labels, return_counts=True)
    return {int(i) - LABEL_OBJECT for i, c in zip(ids, counts, strict=True) if i >= LABEL_OBJECT and c >= min_pixels}


def _assert_matches_truth(detections, objects, result):
    """Every visible column top that is a cube is found right; nothing else is reported as a block; every
    visible non-cube is reported as a distractor of its kind."""
    tops = column_tops(objects, _visible(result))
    cubes = [t for t in tops if t.obj.kind == "cube"]
    matches, missed = match_blocks(list(detections.blocks), cubes)
    assert not missed, f"missed {[(t.obj.color, t.obj.size, t.stack_level) for t in missed]}"
    for m in matches:
        assert m.truth is not None, f"false block {m.block}"
        truth = m.truth.obj
        assert (m.block.color, m.block.size, m.block.stack_level) == (truth.color, truth.size, m.truth.stack_level)
        assert m.position_mm <= 3.0, f"{m.block} vs {truth}: {m.position_mm:.1f} mm"
        assert m.yaw_deg <= 3.0, f"{m.block} vs {truth}: {m.yaw_deg:.1f}°"
    for t in tops:
        if t.obj.kind != "cube":
            near = [d for d in detections.distractors if math.hypot(d.x - t.obj.x, d.y - t.obj.y) < 20.0]
            assert [d.kind for d in near] == [t.obj.kind], f"{t.obj.kind} at ({t.obj.x:.0f}, {t.obj.y:.0f})"


EVENT_LEVELS = [(name, level) for name, event in SCENES.items() for level in event.levels]


@pytest.mark.parametrize("name, level", EVENT_LEVELS)
def test_every_event_level_matches_ground_truth(name, level, calibration_for):
    """Each level of every event, cycling through three camera poses and lighting seeds."""
    index = EVENT_LEVELS.index((name, level))
    camera = CAMERAS[index % len(CAMERAS)]
    objects = make_scene(name, level, seed=index)
    frame, result = simulated_frame(objects, camera_seed=camera, seed=100 + index, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibration_for(camera))
    _assert_matches_truth(detections, objects, result)
    assert len(detections.blocks) >= 1


@pytest.mark.parametrize("height", [4, 6])
def test_stacks_come_out_as_their_top_block_with_its_level(height, calibration_for):
    """The handout's checkpoint towers: only the top is visible; it carries the count of blocks under it."""
    objects = checkpoint_stacks((height,))[height]
    frame, result = simulated_frame(objects, camera_seed=21, joints=ASIDE_POSE, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibration_for(21))
    _assert_matches_truth(detections, objects, result)
    assert sorted(b.stack_level for b in detections.blocks) == [height - 1] * 4
    assert not detections.distractors


def _cube(oid, color, size, x, y, z=0.0, yaw=0.0):
    return SimObject(oid, "cube", color, size, x, y, z, yaw, default_dims("cube", size))


def test_a_camera_with_lens_distortion(tag_detector):
    """The lab's checkerboard distortion; the frame's K and distortion go into the calibration."""
    model = CameraModel(distortion=np.array([0.1226, -0.1934, 0.0041, 0.0073, 0.0]),
                        T_world_camera=invert(lab_extrinsic(3)))
    objects = make_scene("line_em_up", 3, seed=4)
    frame, result = simulated_frame(objects, camera=model, seed=5, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibrate(frame, detector=tag_detector))
    _assert_matches_truth(detections, objects, result)


@pytest.mark.parametrize("look", [pytest.param(StationLook.ideal(), id="clean"), pytest.param(
    None, id="station", marks=pytest.mark.xfail(strict=True, reason=(
        "known limitation: on a real station's depth (registered toward the image centre, edges fattened) the "
        "large block beside a small-on-large takes in the lower block's rim and reads as one long face")))])
def test_touching_blocks_are_separated(look, tag_detector):
    """Side by side: two large of different colours, two large of one colour, a small against a large, and a
    small on a large against a large (different heights)."""
    L, S = 38.0, 25.0
    objects = [
        _cube(1, "red", "large", -150.0, 150.0), _cube(2, "blue", "large", -150.0 + L, 150.0),
        _cube(3, "green", "large", 100.0, 250.0), _cube(4, "green", "large", 100.0, 250.0 + L),
        _cube(5, "yellow", "large", 150.0, 100.0), _cube(6, "purple", "small", 150.0 + (L + S) / 2, 100.0),
        _cube(7, "orange", "large", -220.0, 300.0), _cube(8, "red", "small", -220.0, 300.0, z=L),
        _cube(9, "blue", "large", -220.0 + L, 300.0),
    ]
    empty, _ = simulated_frame(look=look, **DEPTH_ERRORS)
    frame, result = simulated_frame(objects, look=look, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibrate(empty, detector=tag_detector))
    _assert_matches_truth(detections, objects, result)
    assert len(detections.blocks) == 8
    assert not detections.distractors


def test_distractors_are_never_blocks_and_are_told_apart(calibration_for):
    """Cylinders (a small cube's top, twice as tall), triangles, arches and semicircles of both sizes."""
    kinds = [("cylinder", "small"), ("cylinder", "large"), ("triangle", "small"), ("triangle", "large"),
             ("arch", "large"), ("semicircle", "large")]
    objects = [SimObject(i + 1, kind, "red" if i % 2 else "blue", size, -250.0 + 100.0 * i, 200.0 - 40.0 * (i % 2),
                         0.0, 0.3 * i, default_dims(kind, size)) for i, (kind, size) in enumerate(kinds)]
    objects.append(_cube(20, "green", "small", 0.0, 320.0))
    frame, result = simulated_frame(objects, camera_seed=33, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibration_for(33))
    _assert_matches_truth(detections, objects, result)
    assert [b.color for b in detections.blocks] == ["green"]
    assert sorted(d.kind for d in detections.distractors) == sorted(k for k, _ in kinds)


def test_pieces_of_no_block_colour_are_distractors(calibration_for):
    """A grey cube's pixels hold no colour class at all: it is still seen, as a piece of another colour."""
    objects = [_cube(1, "gray", "large", -150.0, 250.0), _cube(2, "gray", "small", 150.0, 250.0),
               _cube(3, "green", "small", 0.0, 320.0)]
    frame, _ = simulated_frame(objects, camera_seed=21, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibration_for(21))
    assert [b.color for b in detections.blocks] == ["green"]
    for cube in objects[:2]:
        near = [d for d in detections.distractors if math.hypot(d.x - cube.x, d.y - cube.y) < 10.0]
        assert [(d.kind, d.color) for d in near] == [("other", "other")], near


def test_pedestals_and_elevated_tags_are_not_blocks(calibration_for):
    tags, pedestals = elevated_tags()
    objects = [*pedestals, _cube(1, "orange", "large", 100.0, 250.0)]
    frame, result = simulated_frame(objects, tags=DEFAULT_BOARD.tags + tags, camera_seed=21, **DEPTH_ERRORS)
    detections = detect_blocks(frame, calibration_for(21))
    assert [(b.color, b.size) for b in detections.blocks] == [("orange", "large")]
    assert all(d.kind == "other" for d in detections.distractors)


def test_the_arm_is_masked_by_its_joint_angles(calibration_for):
    """With the arm reaching over the board nothing is reported on it; without joint angles (a frame from
    another program) it is still left out: everything standing on the board joined to its base is the arm."""
    objects = [_cube(1, "red", "large", -200.0, 250.0), _cube(2, "blue", "small", 250.0, 150.0)]
    frame, result = simulated_frame(objects, camera_seed=None, joints=REACH_POSE, **DEPTH_ERRORS)
    assert np.count_nonzero(result.labels == LABEL_ARM) > 20000
    cal = calibration_for(None)
    detections = detect_blocks(frame, cal)
    _assert_matches_truth(detections, objects, result)
    assert len(detections.blocks) == 2 and not detections.distractors
    unmasked = detect_blocks(replace(frame, joints=None), cal)
    _assert_matches_truth(unmasked, objects, result)
    assert len(unmasked.blocks) == 2 and not unmasked.distractors


@pytest.mark.parametrize("look", [pytest.param(StationLook.ideal(), id="clean"),
                                  pytest.param(StationLook.sample(21), id="station")])
def test_a_still_scene_gives_the_same_detections_frame_after_frame(look, tag_detector):
    objects = make_scene("line_em_up", 3, seed=7)
    renderer = Renderer(lab_camera(21), seed=4, look=look, **DEPTH_ERRORS)
    world = World(objects=objects, tags=DEFAULT_BOARD.tags)
    frames = [renderer.render(world, np.array([0.0, -1.80, 1.55, 0.8, 0.0]), 40.0) for _ in range(3)]
    empty = renderer.render(World(tags=DEFAULT_BOARD.tags), np.array([0.0, -1.80, 1.55, 0.8, 0.0]), 40.0)
    cal = calibrate(Frame(empty.color, empty.depth, empty.K, empty.distortion), detector=tag_detector)
    runs = [detect_blocks(Frame(r.color, r.depth, r.K, r.distortion, joints=r.joints, gripper_mm=40.0), cal)
            for r in frames]
    first = runs[0]
    frame0 = Frame(frames[0].color, frames[0].depth, frames[0].K, joints=frames[0].joints, gripper_mm=40.0)
    assert detect_blocks(frame0, cal) == first, "deterministic for one frame"
    for other in runs[1:]:
        assert [(b.color, b.size, b.stack_level) for b in other.blocks] == [
            (b.color, b.size, b.stack_level) for b in first.blocks]
        for a, b in zip(first.blocks, other.blocks, strict=True):
            assert math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) < 1.5
            assert abs((a.yaw - b.yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4) < math.radians(3.0)


def test_tracker_smooths_position_and_keeps_classes_with_hysteresis():
    tracker = BlockTracker(alpha=0.5, switch_frames=3)
    base = Block("orange", "large", 100.0, 200.0, 38.0, math.radians(44.0), 0, 0.9, 38.0)
    assert tracker.update(Detections((base,))).blocks == (base,)
    flicker = replace(base, color="red", x=102.0, yaw=math.radians(-44.0))
    out = tracker.update(Detections((flicker,))).blocks[0]
    assert out.color == "orange" and out.x == pytest.approx(101.0)
    assert out.yaw == pytest.approx(math.pi / 4), "yaw is blended across the ±45° wrap"
    for _ in range(2):
        out = tracker.update(Detections((flicker,))).blocks[0]
    assert out.color == "red", "a class seen in three frames in a row wins"
    moved = replace(base, x=300.0)
    assert tracker.update(Detections((moved,))).blocks[0].x == 300.0, "a moved block starts a new track"


def test_height_maps_agree_with_pixel_to_world(calibration_for):
    cal = calibration_for(33)
    maps = world_maps(cal)
    assert world_maps(cal) is maps, "cached per calibration"
    rng = np.random.default_rng(0)
    rows, cols = rng.integers(0, cal.height, 50), rng.integers(0, cal.width, 50)
    depth = rng.uniform(800.0, 1100.0, 50)
    expected = cal.pixel_to_world(np.column_stack([cols, rows]), depth)
    np.testing.assert_allclose(maps.points(depth, rows, cols), expected, atol=0.05)


def test_a_registration_move_past_the_image_edge_stops_at_the_edge(calibration_for):
    """A tall pile far out puts a top face's pixel near the image's edge; its colour's move outward ends there."""
    cal = calibration_for(33)
    maps = world_maps(cal)
    face = SimpleNamespace(z=400.0, centre=np.array([-300.0, 180.0]))
    near_edge, outward = np.array([cal.width - 2.0, 10.0]), np.array([1.0, 0.0])
    past = Registration(near_edge, outward, 700.0, None).centre(face, maps, 0.05)  # 35 px on, 33 past the edge
    to_edge = Registration(near_edge, outward, 20.0, None).centre(face, maps, 0.05)  # 1 px on: the last column
    np.testing.assert_allclose(past, to_edge)


def test_drawing_marks_blocks_and_distractors(calibration_for):
    objects = make_scene("sort_n_stack", 3, seed=2)
    frame, _ = simulated_frame(objects, camera_seed=21, **DEPTH_ERRORS)
    cal = calibration_for(21)
    detections = detect_blocks(frame, cal)
    assert detections.blocks and detections.distractors
    drawn = draw_detections(frame.color, detections, cal)
    assert drawn.shape == frame.color.shape and not np.shares_memory(drawn, frame.color)
    changed = np.any(drawn != frame.color, axis=2)
    for thing in (*detections.blocks, *detections.distractors):
        u, v = np.round(cal.world_to_pixel([[thing.x, thing.y, thing.z]])[0]).astype(int)
        assert changed[v - 15 : v + 15, u - 15 : u + 15].any()


def test_bad_input_gives_clear_errors(calibration_for):
    frame, _ = simulated_frame(camera_seed=None, noise=False)
    with pytest.raises(CalibrationError, match="calibrat"):
        detect_blocks(frame, None)
    with pytest.raises(HardwareError, match="depth image is empty"):
        detect_blocks(replace(frame, depth=np.zeros_like(frame.depth)), calibration_for(None))
    small = replace(frame, color=frame.color[::2, ::2], depth=frame.depth[::2, ::2])
    with pytest.raises(CalibrationError, match="1280×720"):
        detect_blocks(small, calibration_for(None))


@pytest.mark.parametrize("pieces", range(1, 7))
def test_each_stage_of_an_arch_and_semicircle_rectangle_shows_its_top_piece(calibration_for, pieces):
    """Semicircle, arch over it, semicircle on the arch, …: one distractor, the top piece, with its centre
    (a semicircle's from its whole body) within 2.5 mm, its top within 4 mm (a crown reads a little low) and its
    axis within 3°: the ridge of a semicircle, the span of an arch."""
    colors = ["red", "orange", "yellow", "green", "blue", "purple"]
    for x, y, yaw in ((-150.0, 230.0, 0.4), (150.0, 230.0, 1.9)):
        objects = [SimObject(i + 1, "semicircle" if i % 2 == 0 else "arch", colors[i], "large", x, y, 38.0 * (i // 2),
                             yaw, default_dims("semicircle" if i % 2 == 0 else "arch")) for i in range(pieces)]
        frame, _ = simulated_frame(objects, camera_seed=21, **DEPTH_ERRORS)
        detections = detect_blocks(frame, calibration_for(21))
        top = objects[-1]
        assert not detections.blocks
        assert [(d.kind, d.color) for d in detections.distractors] == [(top.kind, top.color)]
        seen = detections.distractors[0]
        assert math.hypot(seen.x - x, seen.y - y) < 2.5
        assert abs(seen.z - top.top) < 4.0
        axis = yaw + (math.pi / 2 if top.kind == "semicircle" else 0.0)
        assert abs((seen.yaw - axis + math.pi / 2) % math.pi - math.pi / 2) < math.radians(3.0)


@pytest.mark.parametrize("camera_seed", [1, 3])
def test_a_tower_top_in_front_of_the_arm_is_seen(tag_detector, camera_seed):
    """From the look pose the arm's silhouette covers the top of a 12-block tower at (0, 203) for these camera
    poses; the top is nearer the camera than the arm, so it is still found, at its level."""
    frame, _ = simulated_frame(camera_seed=camera_seed, **DEPTH_ERRORS)
    cal = calibrate(frame, detector=tag_detector)
    objects = [_cube(i + 1, ("red", "blue", "green")[i % 3], "large", 0.0, 203.0, 38.0 * i) for i in range(12)]
    frame, _ = simulated_frame(objects, camera_seed=camera_seed, joints=LOOK, gripper_mm=40.0, **DEPTH_ERRORS)
    detections = detect_blocks(frame, cal)
    assert [(b.color, b.size, b.stack_level) for b in detections.blocks] == [("green", "large", 11)]
    assert math.hypot(detections.blocks[0].x, detections.blocks[0].y - 203.0) < 3.0

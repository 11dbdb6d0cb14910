"""The synthetic RGB-D camera against ground truth: projection, tags, blocks, the arm, caching, depth options."""

import math

import numpy as np
import pytest

from armlab.hardware.sim import props
from armlab.hardware.sim.camera import SimCamera
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.hardware.sim.render import (
    LABEL_ARM,
    LABEL_BOARD,
    LABEL_OBJECT,
    LABEL_TABLE,
    LABEL_TAG,
    CameraModel,
    Renderer,
    lab_camera,
    lab_extrinsic,
)
from armlab.hardware.sim.sim_board import vertical_lines
from armlab.hardware.sim.station_look import StationLook
from armlab.hardware.sim.tags import tag_bitmap
from armlab.hardware.sim.workcell import ARM_SERVO_IDS, Workcell
from armlab.hardware.sim.world import World
from armlab.kinematics import joint_frames
from armlab.kinematics.arm_shape import arm_solids
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.transforms import invert
from armlab.vision.apriltags import TagDetector

CLEAN = StationLook.ideal()
"""The clean look: these tests check the renderer's geometry, labels and sensor model (the sampled stations'
looks are checked in test_station_look.py)."""

Q_AWAY = SLEEP
"""Arm folded over its base, clear of the test blocks and tags."""


def make_world() -> World:
    objects = [
        SimObject(1, "cube", "red", "large", 120.0, 180.0, 0.0, 0.4, default_dims("cube")),
        SimObject(2, "cylinder", "green", "large", -150.0, 300.0, 0.0, 0.0, default_dims("cylinder")),
        SimObject(3, "arch", "orange", "large", 200.0, 350.0, 0.0, 0.3, default_dims("arch")),
        SimObject(4, "semicircle", "purple", "large", 0.0, 380.0, 0.0, 0.0, default_dims("semicircle")),
        SimObject(5, "triangle", "yellow", "large", 300.0, 150.0, 0.0, 1.0, default_dims("triangle")),
    ]
    return World(objects)


def pixel(model: CameraModel, point) -> tuple[np.ndarray, float]:
    """The ideal pinhole projection K·T_camera_world·X (px) and the camera z (mm) of a world point."""
    p = model.T_camera_world @ np.append(np.asarray(point, float), 1.0)
    uv = (model.K @ p[:3])[:2] / p[2]
    return uv, float(p[2])


def at(image: np.ndarray, uv) -> int | float:
    return image[int(round(uv[1])), int(round(uv[0]))]


@pytest.fixture(scope="module")
def clean():
    """A noise-free renderer (no lighting variation) and its frame of the test world with the arm away."""
    world = make_world()
    renderer = Renderer(lab_camera(), noise=False, lighting=False, look=CLEAN)
    return world, renderer, renderer.render(world, Q_AWAY, 40.0)


def test_lab_camera_pose_is_like_the_lab():
    for seed in (None, 1, 2, 3):
        E = lab_extrinsic(seed)
        assert 150 <= E[1, 3] <= 190 and 1000 <= E[2, 3] <= 1050
        tilt = math.degrees(math.acos(-E[2, 2]))
        assert 7.5 <= tilt <= 15.5
        assert np.allclose(lab_camera(seed).T_camera_world, E)


def test_world_points_land_where_the_extrinsic_predicts(clean):
    world, renderer, frame = clean
    cube = world.get(1)
    for point, label in (((cube.x, cube.y, cube.dims[2]), LABEL_OBJECT + 1), ((-60.0, 420.0, 0.0), LABEL_BOARD)):
        uv, z = pixel(renderer.model, point)
        assert at(frame.labels, uv) == label
        assert abs(float(at(frame.depth, uv)) - z) <= 1.0
    noisy = Renderer(lab_camera(), seed=3, look=CLEAN).render(world, Q_AWAY, 40.0)
    uv, z = pixel(renderer.model, (-60.0, 420.0, 0.0))
    u, v = np.round(uv).astype(int)
    patch = noisy.depth[v - 3 : v + 4, u - 3 : u + 4].astype(float)
    assert abs(np.median(patch[patch > 0]) - z) <= 2.0
    assert 0.5 < np.std(patch[patch > 0]) < 6.0


def test_the_board_drawn_is_the_layouts_extent_with_its_grid_lines_to_the_edges(clean):
    world, renderer, frame = clean
    (x0, x1), (y0, y1) = world.board.extent_x, world.board.extent_y
    for x, y in ((x0 + 3, 300.0), (x1 - 3, 300.0), (-225.0, y1 - 3), (225.0, y0 + 3)):
        assert at(frame.labels, pixel(renderer.model, (x, y, 0.0))[0]) == LABEL_BOARD, (x, y)
    for x, y in ((x0 - 8, 300.0), (x1 + 8, 300.0), (-225.0, y1 + 8), (225.0, y0 - 8)):
        assert at(frame.labels, pixel(renderer.model, (x, y, 0.0))[0]) == LABEL_TABLE, (x, y)
    grey = frame.color.mean(axis=2)

    def grey_at(x, y):
        return at(grey, pixel(renderer.model, (x, y, 0.0))[0])

    cell = grey_at(-225.0, 450.0)
    for x in vertical_lines(world.board):
        assert grey_at(x - 0.5 * np.sign(x), 450.0) < cell - 20, f"no grid line at x = {x} mm"


def test_board_tags_are_detected_at_their_projections():
    world = World()
    renderer = Renderer(lab_camera(seed=5), seed=5, look=CLEAN)
    frame = renderer.render(world, Q_AWAY, 40.0)
    found = {d.id: d for d in TagDetector(quad_decimate=1.0).detect(frame.color)}
    assert sorted(found) == [1, 2, 3, 4]
    for tag in world.tags:
        uv, _ = renderer.model.project(tag.corners())
        assert np.abs(found[tag.id].corners - uv).max() < 0.5
        assert at(frame.labels, uv.mean(axis=0)) == LABEL_TAG + tag.id


def test_cube_top_face_label_and_depth_match_its_pose(clean):
    world, renderer, frame = clean
    cube = world.get(1)
    half = 0.4 * cube.dims[0]
    grid = np.linspace(-half, half, 5)
    T = cube.pose()
    top = [T @ np.array([a, b, cube.dims[2], 1.0]) for a in grid for b in grid]
    for point in top:
        uv, z = pixel(renderer.model, point[:3])
        assert at(frame.labels, uv) == LABEL_OBJECT + 1
        assert abs(float(at(frame.depth, uv)) - z) <= 1.0
    colour = frame.color[frame.labels == LABEL_OBJECT + 1].mean(axis=0)
    assert colour[2] > 2 * colour[1] and colour[2] > 2 * colour[0]


def test_every_object_kind_is_drawn(clean):
    world, renderer, frame = clean
    for obj in world.objects:
        uv, _ = pixel(renderer.model, (obj.x, obj.y, obj.dims[2] * 0.99))
        assert at(frame.labels, uv) == LABEL_OBJECT + obj.id, obj.kind


def test_the_arm_appears_where_its_joints_put_it_and_follows_them(clean):
    world, renderer, _ = clean
    q = np.array([0.2, 0.3, 0.2, 1.2, 0.0])
    first = renderer.render(world, q, 50.0)
    wrist = arm_solids(q, 50.0)[5]
    assert wrist.name == "wrist"
    uv, z = pixel(renderer.model, wrist.pose[:3, 3])
    assert at(first.labels, uv) == LABEL_ARM
    assert 0 < at(first.depth, uv) < z
    assert np.median(first.color[first.labels == LABEL_ARM]) < 60
    q2 = q + np.array([0.6, 0.0, 0.0, 0.0, 0.0])
    second = renderer.render(world, q2, 50.0)
    assert at(second.labels, uv) != LABEL_ARM
    uv2, _ = pixel(renderer.model, arm_solids(q2, 50.0)[5].pose[:3, 3])
    assert at(second.labels, uv2) == LABEL_ARM


def test_static_scene_is_cached_and_follows_moving_objects():
    world = make_world()
    renderer = Renderer(lab_camera(), noise=False, look=CLEAN)
    renderer.render(world, Q_AWAY, 40.0)
    renderer.render(world, Q_AWAY + 0.05, 40.0)
    assert renderer.static_renders == 1
    uv_old, _ = pixel(renderer.model, (120.0, 180.0, 38.0))
    uv, _ = pixel(renderer.model, (-200.0, 120.0, 38.0))
    for step in range(5):
        world.move(1, x=-200.0 + step, y=120.0)
        frame = renderer.render(world, Q_AWAY, 40.0)
        assert at(frame.labels, uv) == LABEL_OBJECT + 1
        assert at(frame.labels, uv_old) == LABEL_BOARD
    assert renderer.static_renders == 2, "a moving block is drawn per frame, not re-cached every frame"
    renderer.render(world, Q_AWAY, 40.0)
    renderer.render(world, Q_AWAY, 40.0)
    assert renderer.static_renders == 3, "once the world stands still the block is folded into the cache"
    assert not renderer.static_scene(world)[2]


def test_depth_bias_and_scale_apply_as_stated(clean):
    world, _, frame = clean
    biased = Renderer(lab_camera(), noise=False, lighting=False, depth_bias_mm=12.0, depth_scale=1.01, look=CLEAN)
    other = biased.render(world, Q_AWAY, 40.0)
    valid = (frame.depth > 0) & (other.depth > 0)
    expected = 1.01 * frame.depth[valid].astype(float) + 12.0
    assert np.abs(other.depth[valid] - expected).max() <= 1.6
    assert valid.mean() > 0.95


def test_noise_free_rendering_is_deterministic_and_noise_is_not(clean):
    world, _, frame = clean
    again = Renderer(lab_camera(), noise=False, lighting=False, look=CLEAN).render(world, Q_AWAY, 40.0)
    assert np.array_equal(again.color, frame.color) and np.array_equal(again.depth, frame.depth)
    noisy = Renderer(lab_camera(), seed=1, look=CLEAN)
    a, b = noisy.render(world, Q_AWAY, 40.0), noisy.render(world, Q_AWAY, 40.0)
    assert not np.array_equal(a.depth, b.depth)
    assert (a.depth == 0).mean() < 0.03


def test_lens_distortion_moves_points_as_opencv_projects_them():
    model = CameraModel(distortion=np.array([0.12, -0.2, 0.001, 0.002, 0.0]), T_world_camera=invert(lab_extrinsic()))
    world = make_world()
    frame = Renderer(model, noise=False, look=CLEAN).render(world, Q_AWAY, 40.0)
    for obj in world.objects:
        uv, _ = model.project([(obj.x, obj.y, obj.dims[2] * 0.99)])
        assert at(frame.labels, uv[0]) == LABEL_OBJECT + obj.id


def test_sim_camera_streams_frames_that_follow_the_arm():
    workcell = Workcell(scene=make_world().objects)
    servos = [workcell.chain.servo(i) for i in ARM_SERVO_IDS]
    for servo, angle in zip(servos, SLEEP, strict=True):
        servo.move_by_hand(angle)
    with SimCamera(workcell, noise=False, fps=30) as camera:
        first = camera.read(timeout=2.0)
        assert first.color.shape == (720, 1280, 3) and first.depth.dtype == np.uint16
        assert first.depth_scale == 0.001 and np.allclose(first.K, camera.model.K)
        truth = camera.ground_truth(first.frame_number)
        encoders = workcell.encoder_joints()[0]
        assert np.allclose(first.joints, encoders, atol=1e-3)
        assert np.allclose(truth.joints, workcell.world.true_joints(encoders), atol=1e-3)
        assert not np.allclose(truth.joints, first.joints, atol=1e-4), "frames report encoders, truth is true"
        assert np.allclose(truth.T_world_camera, camera.model.T_world_camera)
        assert {o.id for o in truth.objects} == {1, 2, 3, 4, 5}
        q = np.array([0.2, 0.3, 0.2, 1.2, 0.0])
        for servo, angle in zip(servos, q, strict=True):
            servo.move_by_hand(angle)
        q_true, opening = workcell.arm_state()
        uv, _ = pixel(camera.model, arm_solids(q_true, opening)[5].pose[:3, 3])
        for _ in range(10):
            frame = camera.read(timeout=2.0)
            if at(camera.ground_truth(frame.frame_number).labels, uv) == LABEL_ARM:
                break
        else:
            pytest.fail("the arm never reached its new pose in the images")
        assert frame.frame_number > first.frame_number and frame.timestamp > first.timestamp
        assert np.allclose(frame.joints, q, atol=2e-3) and frame.gripper_mm == pytest.approx(opening)
        assert camera.latest().frame_number >= frame.frame_number


def test_tag_bitmaps_follow_the_41h12_layout():
    bitmap = tag_bitmap(1)
    assert bitmap.shape == (9, 9) and not bitmap.flags.writeable
    for k, value in ((1, 0), (2, 255)):
        ring = np.concatenate([bitmap[k, k : 9 - k], bitmap[8 - k, k : 9 - k], bitmap[k : 9 - k, k],
                               bitmap[k : 9 - k, 8 - k]])
        assert np.all(ring == value), f"ring {k}"
    assert not np.array_equal(tag_bitmap(1), tag_bitmap(2))
    assert tag_bitmap(1) is tag_bitmap(1)


def test_arm_solids_hold_the_fingers_apart_by_the_opening():
    q = np.array([0.3, 0.2, -0.1, 0.5, 0.4])
    solids = {s.name: s for s in arm_solids(q, 55.0)}
    assert len(solids) == 9
    left, right = solids["finger_left"], solids["finger_right"]
    gap = np.linalg.norm(left.pose[:3, 3] - right.pose[:3, 3]) - 2 * left.half_extents[1]
    assert gap == pytest.approx(55.0)
    assert np.allclose(left.pose[:3, :3], joint_frames(q)[5][:3, :3])


def test_props_and_bars_are_drawn_part_by_part_in_their_colours_at_their_heights():
    objects = [
        props.screwdriver(1, -200.0, 300.0, 0.0, "red"),
        props.cable(2, [(-620, 100, -12), (-565, 100, -12), (-550, 100, 0), (-420, 100, 0)], "white"),
        props.hand(3, (300.0, 250.0), math.pi, 150.0, "gray"),
        SimObject(4, "bar", "cyan", "small", -50.0, 400.0, 0.0, 0.0, default_dims("bar", "small")),
    ]
    renderer = Renderer(lab_camera(), noise=False, lighting=False, look=CLEAN)
    result = renderer.render(World(objects), Q_AWAY, 40.0)
    points = {
        "handle": (1, (-255.0, 300.0, 28.0)),
        "shaft": (1, (-155.0, 300.0, 17.0)),
        "cord on the board": (2, (-480.0, 100.0, 6.0)),
        "cord on the table": (2, (-590.0, 100.0, -6.0)),
        "palm": (3, (422.0, 260.0, 180.0)),
        "sleeve": (3, (520.0, 250.0, 210.0)),
        "bar": (4, (-50.0, 400.0, 25.0)),
    }
    colour = {}
    for name, (oid, point) in points.items():
        uv, z = pixel(renderer.model, point)
        assert at(result.labels, uv) == LABEL_OBJECT + oid, name
        assert at(result.depth, uv) == pytest.approx(z, abs=2.0), name
        colour[name] = at(result.color, uv).astype(int)
    b, g, r = colour["handle"]
    assert r > 2 * g and r > 2 * b, "the handle in the tool's colour"
    assert np.ptp(colour["shaft"]) < 15 and np.ptp(colour["sleeve"]) < 15, "steel and a grey sleeve"
    b, g, r = colour["palm"]
    assert r > g > b, "skin"
    b, g, r = colour["bar"]
    assert b > g > r, "cyan"

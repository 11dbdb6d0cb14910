"""Camera calibration on simulated frames with ground truth: accuracy, pixel ↔ world, bad input."""

import json

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.errors import BadFileError, CalibrationError
from armlab.hardware.sim.frames import ray_plane_points, simulated_frame
from armlab.hardware.sim.render import LABEL_ARM, LABEL_BOARD, LABEL_OBJECT
from armlab.hardware.sim.scenes import checkpoint_stacks
from armlab.hardware.sim.station_look import StationLook
from armlab.kinematics.transforms import invert
from armlab.vision.calibration import calibrate, load_calibration, save_calibration
from armlab.vision.camera_model import sample_depth, undistort_pixels
from armlab.vision.extrinsics import rotation_error_deg, solve_rigid

CLEAN = StationLook.ideal()
"""The clean simulated camera: these tests check the geometry against depth errors they set themselves, so no
sampled station adds its own (the real frames' tests check calibration on real stations)."""

DEPTH_ERRORS = {"depth_bias_mm": 7.0, "depth_tilt_deg": (-1.4, 0.8)}
"""The depth errors of a real station: an offset and the depth cloud tilted against the colour camera."""


def _pose_errors(cal, result):
    E_true = invert(result.T_world_camera)
    translation = np.linalg.norm(cal.T_world_camera[:3, 3] - result.T_world_camera[:3, 3])
    return translation, rotation_error_deg(cal.T_camera_world, E_true)


@pytest.mark.parametrize("camera_seed", [None, 11, 12, 13, 14])
def test_extrinsic_within_a_millimetre_and_a_tenth_of_a_degree(camera_seed, tag_detector):
    frame, result = simulated_frame(look=CLEAN, camera_seed=camera_seed, **DEPTH_ERRORS)
    cal = calibrate(frame, detector=tag_detector)
    translation, rotation = _pose_errors(cal, result)
    assert translation < 1.0
    assert rotation < 0.1
    assert cal.tags_used == (1, 2, 3, 4)
    assert cal.grid_rms_px < 0.5


def test_rigid_transform_uses_every_tag_and_reports_its_errors(tag_detector):
    frame, result = simulated_frame(look=CLEAN, **DEPTH_ERRORS)
    cal = calibrate(frame, method="rigid", detector=tag_detector)
    assert cal.method == "rigid" and cal.tags_used == (1, 2, 3, 4)
    assert cal.world_error_mm > 0 and cal.reprojection_error_px > 0
    translation, rotation = _pose_errors(cal, result)
    assert translation < 30.0 and rotation < 2.0, "depth errors go straight into the rigid fit"


@pytest.mark.parametrize("camera_seed", [None, 21])
def test_board_pixels_map_to_the_board_within_two_millimetres(camera_seed, tag_detector):
    frame, result = simulated_frame(look=CLEAN, camera_seed=camera_seed, **DEPTH_ERRORS)
    cal = calibrate(frame, detector=tag_detector)
    """Each depth is the median of the 5×5 patch around the pixel, as the station's readouts take it."""
    vs, us = np.nonzero(result.labels[::7, ::7] == LABEL_BOARD)
    pixels = np.column_stack([us * 7, vs * 7]).astype(float)
    depth_image = frame.depth_mm()
    depth = np.array([sample_depth(depth_image, p) for p in pixels])
    pixels, depth = pixels[depth > 0], depth[depth > 0]
    error = np.linalg.norm(cal.pixel_to_world(pixels, depth) - ray_plane_points(result, pixels, 0.0), axis=1)
    assert len(error) > 5000
    assert np.sqrt(np.mean(error**2)) < 2.0


def test_tops_of_stacks_up_to_six_blocks_within_two_millimetres(tag_detector):
    """The handout's checkpoint stacks, six large blocks high; top-face pixels with 5×5 median depth."""
    stacks = checkpoint_stacks()[6]
    frame, result = simulated_frame(look=CLEAN, objects=stacks, camera_seed=5, **DEPTH_ERRORS)
    cal = calibrate(frame, detector=tag_detector)
    depth_image = frame.depth_mm()
    tops = {}
    for obj in stacks:
        if obj.top > getattr(tops.get((obj.x, obj.y)), "top", 0.0):
            tops[(obj.x, obj.y)] = obj
    errors = []
    for top in tops.values():
        vs, us = np.nonzero(result.labels == LABEL_OBJECT + top.id)
        pixels = np.column_stack([us, vs]).astype(float)
        truth = ray_plane_points(result, pixels, top.top)
        inner = top.dims[0] / 2 - 4.0
        on_face = (np.abs(truth[:, 0] - top.x) < inner) & (np.abs(truth[:, 1] - top.y) < inner)
        depth = np.array([sample_depth(depth_image, p) for p in pixels[on_face]])
        assert (depth > 0).sum() > 100, f"top face of block {top.id} seen"
        measured = cal.pixel_to_world(pixels[on_face][depth > 0], depth[depth > 0])
        errors.append(np.linalg.norm(measured - truth[on_face][depth > 0], axis=1))
    errors = np.concatenate(errors)
    assert np.sqrt(np.mean(errors**2)) < 2.0


def test_world_to_pixel_to_world_round_trip(tag_detector):
    frame, _ = simulated_frame(look=CLEAN)
    cal = calibrate(frame, detector=tag_detector)
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-400, 400, 50), rng.uniform(-150, 450, 50), rng.uniform(0, 250, 50)])
    pixels = cal.world_to_pixel(points)
    camera_z = points @ cal.T_camera_world[2, :3] + cal.T_camera_world[2, 3]
    np.testing.assert_allclose(cal.camera_depth(points), camera_z, atol=1e-9)
    rays = undistort_pixels(pixels, cal.K, cal.distortion)
    measured_depth = (camera_z - cal.depth.offset_mm) / cal.depth.gain(rays)
    np.testing.assert_allclose(cal.pixel_to_world(pixels, measured_depth), points, atol=1e-6)
    world_rays = cal.rays(pixels)
    np.testing.assert_allclose(world_rays.at_depth(camera_z), points, atol=1e-6)
    on_plane = world_rays.at_depth(world_rays.depth_on_plane(100.0))
    np.testing.assert_allclose(on_plane[:, 2], 100.0, atol=1e-9)
    np.testing.assert_allclose(np.cross(on_plane - world_rays.centre, points - world_rays.centre), 0.0, atol=1e-6)
    assert np.isnan(world_rays.depth_on_plane(cal.T_world_camera[2, 3] + 10.0)).all(), "a plane above the camera"


def test_birdseye_view_is_the_board_at_one_pixel_per_millimetre(tag_detector):
    frame, result = simulated_frame(look=CLEAN)
    cal = calibrate(frame, detector=tag_detector)
    view = cal.birdseye
    for x, y in [(-250.0, -25.0), (250.0, 275.0), (0.0, 150.0)]:
        u, v, _ = view.world_to_view @ np.array([x, y, 1.0])
        raw = cal.birdseye_to_pixel([[u, v]])[0]
        world = cal.world_at_pixel(frame.depth_mm(), raw)
        assert world is not None
        assert np.hypot(world[0] - x, world[1] - y) < 2.0
    assert (u, v) == pytest.approx((view.size[0] / 2, view.size[1] / 2))


def test_no_tags_names_the_missing_ids(tag_detector):
    frame, _ = simulated_frame(look=CLEAN, tags=())
    with pytest.raises(CalibrationError, match=r"missing \[1, 2, 3, 4\]"):
        calibrate(frame, detector=tag_detector)


def test_two_tags_are_not_enough(tag_detector):
    frame, _ = simulated_frame(look=CLEAN, tags=DEFAULT_BOARD.tags[:2])
    with pytest.raises(CalibrationError, match=r"seen \[1, 2\], missing \[3, 4\]"):
        calibrate(frame, detector=tag_detector)


def test_a_tag_hidden_by_the_arm_leaves_three(tag_detector):
    """The arm reaching over tag 2 at (250, −25) hides it; the other three still calibrate."""
    from armlab.kinematics.grasp import plan_grasp

    q = plan_grasp(250.0, -25.0, 30.0).q
    frame, result = simulated_frame(look=CLEAN, joints=q)
    assert np.any(result.labels == LABEL_ARM)
    cal = calibrate(frame, detector=tag_detector)
    assert 2 not in cal.tags_used and len(cal.tags_used) == 3
    translation, rotation = _pose_errors(cal, result)
    assert translation < 3.0 and rotation < 0.2


def test_wrong_intrinsics_are_caught_by_the_depth(tag_detector):
    frame, _ = simulated_frame(look=CLEAN)
    wrong = frame.K.copy()
    wrong[0, 0] *= 1.15
    wrong[1, 1] *= 1.15
    from dataclasses import replace

    with pytest.raises(CalibrationError, match="intrinsics"):
        calibrate(replace(frame, K=wrong), detector=tag_detector)


def test_depth_all_zero_is_refused(tag_detector):
    from dataclasses import replace

    frame, _ = simulated_frame(look=CLEAN)
    with pytest.raises(CalibrationError, match="depth image is empty"):
        calibrate(replace(frame, depth=np.zeros_like(frame.depth)), detector=tag_detector)
    detections = tag_detector.detect(frame.color)
    from armlab.board import DEFAULT_BOARD

    with pytest.raises(CalibrationError, match="no data at the AprilTags"):
        solve_rigid(detections, np.zeros(frame.depth.shape), DEFAULT_BOARD, frame.K, frame.distortion)


def test_saved_calibration_loads_back_and_a_corrupt_file_is_left_alone(tmp_path, tag_detector):
    frame, _ = simulated_frame(look=CLEAN)
    cal = calibrate(frame, detector=tag_detector)
    path = tmp_path / "calibration.json"
    save_calibration(path, cal)
    loaded = load_calibration(path)
    np.testing.assert_allclose(loaded.T_camera_world, cal.T_camera_world)
    np.testing.assert_allclose(loaded.birdseye.H, cal.birdseye.H)
    assert loaded.depth == cal.depth and loaded.tags_used == cal.tags_used

    doc = json.loads(path.read_text())
    doc["extrinsic"][0][0] = 7.0
    broken = json.dumps(doc)
    path.write_text(broken)
    with pytest.raises(BadFileError, match="not a valid calibration"):
        load_calibration(path)
    assert path.read_text() == broken
    with pytest.raises(BadFileError, match="does not exist"):
        load_calibration(tmp_path / "missing.json")

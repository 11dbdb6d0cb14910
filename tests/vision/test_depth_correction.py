"""The depth correction on simulated frames whose depth is tilted against the colour camera, as real RealSense
cameras' is: the fitted misalignment, what it does to heights, and what no working camera shows."""

import json

import numpy as np
import pytest

from armlab.errors import BadFileError, CalibrationError
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.scenes import checkpoint_stacks
from armlab.hardware.sim.station_look import StationLook
from armlab.vision.calibration import calibrate, calibration_to_dict, load_calibration, save_calibration
from armlab.vision.depth_correction import DepthCorrection

CLEAN = StationLook.ideal()
"""The clean simulated camera: these tests check the geometry against depth errors they set themselves, so no
sampled station adds its own (the real frames' tests check calibration on real stations)."""


@pytest.mark.parametrize("tilt", [(-1.4, 0.6), (2.5, -1.8), (0.0, 0.0)])
def test_the_fitted_misalignment_is_the_depth_clouds_tilt(tilt, tag_detector):
    frame, _ = simulated_frame(look=CLEAN, camera_seed=21, depth_bias_mm=-9.0, depth_tilt_deg=tilt)
    cal = calibrate(frame, detector=tag_detector)
    np.testing.assert_allclose(cal.depth.misalignment_deg, tilt, atol=0.1)
    doc = calibration_to_dict(cal)["depth_correction"]
    assert doc["misalignment_deg"]["about_x"] == pytest.approx(tilt[0], abs=0.1)
    assert "xn" in doc["function"] and "yn" in doc["function"]


def test_tower_tops_read_their_height_under_a_tilted_depth(tag_detector):
    """Six-block towers at the board's corners: the tilt (2.5° here) would put their tops 20 mm off without the
    correction; with it they read within 2 mm."""
    errors = {"depth_bias_mm": 5.0, "depth_tilt_deg": (2.5, -1.5)}
    empty, _ = simulated_frame(look=CLEAN, camera_seed=5, **errors)
    cal = calibrate(empty, detector=tag_detector)
    stacks = checkpoint_stacks()[6]
    frame, _ = simulated_frame(look=CLEAN, objects=stacks, camera_seed=5, **errors)
    depth = frame.depth_mm()
    tops = {}
    for obj in stacks:
        if obj.top > getattr(tops.get((obj.x, obj.y)), "top", 0.0):
            tops[(obj.x, obj.y)] = obj
    for top in tops.values():
        seen = cal.world_at_pixel(depth, cal.world_to_pixel([(top.x, top.y, top.top)])[0])
        assert seen is not None and abs(seen[2] - top.top) < 2.0, (top, seen)


def test_a_depth_tilted_beyond_any_realsense_is_refused(tag_detector):
    frame, _ = simulated_frame(look=CLEAN, depth_tilt_deg=(8.0, 0.0))
    with pytest.raises(CalibrationError, match=r"tilted 8\.\d°"):
        calibrate(frame, detector=tag_detector)


def test_correction_applies_along_each_ray_and_keeps_no_data():
    correction = DepthCorrection(1.0, -5.0, (0.02, -0.01), (0.0, 0.0, 0.0))
    rays = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    np.testing.assert_allclose(correction.apply([1000.0, 1000.0, 0.0], rays), [995.0, 1005.0, 0.0])
    about_x, about_y = correction.misalignment_deg
    assert about_x == pytest.approx(np.degrees(np.arctan(0.01))) and about_y == pytest.approx(
        np.degrees(np.arctan(0.02)))


def test_a_version_1_record_still_loads_and_a_bad_correction_is_reported(tmp_path, tag_detector):
    frame, _ = simulated_frame(look=CLEAN)
    path = tmp_path / "calibration.json"
    save_calibration(path, calibrate(frame, detector=tag_detector))
    doc = json.loads(path.read_text())
    doc["version"] = 1
    doc["depth_correction"] = {"scale": 1.002, "offset_mm": -4.0, "residual_mm": 1.0, "samples": 100}
    path.write_text(json.dumps(doc))
    old = load_calibration(path)
    assert old.depth.tilt == (0.0, 0.0) and old.depth.scale == 1.002
    doc["version"] = 2
    doc["depth_correction"] = {"scale": 1.0, "offset_mm": -4.0, "tilt": [float("nan"), 0.0],
                               "curvature": [0, 0, 0]}
    path.write_text(json.dumps(doc))
    with pytest.raises(BadFileError, match="depth correction"):
        load_calibration(path)

"""`armlab calibrate FRAME_DIR`: the JSON record, --save only on success, --report files."""

import json

import numpy as np

from armlab.cli.main import main
from armlab.hardware.frame_folder import save_frame
from armlab.hardware.sim.frames import simulated_frame
from armlab.vision.calibration import load_calibration


def test_prints_the_record_and_writes_the_report(tmp_path, capsys):
    frame, result = simulated_frame(depth_bias_mm=5.0, depth_tilt_deg=(-1.2, 0.6))
    save_frame(frame, tmp_path / "frame")
    assert main(["calibrate", str(tmp_path / "frame"), "--save", str(tmp_path / "cal.json"),
                 "--report", str(tmp_path / "report")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["tags_used"] == [1, 2, 3, 4]
    E = np.array(doc["extrinsic"])
    np.testing.assert_allclose(np.linalg.inv(E)[:3, 3], result.T_world_camera[:3, 3], atol=1.0)
    assert np.array(doc["homography"]).shape == (3, 3)
    assert "d_corrected" in doc["depth_correction"]["function"]
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    assert set(report["methods"]) == {"pnp", "rigid"}
    assert report["grid_validation"]["rms_px"] < 0.5
    assert "E^-1" in report["equations"]["world_point"]
    assert (tmp_path / "report" / "grid.png").stat().st_size > 10_000
    assert (tmp_path / "report" / "error_map.png").stat().st_size > 5_000
    np.testing.assert_allclose(load_calibration(tmp_path / "cal.json").T_camera_world, E)


def test_a_failed_calibration_keeps_the_saved_one(tmp_path, capsys):
    good, _ = simulated_frame()
    save_frame(good, tmp_path / "good")
    assert main(["calibrate", str(tmp_path / "good"), "--save", str(tmp_path / "cal.json")]) == 0
    before = (tmp_path / "cal.json").read_bytes()
    no_tags, _ = simulated_frame(tags=())
    save_frame(no_tags, tmp_path / "bad")
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "bad"), "--save", str(tmp_path / "cal.json")]) == 1
    err = capsys.readouterr().err
    assert "missing [1, 2, 3, 4]" in err and "previous calibration stays" in err
    assert (tmp_path / "cal.json").read_bytes() == before


def test_missing_frame_folder_is_a_one_line_error(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path / "nothing")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("armlab:") and "\n" not in err

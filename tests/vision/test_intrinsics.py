"""Intrinsic calibration from synthetic checkerboard views with a known camera."""

import json

import cv2
import numpy as np
import pytest

from armlab.cli.main import main
from armlab.errors import CalibrationError
from armlab.kinematics.transforms import rot_x, rot_y, rot_z
from armlab.vision.intrinsics import calibrate_intrinsics

K_TRUE = np.array([[905.0, 0.0, 645.0], [0.0, 903.0, 355.0], [0.0, 0.0, 1.0]])
PATTERN = (9, 6)
SQUARE_MM = 25.0
PX_PER_MM = 8


def _board_texture() -> np.ndarray:
    """A printed checkerboard with (9+1)×(6+1) squares and a white margin, PX_PER_MM pixels per mm."""
    cols, rows = PATTERN[0] + 1, PATTERN[1] + 1
    s = int(SQUARE_MM * PX_PER_MM)
    margin = s
    tex = np.full((rows * s + 2 * margin, cols * s + 2 * margin), 255, np.uint8)
    for r in range(rows):
        for c in range(cols):
            if (r + c) % 2 == 0:
                tex[margin + r * s : margin + (r + 1) * s, margin + c * s : margin + (c + 1) * s] = 0
    return tex


def _view(rng) -> np.ndarray:
    """The checkerboard seen by K_TRUE from a random pose 450–650 mm away, tilted up to ±25°."""
    tex = _board_texture()
    R = rot_z(rng.uniform(-0.4, 0.4)) @ rot_x(rng.uniform(-0.45, 0.45)) @ rot_y(rng.uniform(-0.45, 0.45))
    t = np.array([rng.uniform(-60, 60), rng.uniform(-40, 40), rng.uniform(450, 650)])
    # texture pixel → board mm (first inner corner at the origin) → camera → image
    margin_mm = SQUARE_MM * 2
    tex_to_board = np.array([[1 / PX_PER_MM, 0, -margin_mm], [0, 1 / PX_PER_MM, -margin_mm], [0, 0, 1]])
    centre = np.array([[1, 0, -SQUARE_MM * PATTERN[0] / 2], [0, 1, -SQUARE_MM * PATTERN[1] / 2], [0, 0, 1]])
    H = K_TRUE @ np.column_stack([R[:, 0], R[:, 1], t]) @ centre @ tex_to_board
    image = cv2.warpPerspective(tex, H, (1280, 720), flags=cv2.INTER_AREA, borderValue=128)
    noise = rng.normal(0, 2.0, image.shape)
    return np.clip(image + noise, 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def views():
    rng = np.random.default_rng(4)
    return {f"view{i}.png": _view(rng) for i in range(8)}


def test_recovers_the_camera_matrix(views):
    result = calibrate_intrinsics(views, PATTERN, SQUARE_MM)
    assert len(result.views_used) == len(views)
    assert result.rms_px < 0.5
    np.testing.assert_allclose(result.K[[0, 1, 0, 1], [0, 1, 2, 2]], K_TRUE[[0, 1, 0, 1], [0, 1, 2, 2]], rtol=0.01)


def test_too_few_views_names_the_count(views):
    blank = {name: np.full_like(img, 128) for name, img in views.items()}
    with pytest.raises(CalibrationError, match="found in 0 of 8 images"):
        calibrate_intrinsics(blank, PATTERN, SQUARE_MM)


def test_command_line_compares_with_the_factory_intrinsics(views, tmp_path, capsys):
    from armlab.hardware.frame_folder import save_frame
    from armlab.hardware.sim.frames import simulated_frame

    paths = []
    for name, image in views.items():
        cv2.imwrite(str(tmp_path / name), image)
        paths.append(str(tmp_path / name))
    frame, _ = simulated_frame(noise=False)
    save_frame(frame, tmp_path / "frame")
    assert main(["calibrate-intrinsics", *paths, "--pattern", "9x6", "--square", "25",
                 "--factory", str(tmp_path / "frame")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["factory"]["K"][0][0] == pytest.approx(frame.K[0, 0])
    assert doc["difference"]["fx"] == pytest.approx(doc["K"][0][0] - frame.K[0, 0])
    assert main(["calibrate-intrinsics", paths[0], "--pattern", "nine"]) == 1
    assert "COLUMNSxROWS" in capsys.readouterr().err

"""Frame folders: exact round trip, depth converted to mm, atomic writes, and bad files refused whole."""

import json
import os

import cv2
import numpy as np
import pytest

from armlab.errors import BadFileError
from armlab.hardware.camera import Frame
from armlab.hardware.frame_folder import load_frame, save_frame

W, H = 320, 240
K = np.array([[912.25, 0.0, 161.5], [0.0, 911.75, 119.25], [0.0, 0.0, 1.0]])
DISTORTION = np.array([0.1234, -0.25, 0.0011, -0.0021, 0.0567])
JOINTS = np.array([0.1, -0.5, 0.75, -1.25, 3.0])


def make_frame(joints=JOINTS, gripper_mm=32.5, depth_scale=0.001, depth_offset=0) -> Frame:
    """Gradients in every channel and a depth ramp with a hole, so misplaced pixels show."""
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    color = np.stack([u % 256, v % 256, (u + v) % 256], axis=-1).astype(np.uint8)
    depth = (600 + 3 * u + 2 * v + depth_offset).astype(np.uint16)
    depth[100:110, 50:60] = 0
    return Frame(
        color=color,
        depth=depth,
        K=K,
        distortion=DISTORTION,
        depth_scale=depth_scale,
        joints=joints,
        gripper_mm=gripper_mm,
    )


def folder_bytes(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_round_trip_is_exact(tmp_path):
    frame = make_frame()
    save_frame(frame, tmp_path / "f")
    loaded = load_frame(tmp_path / "f")
    assert np.array_equal(loaded.color, frame.color) and loaded.color.dtype == np.uint8
    assert np.array_equal(loaded.depth, frame.depth) and loaded.depth.dtype == np.uint16
    assert np.array_equal(loaded.K, K)
    assert np.array_equal(loaded.distortion, DISTORTION)
    assert np.array_equal(loaded.joints, JOINTS)
    assert loaded.gripper_mm == 32.5
    assert loaded.depth_scale == 0.001


def test_files_follow_the_shared_format(tmp_path):
    frame = make_frame()
    save_frame(frame, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["camera.json", "color.png", "depth.png", "joints.json"]
    assert np.array_equal(cv2.imread(str(tmp_path / "color.png")), frame.color)
    depth = cv2.imread(str(tmp_path / "depth.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16 and np.array_equal(depth, frame.depth)
    camera = json.loads((tmp_path / "camera.json").read_text())
    assert camera["format"] == "armlab-frame" and camera["version"] == 1
    assert (camera["width"], camera["height"], camera["depth_scale"]) == (W, H, 0.001)
    assert camera["K"] == K.tolist() and camera["distortion"] == DISTORTION.tolist()
    joints = json.loads((tmp_path / "joints.json").read_text())
    assert joints["joints"] == JOINTS.tolist() and joints["gripper_mm"] == 32.5


def test_depth_is_saved_in_mm_whatever_the_scale(tmp_path):
    frame = make_frame(depth_scale=0.00025)  # L515-style units: 0.25 mm
    save_frame(frame, tmp_path)
    loaded = load_frame(tmp_path)
    assert loaded.depth_scale == 0.001
    assert np.array_equal(loaded.depth, np.rint(frame.depth * 0.25).astype(np.uint16))
    assert np.allclose(loaded.depth_mm(), frame.depth_mm(), atol=0.5)


def test_joints_are_optional_and_a_stale_file_is_removed(tmp_path):
    save_frame(make_frame(), tmp_path)
    save_frame(make_frame(joints=None, gripper_mm=None), tmp_path)
    assert not (tmp_path / "joints.json").exists()
    loaded = load_frame(tmp_path)
    assert loaded.joints is None and loaded.gripper_mm is None


def test_design_shape_without_format_fields_is_accepted(tmp_path):
    save_frame(make_frame(joints=None), tmp_path)
    camera = json.loads((tmp_path / "camera.json").read_text())
    del camera["format"], camera["version"]
    (tmp_path / "camera.json").write_text(json.dumps(camera))
    assert np.array_equal(load_frame(tmp_path).K, K)


def test_save_leaves_no_temporary_files_and_a_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    save_frame(make_frame(), tmp_path)
    before = folder_bytes(tmp_path)

    def failing_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(OSError, match="disk full"):
        save_frame(make_frame(depth_offset=5), tmp_path)
    assert folder_bytes(tmp_path) == before  # old files intact, no temporary left behind


def truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def edit_json(name, change):
    def edit(path):
        document = json.loads((path / name).read_text())
        change(document)
        (path / name).write_text(json.dumps(document))

    return edit


def write_png(name, image):
    return lambda path: cv2.imwrite(str(path / name), image)


CORRUPTIONS = {
    "truncated colour": ("color.png", lambda p: truncate(p / "color.png"), "not a readable PNG"),
    "truncated depth": ("depth.png", lambda p: truncate(p / "depth.png"), "not a readable PNG"),
    "missing colour": ("color.png", lambda p: (p / "color.png").unlink(), "missing"),
    "missing camera": ("camera.json", lambda p: (p / "camera.json").unlink(), "missing"),
    "bad JSON": ("camera.json", lambda p: (p / "camera.json").write_text('{"width": 320,'), "not valid JSON"),
    "not an object": ("camera.json", lambda p: (p / "camera.json").write_text("[1, 2]"), "JSON object"),
    "wrong format": ("camera.json", edit_json("camera.json", lambda d: d.update(format="other")), "format"),
    "newer version": ("camera.json", edit_json("camera.json", lambda d: d.update(version=2)), "version"),
    "K not 3x3": ("camera.json", edit_json("camera.json", lambda d: d.update(K=[[1, 0], [0, 1]])), "3×3"),
    "K not numbers": ("camera.json", edit_json("camera.json", lambda d: d.update(K="eye")), "K"),
    "no distortion": ("camera.json", edit_json("camera.json", lambda d: d.pop("distortion")), "distortion"),
    "bad depth scale": ("camera.json", edit_json("camera.json", lambda d: d.update(depth_scale=-1)), "depth_scale"),
    "wrong width": ("color.png", edit_json("camera.json", lambda d: d.update(width=321)), "shape"),
    "colour wrong size": ("color.png", write_png("color.png", np.zeros((H, W + 1, 3), np.uint8)), "shape"),
    "colour grey": ("color.png", write_png("color.png", np.zeros((H, W), np.uint8)), "3-channel"),
    "depth 8-bit": ("depth.png", write_png("depth.png", np.zeros((H, W), np.uint8)), "16-bit"),
    "depth 3-channel": ("depth.png", write_png("depth.png", np.zeros((H, W, 3), np.uint16)), "single-channel"),
    "four joints": ("joints.json", edit_json("joints.json", lambda d: d.update(joints=[0, 0, 0, 0])), "5 angles"),
    "gripper text": ("joints.json", edit_json("joints.json", lambda d: d.update(gripper_mm="wide")), "gripper"),
}


@pytest.mark.parametrize("case", CORRUPTIONS, ids=list(CORRUPTIONS))
def test_bad_files_raise_bad_file_error_naming_the_file_and_are_left_untouched(tmp_path, case):
    name, corrupt, what = CORRUPTIONS[case]
    save_frame(make_frame(), tmp_path)
    corrupt(tmp_path)
    before = folder_bytes(tmp_path)
    with pytest.raises(BadFileError) as error:
        load_frame(tmp_path)
    assert name in str(error.value) and what in str(error.value)
    assert folder_bytes(tmp_path) == before


def test_missing_folder(tmp_path):
    with pytest.raises(BadFileError, match="no such directory"):
        load_frame(tmp_path / "nowhere")


def test_a_file_given_for_the_folder_names_the_folder_that_holds_it(tmp_path):
    save_frame(make_frame(), tmp_path / "frame")
    with pytest.raises(BadFileError, match="color.png is a file, not a frame folder: give the frame folder that "
                       "holds it") as error:
        load_frame(tmp_path / "frame" / "color.png")
    assert str(tmp_path / "frame") in str(error.value)

"""Frame folders as the offline commands meet them: every value and image checked before use, each problem one
line on stderr (nothing from libpng or OpenCV), and a folder saved and read as one unit."""

import json
import shutil
import struct
import zlib

import numpy as np
import pytest

from armlab.cli.main import main
from armlab.errors import ArmLabError, BadFileError
from armlab.hardware import frame_folder
from armlab.hardware.camera import Frame
from armlab.hardware.frame_folder import load_frame, save_frame

W, H = 160, 120
K = np.array([[150.0, 0.0, 80.0], [0.0, 150.0, 60.0], [0.0, 0.0, 1.0]])


def make_frame(seed=0, joints=(0.0, -1.8, 1.55, 0.8, 0.0)) -> Frame:
    rng = np.random.default_rng(seed)
    color = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    depth = rng.integers(500, 1000, (H, W), dtype=np.uint16)
    return Frame(color=color, depth=depth, K=K, joints=None if joints is None else np.array(joints), gripper_mm=30.0)


def same(loaded: Frame, frame: Frame) -> bool:
    return (np.array_equal(loaded.color, frame.color) and np.array_equal(loaded.depth, frame.depth)
            and np.array_equal(loaded.joints, frame.joints))


def chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def png(width, height, idat: bytes) -> bytes:
    """An 8-bit RGB PNG of ``width``×``height`` with ``idat`` as its image data (compressed rows)."""
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def rgb_rows(width, height, filter_type=0) -> bytes:
    """Compressed image data of black RGB rows, each with ``filter_type``."""
    return zlib.compress((bytes([filter_type]) + bytes(3 * width)) * height)


def write_png(name, width, height, idat):
    return lambda folder: (folder / name).write_bytes(png(width, height, idat))


def flip_byte(data: bytes, index: int) -> bytes:
    return data[:index] + bytes([data[index] ^ 0xFF]) + data[index + 1 :]


def rewrite(path, change):
    path.write_bytes(change(path.read_bytes()))


def set_json(name, **values):
    def edit(folder):
        document = json.loads((folder / name).read_text())
        document.update(values)
        (folder / name).write_text(json.dumps(document))
    return edit


CASES = {
    "joints of 1e9": (set_json("joints.json", joints=[1e9, 0, 0, 0, 0]), "waist 1e+09 rad lies outside its limits"),
    "joints as strings": (set_json("joints.json", joints=["0", "0", "0", "0", "0"]), "must be a finite number"),
    "joint as a boolean": (set_json("joints.json", joints=[0, 0, True, 0, 0]), "joints[2] must be a finite"),
    "joint past a limit": (set_json("joints.json", joints=[0, 2.2, 0, 0, 0]), "shoulder 2.2 rad lies outside"),
    "gripper too wide": (set_json("joints.json", gripper_mm=500.0), "gripper_mm is 500"),
    "gripper a boolean": (set_json("joints.json", gripper_mm=False), "gripper_mm must be a finite number"),
    "NaN in camera.json": (lambda f: rewrite(f / "camera.json", lambda b: b.replace(b"0.001", b"NaN")),
                           "camera.json is not valid JSON: NaN"),
    "depth scale huge": (set_json("camera.json", depth_scale=1e300), "depth_scale is 1e+300"),
    "oversized camera.json": (lambda f: rewrite(f / "camera.json", lambda b: b + b" " * (2 << 20)),
                              "more than the 1 MB a camera.json may be"),
    "20000×20000 colour header": (write_png("color.png", 20000, 20000, zlib.compress(bytes(1 << 20))),
                                  "is a 20000×20000 8-bit colour PNG; expected an 8-bit 3-channel"),
    "colour a row taller than depth": (write_png("color.png", W, H + 1, rgb_rows(W, H + 1)),
                                       f"is a {W}×{H + 1} 8-bit colour PNG"),
    "depth as colour": (lambda f: shutil.copy(f / "color.png", f / "depth.png"), "a 16-bit single-channel"),
    "truncated colour": (lambda f: rewrite(f / "color.png", lambda b: b[: len(b) // 2]), "is truncated"),
    "colour without IEND": (lambda f: rewrite(f / "color.png", lambda b: b[:-12]), "ends without its IEND"),
    "colour cut after the header": (lambda f: rewrite(f / "color.png", lambda b: b[:40]), "is truncated"),
    "colour cut inside the header": (lambda f: rewrite(f / "color.png", lambda b: b[:20]), "is not a PNG image"),
    "empty depth": (lambda f: (f / "depth.png").write_bytes(b""), "is not a PNG image"),
    "colour CRC broken": (lambda f: rewrite(f / "color.png", lambda b: flip_byte(b, 100)), "fails its CRC check"),
    "image data garbled": (write_png("color.png", W, H, b"\x78\x9c" + b"\xff" * 100), "damaged image data"),
    "image data short": (write_png("color.png", W, H, rgb_rows(W, H - 1)), "less image data than its"),
    "image data long": (write_png("color.png", W, H, rgb_rows(W, H + 1)), "more image data than its"),
    "row filter invalid": (write_png("color.png", W, H, rgb_rows(W, H, filter_type=9)), "invalid row filter"),
}


@pytest.fixture
def folder(tmp_path):
    return save_frame(make_frame(), tmp_path / "frame")


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_a_bad_frame_folder_is_one_line_on_stderr_from_the_command_line(folder, capfd, case):
    corrupt, says = CASES[case]
    corrupt(folder)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert main(["detect", str(folder)]) == 1
    out, err = capfd.readouterr()
    assert out == "" and err.startswith("armlab: ") and err.count("\n") == 1, err
    assert str(folder) in err and says in err
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_ancillary_chunks_are_skipped_and_the_pixels_kept(folder):
    depth = (folder / "depth.png").read_bytes()
    text = chunk(b"tEXt", b"Comment\x00made elsewhere") + chunk(b"zzZz", b"private")
    (folder / "depth.png").write_bytes(depth[:33] + text + depth[33:])
    assert same(load_frame(folder), make_frame())


def test_a_save_that_fails_half_way_leaves_the_previous_frame_whole(folder, monkeypatch):
    def failing(path, data):
        if path.name == "depth.png":
            raise OSError(28, "No space left on device")
        real(path, data)

    real = frame_folder.write_bytes_atomic
    monkeypatch.setattr(frame_folder, "write_bytes_atomic", failing)
    with pytest.raises(OSError, match="No space left"):
        save_frame(make_frame(seed=1, joints=None), folder)
    assert same(load_frame(folder), make_frame())
    assert [p.name for p in folder.parent.iterdir()] == ["frame"]


def test_a_half_written_staging_folder_is_never_taken_as_the_frame(folder):
    partial = folder.parent / ".frame.0badc0de.partial"  # what a save killed half-way leaves beside its target
    partial.mkdir()
    shutil.copy(folder / "camera.json", partial)
    (partial / "color.png").write_bytes((folder / "color.png").read_bytes()[:500])
    assert same(load_frame(folder), make_frame())
    with pytest.raises(BadFileError, match="color.png is not a readable PNG"):
        load_frame(partial)


def test_a_frame_saved_over_another_replaces_it_whole(folder):
    save_frame(make_frame(seed=1, joints=None), folder)
    loaded = load_frame(folder)
    assert same(loaded, make_frame(seed=1, joints=None)) and loaded.joints is None
    assert sorted(p.name for p in folder.iterdir()) == ["camera.json", "color.png", "depth.png"]
    assert [p.name for p in folder.parent.iterdir()] == ["frame"]


def test_a_save_in_the_middle_of_a_read_gives_the_new_frame_whole_not_a_mix(folder, monkeypatch):
    real = frame_folder.decode_png
    saves = []

    def decode_while_a_save_lands(data, expected):
        if not saves:  # the colour image of the old frame is read: now a new frame is saved over it
            saves.append(save_frame(make_frame(seed=2, joints=(0.5, 0.0, 0.0, 0.0, 0.0)), folder))
        return real(data, expected)

    monkeypatch.setattr(frame_folder, "decode_png", decode_while_a_save_lands)
    assert same(load_frame(folder), make_frame(seed=2, joints=(0.5, 0.0, 0.0, 0.0, 0.0)))


def test_a_folder_holding_more_than_a_frame_is_not_saved_over(folder):
    (folder / "truth.json").write_text("{}")
    with pytest.raises(ArmLabError, match="holds truth.json besides a frame's files"):
        save_frame(make_frame(seed=1), folder)
    assert same(load_frame(folder), make_frame()) and (folder / "truth.json").read_text() == "{}"

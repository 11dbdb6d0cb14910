"""Save and load a ``Frame`` as a frame folder, the format every offline command reads.

A frame folder holds ``color.png`` (8-bit BGR, as ``cv2.imwrite`` writes it), ``depth.png`` (16-bit, depth in
millimetres aligned to colour, 0 = no data), ``camera.json`` (width, height, colour intrinsics K in px,
distortion k1 k2 p1 p2 k3, depth scale 0.001 m per unit) and optionally ``joints.json`` (five joint angles in
rad and the gripper opening in mm). A folder is saved and read as one unit: written as a new folder that is
swapped in whole, read from the one folder opened. Loading checks every file before returning — sizes before
reading, each PNG whole before decoding (``png_check``), every value's type and range — so a bad folder yields
``BadFileError`` and no frame. Files without ``"format"``/``"version"`` (older files, docs/architecture.md) are
accepted on load.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from armlab.camera_intrinsics import check_intrinsics
from armlab.errors import ArmLabError, BadFileError
from armlab.file_reading import MB, read_json, read_limited
from armlab.files import write_bytes_atomic, write_folder_atomic
from armlab.hardware.camera import Frame
from armlab.json_output import json_text
from armlab.json_values import joint_angles, number
from armlab.kinematics.gripper import MAX_OPENING, MIN_OPENING
from armlab.png_check import PngHeader, decode_png, max_file_bytes, png_header

CAMERA_FORMAT = "armlab-frame"
JOINTS_FORMAT = "armlab-joints"
VERSION = 1
DEPTH_SCALE_MM = 0.001
DEPTH_SCALE_RANGE = (1e-6, 0.01)
"""Depth scales (m per unit) camera.json may hold."""
N_JOINTS = 5
FRAME_FILES = ("color.png", "depth.png", "camera.json", "joints.json")
JSON_LIMIT_BYTES = MB
"""Largest camera.json or joints.json read (they hold well under 1 kB)."""
COLOR_TYPE_GREY, COLOR_TYPE_RGB = 0, 2
"""PNG colour types of depth.png and color.png."""
JOINT_MARGIN_RAD = 0.1
"""How far past its URDF limits a joint angle in joints.json may read (encoder noise, a hand-guided arm)."""
GRIPPER_MARGIN_MM = 5.0
GRIPPER_RANGE_MM = (MIN_OPENING - GRIPPER_MARGIN_MM, MAX_OPENING + GRIPPER_MARGIN_MM)
"""Gripper openings joints.json may hold: the fingers' travel and a margin (mm)."""
READ_TRIES = 3
"""Reads of a frame folder before giving up on one that saves keep replacing."""


def save_frame(frame: Frame, folder: str | os.PathLike) -> Path:
    """Write ``frame`` into ``folder`` as one unit and return the folder path.

    The files are written into a new hidden folder beside ``folder``, which then takes its place: a reader finds
    the previous frame or this one, whole, and a save that fails half-way leaves the previous frame as it was. An
    existing ``folder`` may hold only a frame's files (a labelled frame's ``truth.json`` is not thrown away):
    ArmLabError otherwise, and nothing is written. Depth is converted to millimetres whatever
    ``frame.depth_scale`` is (rounded, clipped to 65535 mm).
    """
    folder = Path(folder)
    _check_frame_shapes(frame)
    _check_replaceable(folder)
    files = {
        "color.png": _encode_png(np.ascontiguousarray(frame.color), folder / "color.png"),
        "depth.png": _encode_png(_depth_in_mm(frame), folder / "depth.png"),
        "camera.json": json_text(_camera_document(frame)).encode(),
    }
    if frame.joints is not None:
        files["joints.json"] = json_text(_joints_document(frame)).encode()
    with write_folder_atomic(folder) as staging:
        for name, data in files.items():
            write_bytes_atomic(staging / name, data)
    return folder


def load_frame(folder: str | os.PathLike) -> Frame:
    """Read the frame folder ``folder``; raise ``BadFileError`` naming the file if anything is missing or wrong.

    Every file is read from the one folder that was opened; if a save swapped a new frame in meanwhile, the new
    frame is read instead, so the frame returned never mixes two saves.
    """
    folder = Path(folder)
    for _ in range(READ_TRIES):
        frame = _read_once(folder)
        if frame is not None:
            return frame
    raise BadFileError(f"{folder} was saved over {READ_TRIES} times while being read; read it once saving stops")


def _read_once(folder: Path) -> Frame | None:
    """The frame in ``folder``, or None when a save swapped another folder in while it was being read."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except NotADirectoryError:
        raise BadFileError(f"{folder} is a file, not a frame folder: give the frame folder that holds it "
                           f"({folder.parent})") from None
    except FileNotFoundError:
        raise BadFileError(f"{folder} is not a frame folder (no such directory)") from None
    except OSError as error:
        raise BadFileError(f"{folder}: cannot open the frame folder ({error.strerror})") from None
    try:
        try:
            frame = _read_frame(folder, fd)
        except BadFileError:
            if _still_at(folder, fd):
                raise
            return None
        return frame if _still_at(folder, fd) else None
    finally:
        os.close(fd)


def _read_frame(folder: Path, fd: int) -> Frame:
    camera = _parse_camera(folder / "camera.json", fd)
    width, height = camera["width"], camera["height"]
    color = _read_png(folder / "color.png", fd, PngHeader(width, height, 8, COLOR_TYPE_RGB), (height, width, 3),
                      "an 8-bit 3-channel (BGR) image")
    depth = _read_png(folder / "depth.png", fd, PngHeader(width, height, 16, COLOR_TYPE_GREY), (height, width),
                      "a 16-bit single-channel image")
    joints, gripper_mm = _parse_joints(folder / "joints.json", fd)
    for array in (color, depth):
        array.setflags(write=False)
    return Frame(
        color=color,
        depth=depth,
        K=camera["K"],
        distortion=camera["distortion"],
        depth_scale=camera["depth_scale"],
        joints=joints,
        gripper_mm=gripper_mm,
    )


def _still_at(folder: Path, fd: int) -> bool:
    """True when ``folder`` is still the folder open as ``fd`` (no save swapped another in)."""
    try:
        now, opened = os.stat(folder), os.fstat(fd)
    except OSError:
        return False
    return (now.st_dev, now.st_ino) == (opened.st_dev, opened.st_ino)


def _check_replaceable(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise ArmLabError(f"{folder} is a file; save the frame into a folder (nothing was written)")
    others = sorted(p.name for p in folder.iterdir() if p.name not in FRAME_FILES) if folder.is_dir() else []
    if others:
        raise ArmLabError(f"{folder} holds {', '.join(others)} besides a frame's files; save the frame into a new "
                          "folder (nothing was written)")


def _check_frame_shapes(frame: Frame) -> None:
    color, depth = np.asarray(frame.color), np.asarray(frame.depth)
    if color.dtype != np.uint8 or color.ndim != 3 or color.shape[2] != 3:
        raise ValueError(f"frame colour must be H×W×3 uint8, got {color.shape} {color.dtype}")
    if depth.shape != color.shape[:2]:
        raise ValueError(f"frame depth {depth.shape} does not match colour {color.shape[:2]}")


def _depth_in_mm(frame: Frame) -> np.ndarray:
    depth = np.asarray(frame.depth)
    if depth.dtype == np.uint16 and frame.depth_scale == DEPTH_SCALE_MM:
        return np.ascontiguousarray(depth)
    mm = np.rint(depth.astype(np.float64) * (frame.depth_scale * 1000.0))
    return np.clip(mm, 0, 65535).astype(np.uint16)


def _camera_document(frame: Frame) -> dict:
    return {
        "format": CAMERA_FORMAT,
        "version": VERSION,
        "width": frame.width,
        "height": frame.height,
        "K": np.asarray(frame.K, dtype=float).tolist(),
        "distortion": np.asarray(frame.distortion, dtype=float).ravel().tolist(),
        "depth_scale": DEPTH_SCALE_MM,
    }


def _joints_document(frame: Frame) -> dict:
    joints = np.asarray(frame.joints, dtype=float).ravel()
    if joints.shape != (N_JOINTS,):
        raise ValueError(f"frame joints must be {N_JOINTS} angles (rad), got {joints.shape}")
    gripper = None if frame.gripper_mm is None else float(frame.gripper_mm)
    return {"format": JOINTS_FORMAT, "version": VERSION, "joints": joints.tolist(), "gripper_mm": gripper}


def _encode_png(image: np.ndarray, path: Path) -> bytes:
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise BadFileError(f"could not encode {path} as PNG")
    return data.tobytes()


def _read_json(path: Path, fd: int, expected_format: str) -> dict:
    try:
        document = read_json(path, JSON_LIMIT_BYTES, path.name, dir_fd=fd)
    except FileNotFoundError:
        raise BadFileError(f"{path} is missing") from None
    except (OSError, ValueError) as e:
        raise BadFileError(f"{path} is not valid JSON: {e}") from e
    if not isinstance(document, dict):
        raise BadFileError(f"{path} must hold a JSON object")
    if document.get("format", expected_format) != expected_format:
        raise BadFileError(f"{path} has format {document['format']!r}, expected {expected_format!r}")
    version = document.get("version", VERSION)
    if not isinstance(version, int) or not 1 <= version <= VERSION:
        raise BadFileError(f"{path} has version {version!r}; this program reads version {VERSION}")
    return document


def _parse_camera(path: Path, fd: int) -> dict:
    document = _read_json(path, fd, CAMERA_FORMAT)
    for key in ("width", "height", "K", "distortion"):
        if key not in document:
            raise BadFileError(f"{path} lacks {key!r}")
    width, height = document["width"], document["height"]
    try:
        K, distortion = check_intrinsics(document["K"], document["distortion"], width, height)
    except ValueError as error:
        raise BadFileError(f"{path}: {error}; write the camera's own intrinsics there (its factory K and "
                           "distortion)") from None
    try:
        depth_scale = number(document.get("depth_scale", DEPTH_SCALE_MM), "depth_scale", *DEPTH_SCALE_RANGE)
    except ValueError as error:
        raise BadFileError(f"{path}: {error} (metres per depth unit; RealSense cameras use 0.0001 to 0.001)") \
            from None
    return {"width": width, "height": height, "K": K, "distortion": distortion, "depth_scale": depth_scale}


def _parse_joints(path: Path, fd: int) -> tuple[np.ndarray | None, float | None]:
    if not _exists(path, fd):
        return None, None
    document = _read_json(path, fd, JOINTS_FORMAT)
    try:
        joints = np.array(joint_angles(document.get("joints"), "joints", JOINT_MARGIN_RAD))
        gripper = document.get("gripper_mm")
        if gripper is not None:
            gripper = number(gripper, "gripper_mm", *GRIPPER_RANGE_MM)
    except ValueError as error:
        raise BadFileError(f"{path}: {error} — not what the arm can report; fix or delete joints.json") from None
    joints.setflags(write=False)
    return joints, gripper


def _exists(path: Path, fd: int) -> bool:
    try:
        os.stat(path.name, dir_fd=fd)
    except FileNotFoundError:
        return False
    return True


def _read_png(path: Path, fd: int, expected: PngHeader, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        data = read_limited(path, max_file_bytes(expected), f"{expected.describe()} PNG", dir_fd=fd)
    except FileNotFoundError:
        raise BadFileError(f"{path} is missing") from None
    except OSError as e:
        raise BadFileError(f"cannot read {path}: {e}") from e
    try:
        header = png_header(data)
        if header != expected:
            raise BadFileError(f"{path} is a {header.describe()} PNG; expected {what} of shape {shape} (camera.json's "
                               "width and height); save the frame again")
        return decode_png(data, expected)
    except ValueError as error:
        raise BadFileError(f"{path} is not a readable PNG: it {error}; save the frame again") from None

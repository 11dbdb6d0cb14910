"""Save and load a ``Frame`` as a frame folder, the format every offline command reads.

A frame folder holds ``color.png`` (8-bit BGR, as ``cv2.imwrite`` writes it), ``depth.png`` (16-bit, depth in
millimetres aligned to colour, 0 = no data), ``camera.json`` (width, height, colour intrinsics K in px,
distortion k1 k2 p1 p2 k3, depth scale 0.001 m per unit) and optionally ``joints.json`` (five joint angles in
rad and the gripper opening in mm). Each file is written under a temporary name and moved into place with
``os.replace``; loading validates every file before returning, so a bad folder yields ``BadFileError`` and no
frame. Files without ``"format"``/``"version"`` (the bare shape DESIGN.md shows) are accepted on load.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import cv2
import numpy as np

from armlab.errors import BadFileError
from armlab.files import write_bytes_atomic
from armlab.hardware.camera import Frame

CAMERA_FORMAT = "armlab-frame"
JOINTS_FORMAT = "armlab-joints"
VERSION = 1
DEPTH_SCALE_MM = 0.001
N_JOINTS = 5
DISTORTION_LENGTHS = (4, 5, 8, 12, 14)


def save_frame(frame: Frame, folder: str | os.PathLike) -> Path:
    """Write ``frame`` into ``folder`` (created if needed) and return the folder path.

    Depth is converted to millimetres whatever ``frame.depth_scale`` is (rounded, clipped to 65535 mm).
    A ``joints.json`` left from an earlier frame is removed when ``frame`` has no joints.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    _check_frame_shapes(frame)
    files = {
        "color.png": _encode_png(np.ascontiguousarray(frame.color), folder / "color.png"),
        "depth.png": _encode_png(_depth_in_mm(frame), folder / "depth.png"),
        "camera.json": _json_bytes(_camera_document(frame)),
    }
    if frame.joints is not None:
        files["joints.json"] = _json_bytes(_joints_document(frame))
    for name, data in files.items():
        write_bytes_atomic(folder / name, data)
    if frame.joints is None:
        (folder / "joints.json").unlink(missing_ok=True)
    return folder


def load_frame(folder: str | os.PathLike) -> Frame:
    """Read the frame folder ``folder``; raise ``BadFileError`` naming the file if anything is missing or wrong."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BadFileError(f"{folder} is not a frame folder (no such directory)")
    camera = _parse_camera(folder / "camera.json")
    width, height = camera["width"], camera["height"]
    color = _read_png(folder / "color.png", np.uint8, (height, width, 3), "an 8-bit 3-channel (BGR) image")
    depth = _read_png(folder / "depth.png", np.uint16, (height, width), "a 16-bit single-channel image")
    joints, gripper_mm = _parse_joints(folder / "joints.json")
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


def _json_bytes(document: dict) -> bytes:
    return (json.dumps(document, indent=2) + "\n").encode()


def _read_json(path: Path, expected_format: str) -> dict:
    try:
        document = json.loads(path.read_text())
    except FileNotFoundError:
        raise BadFileError(f"{path} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadFileError(f"{path} is not valid JSON: {e}") from e
    if not isinstance(document, dict):
        raise BadFileError(f"{path} must hold a JSON object")
    if document.get("format", expected_format) != expected_format:
        raise BadFileError(f"{path} has format {document['format']!r}, expected {expected_format!r}")
    version = document.get("version", VERSION)
    if not isinstance(version, int) or not 1 <= version <= VERSION:
        raise BadFileError(f"{path} has version {version!r}; this program reads version {VERSION}")
    return document


def _parse_camera(path: Path) -> dict:
    document = _read_json(path, CAMERA_FORMAT)
    for key in ("width", "height", "K", "distortion"):
        if key not in document:
            raise BadFileError(f"{path} lacks {key!r}")
    width, height = document["width"], document["height"]
    if not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in (width, height)):
        raise BadFileError(f"{path}: width and height must be positive integers, got {width!r}, {height!r}")
    K = _numbers(path, "K", document["K"])
    if K.shape != (3, 3):
        raise BadFileError(f"{path}: K must be a 3×3 matrix, got shape {K.shape}")
    distortion = _numbers(path, "distortion", document["distortion"])
    if distortion.ndim != 1 or distortion.size not in DISTORTION_LENGTHS:
        raise BadFileError(f"{path}: distortion must be a list of 5 numbers (k1 k2 p1 p2 k3), got {distortion.shape}")
    depth_scale = document.get("depth_scale", DEPTH_SCALE_MM)
    if not _is_number(depth_scale) or depth_scale <= 0:
        raise BadFileError(f"{path}: depth_scale must be a positive number (m per unit), got {depth_scale!r}")
    return {"width": width, "height": height, "K": K, "distortion": distortion, "depth_scale": float(depth_scale)}


def _parse_joints(path: Path) -> tuple[np.ndarray | None, float | None]:
    if not path.exists():
        return None, None
    document = _read_json(path, JOINTS_FORMAT)
    if "joints" not in document:
        raise BadFileError(f"{path} lacks 'joints'")
    joints = _numbers(path, "joints", document["joints"])
    if joints.shape != (N_JOINTS,):
        raise BadFileError(f"{path}: joints must be {N_JOINTS} angles in rad, got shape {joints.shape}")
    gripper = document.get("gripper_mm")
    if gripper is not None and not _is_number(gripper):
        raise BadFileError(f"{path}: gripper_mm must be a number (mm) or null, got {gripper!r}")
    joints.setflags(write=False)
    return joints, None if gripper is None else float(gripper)


def _numbers(path: Path, key: str, value) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise BadFileError(f"{path}: {key} must hold only numbers, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise BadFileError(f"{path}: {key} holds a non-finite number")
    return array


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _read_png(path: Path, dtype, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise BadFileError(f"{path} is missing") from None
    except OSError as e:
        raise BadFileError(f"cannot read {path}: {e}") from e
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED) if data else None
    if image is None:
        raise BadFileError(f"{path} is not a readable PNG (truncated or corrupt); save the frame again")
    if image.dtype != dtype or image.shape != shape:
        raise BadFileError(f"{path} is {image.shape} {image.dtype}; expected {what} of shape {shape}")
    return image

"""Calibration benchmark on simulated frames with ground truth.

1. Over 50 random lab-like camera poses (with the depth errors of real stations: an offset and the depth cloud
   tilted up to 3° against the colour camera): extrinsic and world-point errors of
   PnP (tags + grid), the rigid transform (tags + depth) and the naive hand-measured extrinsic of checkpoint 1
   (position measured to ±5 mm, tilt to 2°, roll and yaw taken as zero), and the time to calibrate.
2. The handout's checkpoint 2, part 1 with the camera rotated: the reported (x, y, z) of the centre of the top
   of stacks of 0, 1, 2, 4 and 6 large blocks at (0, 175), (−300, −75), (300, −75) and (300, 325).

The world-point error is the RMS over bare-board pixels of |pixel → world − truth| with the 5×5 median depth
the station's readouts use. Exits 1 if PnP misses a target: translation < 1 mm, rotation < 0.1°, world-point
error < 2 mm RMS, grid reprojection < 0.5 px RMS (on every pose), checkpoint errors < 2 mm RMS.

usage: python benchmarks/calibration.py [--poses N]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from armlab.errors import CalibrationError
from armlab.hardware.sim.frames import ray_plane_points, simulated_frame
from armlab.hardware.sim.render import LABEL_BOARD, CameraModel, lab_extrinsic
from armlab.hardware.sim.scenes import CHECKPOINT_SPOTS, checkpoint_stacks
from armlab.kinematics.transforms import invert, rot_z, transform
from armlab.vision.apriltags import TagDetector
from armlab.vision.calibration import Calibration, calibrate
from armlab.vision.camera_model import sample_depth
from armlab.vision.depth_correction import DepthCorrection
from armlab.vision.extrinsics import rotation_error_deg, straight_down_extrinsic

TARGETS = {"translation_mm": 1.0, "rotation_deg": 0.1, "world_rms_mm": 2.0, "grid_rms_px": 0.5, "checkpoint_mm": 2.0}


def world_rms(cal: Calibration, frame, result, step: int = 9) -> float:
    """RMS world-point error (mm) over bare-board pixels on a ``step`` grid."""
    vs, us = np.nonzero(result.labels[::step, ::step] == LABEL_BOARD)
    pixels = np.column_stack([us * step, vs * step]).astype(float)
    depth_image = frame.depth_mm()
    depth = np.array([sample_depth(depth_image, p) for p in pixels])
    pixels, depth = pixels[depth > 0], depth[depth > 0]
    error = np.linalg.norm(cal.pixel_to_world(pixels, depth) - ray_plane_points(result, pixels, 0.0), axis=1)
    return float(np.sqrt(np.mean(error**2)))


def hand_measured(result, rng) -> Calibration:
    """Checkpoint 1's extrinsic: the camera's position measured by tape (±5 mm), its tilt by eye (2° off)."""
    T_wc = result.T_world_camera
    optical_axis = T_wc[:3, 2]
    tilt = math.atan2(optical_axis[1], -optical_axis[2])
    position = T_wc[:3, 3] + rng.uniform(-5.0, 5.0, 3)
    E = straight_down_extrinsic(position, tilt + math.radians(2.0))
    return Calibration(K=result.K, distortion=result.distortion, width=1280, height=720, T_camera_world=E,
                       depth=DepthCorrection(), method="hand-measured")


def pose_errors(cal: Calibration, result) -> tuple[float, float]:
    translation = float(np.linalg.norm(cal.T_world_camera[:3, 3] - result.T_world_camera[:3, 3]))
    return translation, rotation_error_deg(cal.T_camera_world, invert(result.T_world_camera))


def summarise(rows: list[dict], key: str) -> str:
    values = np.array([r[key] for r in rows if np.isfinite(r[key])])
    return f"{np.mean(values):8.3f} {np.max(values):8.3f}" if len(values) else f"{'—':>8} {'—':>8}"


def run_poses(count: int, detector: TagDetector) -> tuple[dict[str, list[dict]], list[str]]:
    rng = np.random.default_rng(0)
    rows: dict[str, list[dict]] = {"pnp": [], "rigid": [], "hand-measured": []}
    failures = []
    for seed in range(count):
        bias, tilt = rng.uniform(-10.0, 10.0), rng.uniform(-2.1, 2.1, 2)
        frame, result = simulated_frame(camera_seed=100 + seed, depth_bias_mm=bias, depth_tilt_deg=tuple(tilt),
                                        seed=seed)
        for method in ("pnp", "rigid"):
            start = time.perf_counter()
            try:
                cal = calibrate(frame, method=method, detector=detector)
            except CalibrationError as error:
                failures.append(f"pose {seed} {method}: {error}")
                continue
            elapsed = time.perf_counter() - start
            translation, rotation = pose_errors(cal, result)
            rows[method].append({"translation_mm": translation, "rotation_deg": rotation,
                                 "world_rms_mm": world_rms(cal, frame, result), "grid_rms_px": cal.grid_rms_px,
                                 "time_ms": elapsed * 1000})
        cal = hand_measured(result, rng)
        translation, rotation = pose_errors(cal, result)
        rows["hand-measured"].append({"translation_mm": translation, "rotation_deg": rotation,
                                      "world_rms_mm": world_rms(cal, frame, result), "grid_rms_px": math.nan,
                                      "time_ms": math.nan})
    return rows, failures


def rotated_camera() -> CameraModel:
    """The lab camera turned 8° about the vertical and rolled 3°, as the handout asks."""
    E = lab_extrinsic(None)
    T_wc = invert(E)
    turned = transform(rot_z(math.radians(8.0)), (0.0, 0.0, 0.0)) @ T_wc
    turned[:3, :3] = turned[:3, :3] @ rot_z(math.radians(3.0))
    return CameraModel(T_world_camera=turned)


def run_checkpoint(detector: TagDetector) -> list[tuple]:
    """(blocks, spot, reported xyz, true xyz) for the 20 checkpoint measurements, with the camera rotated."""
    camera = rotated_camera()
    rows = []
    for height, objects in checkpoint_stacks().items():
        frame, result = simulated_frame(objects=objects, camera=camera, depth_bias_mm=6.0, depth_tilt_deg=(-1.3, 0.5))
        cal = calibrate(frame, detector=detector)
        for x, y in CHECKPOINT_SPOTS:
            top = max((o.top for o in objects if (o.x, o.y) == (x, y)), default=0.0)
            truth = np.array([x, y, top])
            pixel = np.round(cal.world_to_pixel(truth)[0])
            reported = cal.world_at_pixel(frame.depth_mm(), pixel)
            true_at_pixel = ray_plane_points(result, [pixel], top)[0]
            rows.append((height, (x, y), reported, true_at_pixel))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=50)
    args = parser.parse_args(argv)
    detector = TagDetector()

    rows, failures = run_poses(args.poses, detector)
    print(f"Extrinsic calibration over {args.poses} random camera poses (mean / max)")
    print(f"{'method':<16}{'translation mm':>18}{'rotation deg':>18}{'world RMS mm':>18}{'grid RMS px':>18}"
          f"{'time ms':>18}")
    for method, method_rows in rows.items():
        cells = "".join(f"{summarise(method_rows, k):>18}" for k in
                        ("translation_mm", "rotation_deg", "world_rms_mm", "grid_rms_px", "time_ms"))
        print(f"{method:<16}{cells}")

    checkpoint = run_checkpoint(detector)
    print("\nCheckpoint 2, part 1 (camera rotated 8°): reported centre of the top of each stack")
    print(f"{'blocks':>6} {'spot':>12} {'reported x, y, z (mm)':>28} {'error (mm)':>11}")
    errors = []
    for height, spot, reported, truth in checkpoint:
        if reported is None:
            print(f"{height:>6} {str(spot):>12} {'no depth':>28}")
            errors.append(math.inf)
            continue
        error = float(np.linalg.norm(reported - truth))
        errors.append(error)
        print(f"{height:>6} {str(spot):>12} {reported[0]:9.1f}{reported[1]:9.1f}{reported[2]:9.1f}  {error:10.2f}")
    checkpoint_rms = float(np.sqrt(np.mean(np.square(errors))))
    print(f"RMS error over the {len(errors)} measurements: {checkpoint_rms:.2f} mm")

    pnp = rows["pnp"]
    for key in ("translation_mm", "rotation_deg", "world_rms_mm", "grid_rms_px"):
        worst = max((r[key] for r in pnp), default=math.inf)
        if worst >= TARGETS[key]:
            failures.append(f"PnP {key} reached {worst:.3f} (target < {TARGETS[key]})")
    if len(pnp) < args.poses:
        failures.append(f"PnP calibrated only {len(pnp)} of {args.poses} poses")
    if checkpoint_rms >= TARGETS["checkpoint_mm"]:
        failures.append(f"checkpoint RMS {checkpoint_rms:.2f} mm (target < {TARGETS['checkpoint_mm']})")
    for reason in failures:
        print(f"TARGET MISSED: {reason}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())

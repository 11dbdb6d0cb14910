"""Block detection benchmark: 200 random level-3 scenes against the simulation's ground truth.

Scenes: 50 each of Pick 'n sort, Line 'em up, Stack 'em high and Sort 'n stack at level 3, seen from five camera
poses with a real station's depth errors each (an offset and the depth cloud tilted against the colour camera;
calibrated once per pose from an empty board) and a new lighting
seed per scene; the arm in its sleep pose. Truth is the top of every column whose top face the arm does not hide
(≥ 90% of it visible). A detection matches the nearest unmatched truth top within 15 mm.

Prints precision, recall, colour / size / stack-level accuracy, position error (x, y, z of the top face) and yaw
error (modulo 90°) median and 95th percentile, blocks reported on distractors, distractor kinds right, and the
time per frame of ``detect_blocks`` on one OpenCV thread (rendering and calibration excluded): the thread's CPU
time, which a busy shared machine does not inflate, and the wall time. Exits 1 when a target is missed.

usage: python benchmarks/blocks.py [--scenes N]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import cv2
import numpy as np

from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.render import LABEL_OBJECT
from armlab.hardware.sim.scenes import make_scene
from armlab.vision.apriltags import TagDetector
from armlab.vision.block_scoring import column_tops, match_blocks, top_face_visible
from armlab.vision.blocks import DetectionConfig, detect_blocks
from armlab.vision.calibration import calibrate
from armlab.vision.heightmap import world_maps

EVENTS = ("pick_n_sort", "line_em_up", "stack_em_high", "sort_n_stack")
CAMERAS = {None: (0.0, (0.0, 0.0)), 11: (6.0, (-1.3, 0.5)), 12: (-5.0, (1.8, -0.4)), 13: (3.0, (-0.6, -2.2)),
           14: (-8.0, (2.4, 1.1))}
"""Camera seed → (depth bias mm, depth tilt about the camera's x and y, deg) of that camera."""
TARGETS = {"precision": 0.99, "recall": 0.99, "colour": 0.995, "size": 0.995, "position_p95": 3.0, "yaw_p95": 3.0,
           "distractor_blocks": 0, "time_median": 15.0}


def calibrations(detector: TagDetector) -> dict:
    cals = {}
    for seed, (bias, tilt) in CAMERAS.items():
        frame, _ = simulated_frame(camera_seed=seed, depth_bias_mm=bias, depth_tilt_deg=tilt)
        cals[seed] = calibrate(frame, detector=detector)
        world_maps(cals[seed])
    return cals


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=200)
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    cals = calibrations(TagDetector())
    config = DetectionConfig()
    seeds = list(CAMERAS)
    detected = truth_count = matched = colour_ok = size_ok = level_ok = on_distractors = 0
    kinds_ok = kinds_total = 0
    position, xy, yaw, times, cpu_times = [], [], [], [], []
    failures = []
    for i in range(args.scenes):
        name, seed = EVENTS[i % len(EVENTS)], i // len(EVENTS)
        camera = seeds[i % len(seeds)]
        bias, tilt = CAMERAS[camera]
        objects = make_scene(name, 3, seed)
        frame, result = simulated_frame(objects, camera_seed=camera, seed=1000 + i, depth_bias_mm=bias,
                                        depth_tilt_deg=tilt)
        detect_blocks(frame, cals[camera], config)
        start, cpu = time.perf_counter(), time.thread_time()
        detections = detect_blocks(frame, cals[camera], config)
        times.append(1000.0 * (time.perf_counter() - start))
        cpu_times.append(1000.0 * (time.thread_time() - cpu))
        tops = [t for t in column_tops(objects) if top_face_visible(t.obj, result, LABEL_OBJECT + t.obj.id)]
        cubes = [t for t in tops if t.obj.kind == "cube"]
        others = [t.obj for t in tops if t.obj.kind != "cube"]
        matches, missed = match_blocks(list(detections.blocks), cubes)
        detected += len(detections.blocks)
        truth_count += len(cubes)
        for m in matches:
            if m.truth is None:
                near = any(math.hypot(m.block.x - o.x, m.block.y - o.y) < 20.0 for o in others)
                on_distractors += near
                failures.append(f"{name} seed {seed}: false {m.block.color} {m.block.size} at "
                                f"({m.block.x:.0f}, {m.block.y:.0f}, {m.block.z:.0f})" + (" on a distractor" * near))
                continue
            t = m.truth
            matched += 1
            colour_ok += m.block.color == t.obj.color
            size_ok += m.block.size == t.obj.size
            level_ok += m.block.stack_level == t.stack_level
            position.append(m.position_mm)
            xy.append(m.xy_mm)
            yaw.append(m.yaw_deg)
            if (m.block.color, m.block.size, m.block.stack_level) != (t.obj.color, t.obj.size, t.stack_level):
                failures.append(f"{name} seed {seed}: {t.obj.color} {t.obj.size} level {t.stack_level} read as "
                                f"{m.block.color} {m.block.size} level {m.block.stack_level}")
        failures += [f"{name} seed {seed}: missed {t.obj.color} {t.obj.size} level {t.stack_level} at "
                     f"({t.obj.x:.0f}, {t.obj.y:.0f})" for t in missed]
        for o in others:
            kinds_total += 1
            kinds_ok += any(d.kind == o.kind and math.hypot(d.x - o.x, d.y - o.y) < 20.0
                            for d in detections.distractors)
    figures = {
        "precision": matched / max(detected, 1), "recall": matched / max(truth_count, 1),
        "colour": colour_ok / max(matched, 1), "size": size_ok / max(matched, 1),
        "position_p95": float(np.percentile(position, 95)), "yaw_p95": float(np.percentile(yaw, 95)),
        "distractor_blocks": on_distractors, "time_median": float(np.median(cpu_times)),
    }
    rows = [
        ("scenes / truth tops / detected", f"{args.scenes} / {truth_count} / {detected}", ""),
        ("precision", f"{100 * figures['precision']:.2f} %", "≥ 99 %"),
        ("recall", f"{100 * figures['recall']:.2f} %", "≥ 99 %"),
        ("colour accuracy", f"{100 * figures['colour']:.2f} %", "≥ 99.5 %"),
        ("size accuracy", f"{100 * figures['size']:.2f} %", "≥ 99.5 %"),
        ("stack level accuracy", f"{100 * level_ok / max(matched, 1):.2f} %", ""),
        ("position error x,y,z median / p95", f"{np.median(position):.2f} / {figures['position_p95']:.2f} mm",
         "p95 ≤ 3 mm"),
        ("  of which x,y median / p95", f"{np.median(xy):.2f} / {np.percentile(xy, 95):.2f} mm", ""),
        ("yaw error median / p95", f"{np.median(yaw):.2f} / {figures['yaw_p95']:.2f} °", "p95 ≤ 3°"),
        ("blocks reported on distractors", f"{on_distractors}", "0"),
        ("distractor kinds right", f"{kinds_ok} / {kinds_total}", ""),
        ("CPU time per frame median / p95", f"{np.median(cpu_times):.1f} / {np.percentile(cpu_times, 95):.1f} ms",
         "median ≤ 15 ms"),
        ("wall time per frame median / p95", f"{np.median(times):.1f} / {np.percentile(times, 95):.1f} ms",
         "(shared machine)"),
    ]
    print(f"{'block detection, level-3 scenes':36s} {'measured':>24s}   target")
    for label, value, target in rows:
        print(f"{label:36s} {value:>24s}   {target}")
    for line in failures[:20]:
        print("  " + line)
    missed_targets = [k for k, v in figures.items()
                      if (v > TARGETS[k] if k in ("position_p95", "yaw_p95", "distractor_blocks", "time_median")
                          else v < TARGETS[k])]
    if missed_targets:
        print("targets missed: " + ", ".join(missed_targets))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Calibration and block detection on real RealSense frames from past lab stations, against their hand labels.

The corpus is a folder of frame folders (default ``../shared/real`` beside the repository; its images are not
part of the project: several sources carry no licence to redistribute). For every frame with colour:

- the default calibration (PnP on the AprilTags, depth correction): whether it succeeds, the depth's fitted
  misalignment, and how flat the corrected bare board reads (95th percentile of |z| over 25 mm squares, and over
  single pixels, which adds the sensor's noise);
- where the frame's ``SOURCE.md`` lists measured points ``(u,v,d)->(x,y,z)``: pixel + depth → world with the
  depth the frame itself holds at the pixel (5×5 median), error per point. Points on the board (z = 0: grid
  points) are held to 5 mm in x, y and z; points above it (stack tops, whose z the source states from the
  blocks' nominal size rather than measures) to 5 mm in x and y, their z difference printed beside;
- where it has ``truth.json``: block detection scored against the labels (``armlab score``), and the time per
  frame of ``detect_blocks`` on one OpenCV thread (the thread's CPU time, median of repeats).

Prints a table per frame and the pooled figures; exits 1 when a target is missed, 2 when there is no corpus.

usage: python benchmarks/real.py [--corpus DIR] [--repeats N] [-v]
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from armlab.board import DEFAULT_BOARD
from armlab.errors import ArmLabError
from armlab.hardware.frame_folder import load_frame
from armlab.vision.blocks import detect_blocks
from armlab.vision.calibration import calibrate
from armlab.vision.calibration_report import board_flatness
from armlab.vision.label_scoring import FIGURES, Score, score_frame
from armlab.vision.truth import TRUTH_FILE, load_truth

DEFAULT_CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "real"
TARGETS = {"recall": 0.97, "precision": 0.97, "colour": 0.97, "size": 0.98, "stack_level": 0.95}
TIME_TARGET_MS = 15.0
FLATNESS_TARGET_MM = 2.0
POINT_TARGET_MM = 5.0
POINT = re.compile(r"\((\d+(?:\.\d+)?),\s*(\d+(?:\.\d+)?),\s*(\d+(?:\.\d+)?)\)\s*->\s*"
                   r"\((-?\d+(?:\.\d+)?),\s*(-?\d+(?:\.\d+)?),\s*(-?\d+(?:\.\d+)?)\)")
"""A measured point in a SOURCE.md: (u,v,d)->(x,y,z)."""


def measured_points(folder: Path) -> list[tuple[tuple[float, float], tuple[float, float, float]]]:
    """((u, v) px, (x, y, z) mm) pairs a frame's SOURCE.md lists."""
    source = folder / "SOURCE.md"
    if not source.exists():
        return []
    found = POINT.findall(source.read_text())
    return [((float(u), float(v)), (float(x), float(y), float(z))) for u, v, _, x, y, z in found]


def cpu_ms(function, repeats: int) -> float:
    """Median thread CPU time (ms) of ``function()`` over ``repeats`` calls after one warm-up."""
    function()
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        function()
        times.append(1000.0 * (time.thread_time() - start))
    return float(np.median(times))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS, help="folder of frame folders")
    parser.add_argument("--repeats", type=int, default=15, help="timed detections per labelled frame")
    parser.add_argument("-v", "--verbose", action="store_true", help="list every miss and mislabel")
    args = parser.parse_args(argv)
    if not args.corpus.is_dir():
        print(f"no real-frame corpus at {args.corpus}; give one with --corpus DIR")
        return 2
    cv2.setNumThreads(1)
    pooled, times, problems, point_errors = Score(), [], [], []

    print(f"{'frame':24s} {'calibration':44s} {'board p95':>15s}  {'recall prec colour size level':31s} {'ms':>5s}")
    for folder in sorted(p for p in args.corpus.iterdir() if p.is_dir()):
        name = folder.name
        if not (folder / "color.png").exists():
            print(f"{name:24s} skipped: no colour image (a depth-only frame cannot be calibrated from its tags)")
            continue
        frame = load_frame(folder)
        truth = load_truth(folder) if (folder / TRUTH_FILE).exists() else None
        try:
            cal = calibrate(frame)
        except ArmLabError as error:
            print(f"{name:24s} calibration FAILED: {error}")
            if truth is None or truth.calibration_ok:
                problems.append(f"{name}: calibration failed")
            if truth is not None:
                pooled.add(Score(cubes=sum(p.scored_cube for p in truth.pieces)))
            continue
        flat = board_flatness(frame, cal, DEFAULT_BOARD)
        about_x, about_y = cal.depth.misalignment_deg
        cal_text = (f"tags {''.join(str(t) for t in cal.tags_used)} {cal.reprojection_error_px:.2f} px, "
                    f"tilt {about_x:+.2f}°/{about_y:+.2f}°, {cal.depth.offset_mm:+.1f} mm")
        board_text = f"{flat.cell_p95_mm:.2f} ({flat.pixel_p95_mm:.1f}) mm"
        if flat.cell_p95_mm > FLATNESS_TARGET_MM:
            problems.append(f"{name}: board p95 {flat.cell_p95_mm:.2f} mm")
        depth = frame.depth_mm()
        for pixel, world in measured_points(folder):

            seen = cal.world_at_pixel(depth, pixel)
            error = float("inf") if seen is None else float(np.linalg.norm(seen - np.array(world)))
            point_errors.append((name, pixel, world, seen, error))
        if truth is None:
            found = detect_blocks(frame, cal)
            print(f"{name:24s} {cal_text:44s} {board_text:>15s}  (unlabelled: {len(found.blocks)} blocks, "
                  f"{len(found.distractors)} distractors)")
            continue
        detections = detect_blocks(frame, cal)
        score = score_frame(detections, cal, truth, name)
        pooled.add(score)
        ms = cpu_ms(lambda frame=frame, cal=cal: detect_blocks(frame, cal), args.repeats)
        times.append(ms)
        f = score.figures()
        figures = " ".join(f"{f[k]:.2f}" for k in FIGURES)
        print(f"{name:24s} {cal_text:44s} {board_text:>15s}  {figures:31s} {ms:5.1f}")
    print()
    for name, pixel, world, seen, error in point_errors:
        where = "no depth" if seen is None else "(" + ", ".join(f"{v:.1f}" for v in seen) + ")"
        held = error
        text = f"{error:.1f} mm"
        if world[2] > 0 and seen is not None:
            held = float(np.hypot(*(seen[:2] - np.array(world[:2]))))
            text = f"x, y {held:.1f} mm (z {seen[2] - world[2]:+.1f} mm from the stated height; 3-D {error:.1f} mm)"
        print(f"{name}: px {pixel} → {where} mm, source {world}: {text}")
        if held > POINT_TARGET_MM:
            problems.append(f"{name}: point {world} off by {held:.1f} mm")
    figures = pooled.figures()
    print()
    print(f"pooled over labelled frames: {pooled.cubes} labelled cubes, {pooled.blocks} blocks reported, "
          f"{pooled.matched} matched, {pooled.false_blocks} false")
    for key in FIGURES:
        mark = "" if figures[key] >= TARGETS[key] else "   MISSED"
        print(f"  {key:12s} {figures[key]:.3f}   target ≥ {TARGETS[key]:.2f}{mark}")
        if figures[key] < TARGETS[key]:
            problems.append(f"{key} {figures[key]:.3f} < {TARGETS[key]}")
    median_ms = float(np.median(times)) if times else float("nan")
    print(f"  {'time':12s} {median_ms:.1f} ms median CPU per frame (one thread)   target ≤ {TIME_TARGET_MS:.0f} ms")
    if not median_ms <= TIME_TARGET_MS:
        problems.append(f"detection {median_ms:.1f} ms > {TIME_TARGET_MS} ms")
    if args.verbose:
        for line in pooled.misses + pooled.mislabels + pooled.false_positives:
            print("  " + line)
    if problems:
        print("targets missed: " + "; ".join(problems))
        return 1
    print("all targets met")
    return 0


if __name__ == "__main__":
    sys.exit(main())

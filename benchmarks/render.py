"""Simulated RGB-D camera benchmark: 1280×720 colour + depth + labels on one OpenCV thread.

Renders a busy scene (the checkpoint's four 4-high stacks plus a Line 'em up level-3 layout) from the lab
camera. Prints the static-scene render time (board layer once; objects, tags and lighting whenever the cached
objects change), the per-frame time with the arm moving every frame, and with a block moving too (drawn per
frame, as while carried), median and 95th percentile; exits 1 when the arm-moving median is below 20 fps.

usage: python benchmarks/render.py [--frames N] [--distortion]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace

import cv2
import numpy as np

from armlab.hardware.sim.render import CameraModel, Renderer, lab_extrinsic
from armlab.hardware.sim.scenes import make_scene
from armlab.hardware.sim.world import World
from armlab.kinematics.transforms import invert

TARGET_FPS = 20.0
LAB_DISTORTION = np.array([0.1226, -0.1934, 0.0041, 0.0073, 0.0])
"""A checkerboard result from the lab's cameras (k1 k2 p1 p2 k3)."""


def busy_world() -> World:
    objects = make_scene("checkpoint", 4)
    others = make_scene("line_em_up", 3, seed=1)
    return World(objects + [replace(o, id=o.id + 100) for o in others])


def arm_path(n: int) -> list[np.ndarray]:
    """Joint angles (rad) sweeping the arm over the board, a new pose every frame."""
    t = np.linspace(0.0, 2.0 * math.pi, n)
    return [np.array([0.8 * math.sin(a), -0.3 + 0.3 * math.sin(2 * a), 0.3 + 0.2 * math.cos(a), 1.0, 0.5 * a])
            for a in t]


def stats(ms: list[float]) -> tuple[float, float]:
    return float(np.median(ms)), float(np.percentile(ms, 95))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--distortion", action="store_true", help="add the lab camera's lens distortion")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    model = CameraModel(distortion=LAB_DISTORTION if args.distortion else np.zeros(5),
                        T_world_camera=invert(lab_extrinsic()))
    world = busy_world()
    renderer = Renderer(model, seed=0)

    start = time.perf_counter()
    renderer.static_scene(world)
    first_ms = (time.perf_counter() - start) * 1e3
    static_ms = []
    for i in range(20):
        world.move(1, x=world.get(1).x + (1.0 if i % 2 else -1.0))
        renderer.static_scene(world)
        start = time.perf_counter()
        renderer.static_scene(world)
        static_ms.append((time.perf_counter() - start) * 1e3)

    frame_ms, carry_ms = [], []
    for q in arm_path(args.frames):
        start = time.perf_counter()
        renderer.render(world, q, 50.0)
        frame_ms.append((time.perf_counter() - start) * 1e3)
    for i, q in enumerate(arm_path(args.frames)):
        world.move(1, z=20.0 + i % 50)
        start = time.perf_counter()
        renderer.render(world, q, 50.0)
        carry_ms.append((time.perf_counter() - start) * 1e3)

    s_med, s_p95 = stats(static_ms)
    f_med, f_p95 = stats(frame_ms)
    c_med, c_p95 = stats(carry_ms)
    print(f"1280x720, {len(world.objects)} objects, cv2 threads 1, distortion {'on' if args.distortion else 'off'}")
    print(f"{'measure':<46} {'median':>9} {'p95':>9}")
    print(f"{'static scene, first (board layer + objects)':<46} {first_ms:>7.1f}ms {'':>9}")
    print(f"{'static scene re-render (objects, tags, light)':<46} {s_med:>7.1f}ms {s_p95:>7.1f}ms")
    print(f"{f'frame, arm moving ({len(frame_ms)} frames)':<46} {f_med:>7.1f}ms {f_p95:>7.1f}ms")
    print(f"{'  frame rate':<46} {1e3 / f_med:>6.1f}fps {1e3 / f_p95:>6.1f}fps")
    print(f"{f'frame, arm and a block moving ({len(carry_ms)} frames)':<46} {c_med:>7.1f}ms {c_p95:>7.1f}ms")
    fps = 1e3 / f_med
    if fps < TARGET_FPS:
        print(f"FAIL: {fps:.1f} fps is below the {TARGET_FPS:g} fps target", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

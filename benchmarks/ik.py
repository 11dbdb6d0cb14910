"""IK benchmark: the analytic IK against modern_robotics.IKinSpace called as Interbotix calls it.

Both solve the same 10,000 random reachable targets (tip poses of random joint configurations within the
limits with the tip, elbow and wrist above the board and the arm clear of its own base and shoulder).
IKinSpace gets Interbotix's M and Slist (metres, base_link frame), guesses all-zero, then waist −120° and
+120°, eomg = ev = 0.001, and a result counts when it converges and lies within the joint limits after
Interbotix's angle wrapping. Prints µs per solve, success rate and the speed ratio; exits 1 if the analytic IK
is not at least 100× faster with 100% success.

usage: python benchmarks/ik.py [--targets N] [--seed S]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import modern_robotics as mr
import numpy as np

from armlab.kinematics import RX200, fk_pox, joint_frames, solve_ik
from armlab.kinematics.collision import self_collision
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_UPPER
from armlab.kinematics.pose import approach_angles
from armlab.kinematics.transforms import invert

M_BASE_M = np.array([[1, 0, 0, 0.408575], [0, 1, 0, 0], [0, 0, 1, 0.30457], [0, 0, 0, 1]], dtype=float)
SLIST_BASE_M = np.array(
    [
        [0, 0, 1, 0, 0, 0],
        [0, 1, 0, -0.10457, 0, 0],
        [0, 1, 0, -0.30457, 0, 0.05],
        [0, 1, 0, -0.30457, 0, 0.25],
        [1, 0, 0, 0, 0.30457, 0],
    ],
    dtype=float,
).T
INTERBOTIX_GUESSES = [np.zeros(5), np.radians([-120, 0, 0, 0, 0]), np.radians([120, 0, 0, 0, 0])]
TARGET_SPEEDUP = 100.0


def reachable_targets(count: int, seed: int) -> list[np.ndarray]:
    """Joint configurations within the limits whose tip, elbow and wrist are above the board and which keep the
    arm clear of itself (``self_collision``): the poses the arm may take."""
    rng = np.random.default_rng(seed)
    configs = []
    while len(configs) < count:
        q = rng.uniform(JOINT_LOWER, JOINT_UPPER)
        frames = joint_frames(q)
        if min(frames[2][2, 3], frames[3][2, 3], frames[5][2, 3]) >= 0.0 and self_collision(q) is None:
            configs.append(q)
    return configs


def to_base_metres(T_world_tip: np.ndarray) -> np.ndarray:
    """The tip pose in Interbotix's terms: base_link frame, metres."""
    T = invert(RX200.T_world_base) @ T_world_tip
    T[:3, 3] *= 1e-3
    return T


def interbotix_wrap(theta: np.ndarray) -> np.ndarray | None:
    """Interbotix (humble) post-processing: wrap to [−π, π), shift by 2π into the limits, check them."""
    wrapped = (theta + math.pi) % (2 * math.pi) - math.pi
    for i, value in enumerate(wrapped):
        if round(value, 3) < round(JOINT_LOWER[i], 3):
            wrapped[i] = value + 2 * math.pi
        elif round(value, 3) > round(JOINT_UPPER[i], 3):
            wrapped[i] = value - 2 * math.pi
    truncated = np.trunc(wrapped * 1000) / 1000
    if np.all(truncated >= np.trunc(JOINT_LOWER * 1000) / 1000) and np.all(
        truncated <= np.trunc(JOINT_UPPER * 1000) / 1000
    ):
        return wrapped
    return None


def run_ikinspace(poses_base_m: list[np.ndarray]) -> tuple[float, int]:
    """Seconds spent and successes of IKinSpace over the base-frame target poses (metres)."""
    successes = 0
    start = time.perf_counter()
    for T in poses_base_m:
        for guess in INTERBOTIX_GUESSES:
            theta, converged = mr.IKinSpace(SLIST_BASE_M, M_BASE_M, T, guess, 0.001, 0.001)
            if converged and interbotix_wrap(theta) is not None:
                successes += 1
                break
    return time.perf_counter() - start, successes


def run_analytic(requests: list[tuple[np.ndarray, float, float]]) -> tuple[float, list]:
    """Seconds spent and results of the analytic IK over (position mm, pitch, roll) requests."""
    start = time.perf_counter()
    results = [solve_ik(p, pitch, roll) for p, pitch, roll in requests]
    return time.perf_counter() - start, results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)

    configs = reachable_targets(args.targets, args.seed)
    tips = [fk_pox(q) for q in configs]
    requests = [(T[:3, 3].copy(), *approach_angles(T)) for T in tips]
    poses_base_m = [to_base_metres(T) for T in tips]

    analytic_s, results = run_analytic(requests)
    analytic_ok = sum(
        1
        for (p, _, _), r in zip(requests, results, strict=True)
        if r.ok and any(np.abs(fk_pox(q)[:3, 3] - p).max() < 1e-6 for q in r.solutions)
    )
    ikin_s, ikin_ok = run_ikinspace(poses_base_m)

    n = len(requests)
    analytic_us = analytic_s / n * 1e6
    ikin_us = ikin_s / n * 1e6
    speedup = ikin_us / analytic_us
    print(f"IK benchmark: {n} random reachable targets (seed {args.seed})")
    print(f"{'solver':<34}{'µs per solve':>14}{'success':>10}")
    print(f"{'analytic (armlab.kinematics.ik)':<34}{analytic_us:>14.1f}{100 * analytic_ok / n:>9.2f}%")
    print(f"{'modern_robotics.IKinSpace':<34}{ikin_us:>14.1f}{100 * ikin_ok / n:>9.2f}%")
    print(f"speed ratio (IKinSpace / analytic): {speedup:.0f}×  (target ≥ {TARGET_SPEEDUP:.0f}×)")
    failed = []
    if speedup < TARGET_SPEEDUP:
        failed.append(f"speed ratio {speedup:.0f}× is below {TARGET_SPEEDUP:.0f}×")
    if analytic_ok != n:
        failed.append(f"analytic IK solved {analytic_ok} of {n} reachable targets")
    for reason in failed:
        print(f"TARGET MISSED: {reason}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Real against simulated stations: every statistic of ``resources/sim/station_looks.json`` (measured on the real
frames) beside the same statistic measured on N sampled simulated stations (``look_comparison``).

Prints, per statistic, the real frames' min … max, the sampled stations' min … max and whether every sampled
station lies within the real range widened by the statistic's tolerance; then each block colour's real box
against the sampled faces. Exits 1 when a statistic or a face lies outside.

usage: python benchmarks/station_look.py [--stations N]
"""

from __future__ import annotations

import argparse

import numpy as np

from armlab.board import DEFAULT_BOARD
from armlab.hardware.sim.look_comparison import (
    TOLERANCES,
    disagreements,
    face_colour_disagreements,
    measure_station,
    value,
)
from armlab.hardware.sim.station_look import load_looks
from armlab.vision.apriltags import TagDetector


def _span(values) -> str:
    """min … max of scalars, or per component of vectors, rounded for print."""
    array = np.asarray(values, float)
    low, high = array.min(axis=0), array.max(axis=0)
    if np.ndim(low) == 0:
        return f"{low:.4g} … {high:.4g}"
    return "[" + ", ".join(f"{a:.3g}…{b:.3g}" for a, b in zip(low, high, strict=True)) + "]"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stations", type=int, default=8, help="sampled stations, seeds 0 … N−1 (default 8)")
    args = parser.parse_args(argv)
    looks = load_looks()
    detector = TagDetector(DEFAULT_BOARD.tag_family)
    measured = [measure_station(seed, detector) for seed in range(args.stations)]
    print(f"{len(looks['frames'])} real frames against {args.stations} sampled stations")
    print(f"{'statistic':30s} {'real':40s} {'simulated':40s} ± tolerance  agrees")
    failed = 0
    for key, tolerance in TOLERANCES.items():
        real = looks["ranges"][key]
        seen = [value(m.row, key) for m in measured if value(m.row, key) is not None]
        bad = sum(bool(disagreements(m.row, looks["ranges"], [key])) for m in measured)
        failed += bad
        print(f"{key:30s} {_span([real['min'], real['max']]):40s} {_span(seen):40s} ± {tolerance:<9g}  "
              f"{'yes' if not bad else f'NO ({bad} stations)'}")
    print("block colour (locally balanced BGR): real box, sampled faces")
    for color, real in sorted(looks["block_colors"].items()):
        faces = [f.local_bgr for m in measured for f in m.blocks.faces if f.color == color]
        print(f"  {color:8s} {_span([real['min'], real['max']]):40s} {_span(faces)}")
    outside = [p for m in measured for p in face_colour_disagreements(m.blocks, looks["block_colors"])]
    for problem in outside:
        print(f"  outside: {problem}")
    failed += len(outside)
    print("all statistics agree" if not failed else f"{failed} disagreements")
    return 0 if not failed else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""Every competition event at every level over many seeds on the simulated workcell (realistic arm errors, and
each seed's camera a real station's look; ``--ideal-camera`` for the clean rendering).

Prints, per event and level: runs fully successful (full points inside the time limit, and inside the target
time where one is set), mean score out of the maximum, mean and worst time (simulated s), and for To the sky
the towers (mean, fewest, most blocks) beside the arm's top-placement limit (from the IK) and the class record,
and how many reach ``SKY_TARGET_BLOCKS``. Every run that is not fully successful is printed with its seed and
status. Exits non-zero when a run is not fully successful; for To the sky, when fewer than ``SKY_TARGET_SHARE``
of the towers reach ``SKY_TARGET_BLOCKS`` or one is lower than the plain tower (the top-placement limit).
``--jobs N`` runs N seeds at a time in separate processes; ``--busy N`` keeps N processes spinning on the CPU
beside the runs: simulated time makes the results the same, only slower to come.

    python benchmarks/events.py [--seeds 20] [--events pick_n_sort,line_em_up] [--levels 1,2] [--jobs 2]
                                [--busy 2] [--ideal-camera]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial

from armlab.cli.event import run_event
from armlab.tasks.events import EVENTS
from armlab.tasks.scoring import SKY_CLASS_RECORD, tower_from_points
from armlab.tasks.tower import tower_limit

TARGET_S = {("pick_n_sort", 3): 90.0}
"""Target times (simulated s) stricter than the event's time limit."""
SKY_TARGET_BLOCKS = 21
SKY_TARGET_SHARE = 0.9
"""To the sky's target: towers of at least this many blocks on at least this share of the seeds."""


def _full(result: dict) -> bool:
    """Full points, no failure, inside the time limit and the target time."""
    target = TARGET_S.get((result["event"], result["level"]), result["time_limit_s"])
    return (not result["failure"] and result["score"] >= result["max_score"]
            and result["time_s"] <= min(result["time_limit_s"], target))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0 … N−1 per level (default 20)")
    parser.add_argument("--events", default=",".join(EVENTS), help="comma-separated event names (default all)")
    parser.add_argument("--levels", default="1,2,3", help="comma-separated levels (default all)")
    parser.add_argument("--jobs", type=int, default=1, help="seeds run at a time, in processes (default 1)")
    parser.add_argument("--busy", type=int, default=0, help="CPU-bound processes to run beside (default 0)")
    parser.add_argument("--ideal-camera", action="store_true", help="the clean simulated camera")
    args = parser.parse_args(argv)
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.busy)]
    try:
        return _run(args)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


def _run(args) -> int:
    names = [n.strip() for n in args.events.split(",") if n.strip()]
    levels = {int(v) for v in args.levels.split(",")}
    print(f"To the sky: the arm's top-placement limit is a tower of {tower_limit()} large blocks (class record "
          f"{SKY_CLASS_RECORD})")
    print(f"{'event':14s} {'L':>2s} {'success':>8s} {'score':>14s} {'mean s':>7s} {'worst s':>8s} {'limit':>6s} "
          f"{'target':>6s}  notes")
    all_ok = True
    pool = ProcessPoolExecutor(args.jobs) if args.jobs > 1 else None
    try:
        for name in names:
            all_ok &= _event(name, levels, args, pool)
    finally:
        if pool is not None:
            pool.shutdown()
    return 0 if all_ok else 1


def _event(name: str, levels: set[int], args, pool) -> bool:
    """Run and print every chosen level of event ``name``; returns whether each met its target."""
    all_ok = True
    event = EVENTS[name]
    for level in event.levels:
        if level not in levels:
            continue
        began = time.perf_counter()
        run = partial(run_event, name, level, ideal_camera=args.ideal_camera)
        results = list(pool.map(run, range(args.seeds)) if pool else map(run, range(args.seeds)))
        for seed, result in enumerate(results):
            if not _full(result):
                print(f"    seed {seed}: {result['score']}/{result['max_score']} in {result['time_s']} s "
                      f"{result['failure'] or result['status']} {result['details']}", flush=True)
        ok = sum(_full(r) for r in results)
        times = [r["time_s"] for r in results]
        note = f"{time.perf_counter() - began:.0f} s wall"
        if name == "to_the_sky":
            towers = [tower_from_points(r["score"]) for r in results]
            high = sum(t >= SKY_TARGET_BLOCKS for t in towers)
            all_ok &= high >= SKY_TARGET_SHARE * len(towers) and min(towers) >= tower_limit()
            note += (f"; tower mean {statistics.mean(towers):.1f}, fewest {min(towers)}, most {max(towers)} blocks; "
                     f"{high}/{len(towers)} of {SKY_TARGET_BLOCKS} or more (target {SKY_TARGET_SHARE:.0%}, never "
                     f"below {tower_limit()}); top-placement limit {tower_limit()}, class record "
                     f"{SKY_CLASS_RECORD}")
        else:
            all_ok &= ok == len(results)
        print(f"{name:14s} {level:2d} {ok:4d}/{len(results):<3d} "
              f"{statistics.mean(r['score'] for r in results):7.1f}/{results[0]['max_score']:<6d} "
              f"{statistics.mean(times):7.1f} {max(times):8.1f} {event.time_limit_s:6.0f} "
              f"{TARGET_S.get((name, level), event.time_limit_s):6.0f}  {note}", flush=True)
    return all_ok


if __name__ == "__main__":
    sys.exit(main())

"""Servo bus benchmark: the RX200 driver against the virtual servo chain, in real time, while moving.

The chain runs in a child process (this script with ``--serve-chain``), so the driver's CPU share is measured
on its own. The driver starts up, then commands a move every ``--period`` s for ``--seconds`` s. Printed:
joint-state update rate (Hz), command-to-motion latency (ms from ``set_positions`` to the first joint state
showing a joint ≥ 1 count from where it was; moves use a rectangular profile, accel time 0, so the latency is
the bus path and not the profile's ramp), and CPU time / wall time of the driver process, the chain process
and both (% of one core) while moving; then the time ``estop()`` takes, in mid-move, to have torque off
confirmed by all seven servos. Exits 1 when the rate is below 100 Hz (to 0.1 Hz; 95 Hz with --faults) or the
driver uses ≥ 50 % of a core.

usage: python benchmarks/bus.py [--seconds S] [--period P] [--faults F --latency-ms L]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

from armlab.clock import WallClock
from armlab.hardware.arm import RX200Driver
from armlab.hardware.control_table import POSITION_RAD_PER_COUNT
from armlab.hardware.sim.servos import rx200_chain

TARGET_RATE_HZ = 100.0
FAULTY_SHARE = 0.95
"""With --faults, at least this share of the target rate must still be delivered."""
MAX_DRIVER_CPU = 0.50
POSES = (np.array([0.5, -1.2, 1.0, 0.4, 0.5]), np.array([-0.5, -1.5, 1.3, 0.7, -0.5]))
ESTOPS = 5
MOTION_WINDOW_S = 0.3
"""How long after a command the benchmark watches for the first moving state."""


def serve_chain(faults: float) -> None:
    """Child process: run the virtual chain in real time, print its port, serve until stdin closes.

    ``faults`` is the fraction of replies spoiled, half dropped and half corrupted, from after start-up.
    """
    with rx200_chain(WallClock()) as chain:
        print(chain.port_name, flush=True)
        sys.stdin.readline()
        chain.set_reply_faults(drop=faults / 2, corrupt=faults / 2, seed=1)
        sys.stdin.read()


def process_cpu_seconds(pid: int) -> float:
    """User + system CPU time (s) of a process, from /proc."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def first_motion_latency(arm: RX200Driver, clock: WallClock, goal: np.ndarray, moving_time: float) -> float | None:
    """Seconds from the command to the first state with a joint ≥ 1 count away from the state before it."""
    before = arm.next_state()
    started = clock.now()
    arm.set_positions(goal, moving_time, 0.0)
    while clock.now() - started < MOTION_WINDOW_S:
        state = arm.state
        if state.seq > before.seq and np.max(np.abs(state.positions - before.positions)) >= POSITION_RAD_PER_COUNT:
            return state.timestamp - started
        clock.sleep(0.0005)
    return None


def estop_time(arm: RX200Driver, clock: WallClock, goal: np.ndarray) -> float:
    """Wall seconds from ``estop()`` until every servo has confirmed torque off (the driver's state thread gets
    the confirmations after the broadcast), in the middle of a move."""
    arm.set_positions(goal, 1.0, 0.2)
    clock.sleep(0.4)
    started = time.perf_counter()
    arm.estop()
    while arm.estop_progress.pending:
        time.sleep(0.0005)
    elapsed = time.perf_counter() - started
    arm.torque_on()
    return elapsed


def run(seconds: float, period: float, faults: float, latency_ms: float | None) -> int:
    child = subprocess.Popen(
        [sys.executable, os.path.abspath(__file__), "--serve-chain", "--faults", str(faults)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        port = child.stdout.readline().strip()
        clock = WallClock()
        with RX200Driver(port, clock, latency_ms=latency_ms) as arm:
            child.stdin.write("start faults\n")
            child.stdin.flush()
            first = arm.next_state()
            wall0, cpu0, chain0 = time.perf_counter(), time.process_time(), process_cpu_seconds(child.pid)
            latencies, misses = [], 0
            moves = 0
            while time.perf_counter() - wall0 < seconds:
                latency = first_motion_latency(arm, clock, POSES[moves % 2], period * 0.9)
                moves += 1
                if latency is None:
                    misses += 1
                else:
                    latencies.append(latency)
                clock.sleep(wall0 + moves * period - time.perf_counter())
            wall = time.perf_counter() - wall0
            driver_cpu = (time.process_time() - cpu0) / wall
            chain_cpu = (process_cpu_seconds(child.pid) - chain0) / wall
            last = arm.state
            stats = arm.stats()
            estops = [estop_time(arm, clock, POSES[i % 2]) for i in range(ESTOPS)]
    finally:
        child.stdin.close()
        child.wait(timeout=10)

    rate = (last.seq - first.seq) / (last.timestamp - first.timestamp)
    target_rate = TARGET_RATE_HZ * (FAULTY_SHARE if faults else 1.0)
    lat_ms = np.array(latencies) * 1000.0
    rows = [
        ("joint-state update rate", f"{rate:.1f} Hz", f"≥ {target_rate:.0f} Hz"),
        ("failed state reads", f"{stats.failures} of {stats.cycles}", ""),
        ("command-to-motion latency, median", f"{np.median(lat_ms):.1f} ms", f"{moves} moves, {misses} missed"),
        ("command-to-motion latency, max", f"{lat_ms.max():.1f} ms", ""),
        ("e-stop to torque off on all 7, max", f"{1000 * max(estops):.1f} ms", f"{ESTOPS} e-stops mid-move"),
        ("CPU, driver process", f"{100 * driver_cpu:.1f} % of a core", f"< {100 * MAX_DRIVER_CPU:.0f} %"),
        ("CPU, virtual chain process", f"{100 * chain_cpu:.1f} % of a core", ""),
        ("CPU, both", f"{100 * (driver_cpu + chain_cpu):.1f} % of a core", ""),
    ]
    width = max(len(r[0]) for r in rows)
    print(
        f"RX200 driver on the virtual chain, {wall:.1f} s real time, a move every {period:g} s, "
        f"{100 * faults:g} % of replies dropped or corrupted, "
        f"reply timeouts sized for a {arm.bus.timeout_latency_ms:g} ms adapter latency"
    )
    for name, value, target in rows:
        print(f"  {name:<{width}}  {value:>22}  {target}")
    failed = []
    if round(rate, 1) < target_rate:
        failed.append(f"rate {rate:.1f} Hz below {target_rate:.0f} Hz")
    if driver_cpu >= MAX_DRIVER_CPU:
        failed.append(f"driver CPU {100 * driver_cpu:.1f} % ≥ {100 * MAX_DRIVER_CPU:.0f} % of a core")
    if failed:
        print("FAILED: " + "; ".join(failed), file=sys.stderr)
        return 1
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="how long to command moves (s)")
    parser.add_argument("--period", type=float, default=1.0, help="time between moves (s)")
    parser.add_argument("--faults", type=float, default=0.0, help="fraction of replies dropped or corrupted")
    parser.add_argument("--latency-ms", type=float, help="adapter latency for reply timeouts (default: sysfs/16)")
    parser.add_argument("--serve-chain", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve_chain:
        serve_chain(args.faults)
        return 0
    return run(args.seconds, args.period, args.faults, args.latency_ms)


if __name__ == "__main__":
    sys.exit(main())

"""The ``armlab`` command line: the station itself and the offline tools.

Offline commands print one JSON document on stdout, or exit non-zero with a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from armlab import __version__
from armlab.errors import ArmLabError
from armlab.kinematics import HOME, SLEEP, fk_pox, pose_from_T
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.ik import solve_ik


def _pose_record(q) -> dict:
    x, y, z, phi, theta, psi = pose_from_T(fk_pox(q))
    return {
        "joints_deg": [round(math.degrees(a), 3) for a in q],
        "x_mm": round(x, 3),
        "y_mm": round(y, 3),
        "z_mm": round(z, 3),
        "zyz_deg": [round(math.degrees(a), 3) for a in (phi, theta, psi)],
    }


def _run_station(args: argparse.Namespace) -> int:
    """Until the window exists, the station reports the arm's reference poses."""
    print(f"ArmLab Station {__version__}: the station window is not part of this version yet.")
    print("Gripper tip (world frame, mm; ZYZ Euler angles, deg):")
    for name, q in (("home", HOME), ("sleep", SLEEP)):
        pose = _pose_record(q)
        print(
            f"  {name:5s}  x {pose['x_mm']:+9.3f}  y {pose['y_mm']:+9.3f}  z {pose['z_mm']:+9.3f}"
            f"   φ θ ψ {pose['zyz_deg'][0]:+8.3f} {pose['zyz_deg'][1]:+8.3f} {pose['zyz_deg'][2]:+8.3f}"
        )
    return 0


def _run_fk(args: argparse.Namespace) -> int:
    q = np.radians(args.joints_deg)
    json.dump(_pose_record(q), sys.stdout)
    print()
    return 0


def _run_ik(args: argparse.Namespace) -> int:
    target = (args.x, args.y, args.z)
    if args.pitch is None:
        plan = plan_grasp(*target, yaw=math.radians(args.yaw))
        if not plan.ok:
            raise ArmLabError(plan.reason)
        solutions, pitch, roll = [plan.q], plan.pitch, plan.roll
    else:
        pitch, roll = math.radians(args.pitch), math.radians(args.roll)
        result = solve_ik(target, pitch, roll)
        if not result.ok:
            raise ArmLabError(result.reason)
        solutions = list(result.solutions)
    record = {
        "pitch_deg": round(math.degrees(pitch), 3),
        "roll_deg": round(math.degrees(roll), 3),
        "solutions_deg": [[round(math.degrees(a), 4) for a in q] for q in solutions],
    }
    json.dump(record, sys.stdout)
    print()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="armlab", description="ArmLab Station for the Interbotix RX200.")
    parser.add_argument("--version", action="version", version=f"armlab {__version__}")
    parser.set_defaults(handler=_run_station)
    sub = parser.add_subparsers(title="commands")

    fk = sub.add_parser("fk", help="gripper tip pose for five joint angles (deg)")
    fk.add_argument("joints_deg", type=float, nargs=5, metavar="ANGLE")
    fk.set_defaults(handler=_run_fk)

    ik = sub.add_parser("ik", help="joint angles for a tip position (mm)")
    ik.add_argument("x", type=float)
    ik.add_argument("y", type=float)
    ik.add_argument("z", type=float)
    ik.add_argument("--pitch", type=float, help="approach pitch below horizontal (deg); omitted: grasp helper")
    ik.add_argument("--roll", type=float, default=0.0, help="wrist roll (deg), with --pitch")
    ik.add_argument("--yaw", type=float, default=0.0, help="block yaw for the grasp helper (deg)")
    ik.set_defaults(handler=_run_ik)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ArmLabError as error:
        print(f"armlab: {error}", file=sys.stderr)
        return 1

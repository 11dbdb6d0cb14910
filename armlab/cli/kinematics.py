"""``armlab fk WAIST SHOULDER ELBOW WRIST_ANGLE WRIST_ROTATE`` and ``armlab ik X Y Z [--pitch P [--roll R] |
--yaw Y]``: the gripper tip's pose for five joint angles, and joint angles for a tip position.

Angles are in degrees and positions in mm in the world frame (origin on the board at the waist axis, +x right,
+y forward, +z up). Every number given is checked before use: finite and in its range (joint angles within the
joint limits, tip coordinates within ``MAX_TARGET_MM``, approach angles within a turn either way). ``--roll`` is
the wrist roll of a given ``--pitch``; without ``--pitch`` the grasp helper picks the pitch and turns the wrist to
the block's ``--yaw``, so ``--roll`` without ``--pitch``, or ``--yaw`` with it, is refused. No solution is printed
before FK has put its tip on the target.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from armlab.errors import ArmLabError
from armlab.json_output import print_json
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_NAMES, JOINT_UPPER
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.ik import check_solution, solve_ik
from armlab.kinematics.pose import pose_from_T

MAX_TARGET_MM = 2000.0
"""Largest tip coordinate (mm) taken: the RX200 reaches about 560 mm from its waist axis."""
MAX_TURN_DEG = 360.0
"""Largest approach pitch, wrist roll or block yaw (degrees, either way) taken."""
JOINT_LIMITS_DEG = {
    name: (round(math.degrees(low), 1), round(math.degrees(high), 1))
    for name, low, high in zip(JOINT_NAMES, JOINT_LOWER, JOINT_UPPER, strict=True)
}
"""Each joint's limits in degrees as the command line shows and takes them (to 0.1°)."""


def _finite(text: str, unit: str) -> float:
    """``text`` as a finite number (of ``unit``, named in the error)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of {unit}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number of {unit}")
    return value


def joint_angle(joint: str):
    """An argparse type: the angle of ``joint`` in degrees, within its limits."""
    low, high = JOINT_LIMITS_DEG[joint]

    def parse(text: str) -> float:
        value = _finite(text, "degrees")
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value:g}° is outside the {joint} limits, {low:g}° … {high:g}°")
        return value

    return parse


def tip_coordinate(text: str) -> float:
    """An argparse type: a tip coordinate in mm, within ±``MAX_TARGET_MM``."""
    value = _finite(text, "mm")
    if abs(value) > MAX_TARGET_MM:
        raise argparse.ArgumentTypeError(f"{value:g} mm is far beyond the arm's reach; give a tip coordinate "
                                         f"within ±{MAX_TARGET_MM:g} mm")
    return value


def turn_angle(text: str) -> float:
    """An argparse type: an angle in degrees, within ±``MAX_TURN_DEG``."""
    value = _finite(text, "degrees")
    if abs(value) > MAX_TURN_DEG:
        raise argparse.ArgumentTypeError(f"{value:g}° is more than a turn; give an angle within "
                                         f"±{MAX_TURN_DEG:g}°")
    return value


def pose_record(q) -> dict:
    """Joint angles ``q`` (rad) and their tip pose, as ``armlab fk`` prints them (degrees, mm)."""
    x, y, z, phi, theta, psi = pose_from_T(fk_pox(q))
    return {
        "joints_deg": [round(math.degrees(a), 3) for a in q],
        "x_mm": round(x, 3),
        "y_mm": round(y, 3),
        "z_mm": round(z, 3),
        "zyz_deg": [round(math.degrees(a), 3) for a in (phi, theta, psi)],
    }


def run_fk(args: argparse.Namespace) -> int:
    """Handler of ``armlab fk``."""
    return print_json(pose_record(np.radians([getattr(args, name) for name in JOINT_NAMES])))


def run_ik(args: argparse.Namespace) -> int:
    """Handler of ``armlab ik``; ArmLabError (out of reach, a refused option) propagates to the one-line message."""
    target = (args.x, args.y, args.z)
    if args.pitch is None:
        if args.roll is not None:
            raise ArmLabError("ik: --roll is the wrist roll of a given --pitch; give --pitch too (without it the "
                              "grasp helper turns the wrist to the block's --yaw)")
        plan = plan_grasp(*target, yaw=math.radians(args.yaw or 0.0))
        if not plan.ok:
            raise ArmLabError(plan.reason)
        solutions, pitch, roll = [plan.q], plan.pitch, plan.roll
    else:
        if args.yaw is not None:
            raise ArmLabError("ik: --yaw is the block's yaw for the grasp helper, which --pitch replaces; give the "
                              "wrist's --roll instead")
        pitch, roll = math.radians(args.pitch), math.radians(args.roll or 0.0)
        result = solve_ik(target, pitch, roll)
        if not result.ok:
            raise ArmLabError(result.reason)
        solutions = list(result.solutions)
    for q in solutions:
        check_solution(q, target)
    return print_json({
        "pitch_deg": round(math.degrees(pitch), 3),
        "roll_deg": round(math.degrees(roll), 3),
        "solutions_deg": [[round(math.degrees(a), 4) for a in q] for q in solutions],
    })


def add_fk_parser(sub) -> None:
    """Add ``armlab fk`` to the command line's subparsers ``sub``."""
    fk = sub.add_parser("fk", help="gripper tip pose (x, y, z mm; ZYZ degrees) for WAIST SHOULDER ELBOW "
                        "WRIST_ANGLE WRIST_ROTATE in degrees",
                        description="The gripper tip's pose for five joint angles given in degrees, in the order "
                        "WAIST SHOULDER ELBOW WRIST_ANGLE WRIST_ROTATE: x, y, z in mm in the world frame (origin on "
                        "the board at the waist axis, +x right, +y forward, +z up) and ZYZ Euler angles φ, θ, ψ in "
                        "degrees.",
                        epilog="Prints JSON: joints_deg, x_mm, y_mm, z_mm, zyz_deg [φ, θ, ψ]. Example: armlab fk 0 "
                        "0 0 0 0 (home) gives x 0, y 408.6, z 304.6 mm.")
    for name in JOINT_NAMES:
        low, high = JOINT_LIMITS_DEG[name]
        fk.add_argument(name, type=joint_angle(name), metavar=name.upper(),
                        help=f"{name}, degrees ({low:g} … {high:g})")
    fk.set_defaults(handler=run_fk)


def add_ik_parser(sub) -> None:
    """Add ``armlab ik`` to the command line's subparsers ``sub``."""
    ik = sub.add_parser("ik", help="joint angles (degrees) for a tip position X Y Z (mm, world frame)",
                        description="Joint angles in degrees (waist, shoulder, elbow, wrist_angle, wrist_rotate) "
                        "that put the gripper tip at X Y Z, mm in the world frame (origin on the board at the "
                        "waist axis, +x right, +y forward, +z up). Without --pitch the grasp helper picks straight "
                        "down, or the least tilt that reaches, with the fingers across a block turned --yaw; with "
                        "--pitch (and --roll) every solution is listed, nearest to home first.",
                        epilog="Prints JSON: pitch_deg, roll_deg, solutions_deg (each WAIST SHOULDER ELBOW "
                        "WRIST_ANGLE WRIST_ROTATE in degrees). Examples: armlab ik 300 325 10 (the grasp helper picks "
                        "the pitch); armlab ik 0 300 100 --pitch 90 (straight down).")
    for axis, direction in (("x", "+x right"), ("y", "+y forward"), ("z", "+z up")):
        ik.add_argument(axis, type=tip_coordinate, metavar=axis.upper(),
                        help=f"tip {axis}, mm in the world frame ({direction})")
    ik.add_argument("--pitch", type=turn_angle, metavar="DEG",
                    help="approach pitch, degrees below horizontal (90 = straight down); omitted: the grasp helper")
    ik.add_argument("--roll", type=turn_angle, metavar="DEG",
                    help="wrist roll about the gripper axis, degrees (0 = fingers horizontal); only with "
                    "--pitch (default 0)")
    ik.add_argument("--yaw", type=turn_angle, metavar="DEG",
                    help="the block's yaw, degrees, for the grasp helper's fingers; only without --pitch (default 0)")
    ik.set_defaults(handler=run_ik)

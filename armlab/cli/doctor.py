"""``armlab doctor [--port PORT]``: the hardware checks (the U2D2, the servos, the RealSense), each problem with
its fix; exit status 1 when one fails."""

from __future__ import annotations

import argparse


def run_doctor(args: argparse.Namespace) -> int:
    """Handler of ``armlab doctor``: prints every check."""
    from armlab.hardware.doctor import render, run_arm_checks
    from armlab.hardware.realsense import run_camera_checks

    checks = run_arm_checks(args.port) + run_camera_checks()
    print(render(checks))
    return 0 if all(c.ok for c in checks) else 1


def add_doctor_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``doctor`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("doctor", help="check the U2D2, the servos and the RealSense, with fixes")
    parser.add_argument("--port", help="serial port to check (default: find the U2D2)")
    parser.set_defaults(handler=run_doctor)
    return parser

"""``armlab label FRAME_DIR [--calibration FILE]``: the labelling tool's command (Qt is imported only when it
runs, so that building the command line stays light)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from armlab.cli.output_paths import output_folder
from armlab.errors import ArmLabError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("frame_dir", help="frame folder (color.png, depth.png, camera.json, joints.json)")
    parser.add_argument("--calibration", help="calibration record (default: calibrate from the frame's tags)")


def run_label(args: argparse.Namespace) -> int:
    """Handler of ``armlab label``: the tool's window (it needs a display), once it is sure the frame folder can
    take the labels' truth.json (a missing or bad frame folder the tool itself reports)."""
    from armlab.gui.startup import display_problem

    if Path(args.frame_dir).is_dir():
        output_folder(args.frame_dir, "FRAME_DIR")
    problem = display_problem(os.environ, sys.platform)
    if problem:
        raise ArmLabError(problem.replace("the station window", "the labelling tool"))
    from armlab.gui.label_tool import run_label as open_tool

    return open_tool(args)


def add_label_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``label`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("label", help="label the pieces of a frame folder by hand (writes truth.json)")
    add_arguments(parser)
    parser.set_defaults(handler=run_label)
    return parser

"""``armlab calibrate FRAME_DIR [--method pnp|rigid] [--board NAME_OR_FILE] [--save FILE] [--report DIR]``: the
camera calibration of a saved frame folder from its AprilTags.

Prints the calibration record (world mm, ``T_camera_world``); ``--save`` also writes it, and ``--report`` writes
the handout's answers, the grid overlay and the error heat map, calibrating with both methods for comparison.
"""

from __future__ import annotations

import argparse
import sys

from armlab.cli.output_paths import output_file, output_folder
from armlab.errors import ArmLabError
from armlab.json_output import print_json


def run_calibrate(args: argparse.Namespace) -> int:
    """Handler of ``armlab calibrate``; ArmLabError propagates to the caller's one-line message."""
    from armlab.board import DEFAULT_BOARD, load_board
    from armlab.hardware.frame_folder import load_frame
    from armlab.vision.apriltags import TagDetector
    from armlab.vision.calibration import calibrate, calibration_to_dict, save_calibration

    if args.save:
        output_file(args.save, (".json",), "--save")
    if args.report:
        output_folder(args.report, "--report")
    frame = load_frame(args.frame_dir)
    board = load_board(args.board) if args.board else DEFAULT_BOARD
    detector = TagDetector(board.tag_family)
    cal = calibrate(frame, board, method=args.method, detector=detector)
    if args.save:
        save_calibration(args.save, cal)
    if args.report:
        from armlab.vision.calibration_report import write_report

        others = {}
        for method in ("pnp", "rigid"):
            try:
                others[method] = cal if method == args.method else calibrate(frame, board, method, detector)
            except ArmLabError as error:
                print(f"armlab: {method} calibration for the report failed: {error}", file=sys.stderr)
        write_report(args.report, frame, cal, board, others)
    return print_json(calibration_to_dict(cal))


def add_calibrate_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``calibrate`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("calibrate", help="camera calibration from a saved frame folder (prints the "
                                   "record)")
    parser.add_argument("frame_dir", metavar="FRAME_DIR", help="the frame folder that holds color.png, depth.png "
                        "and camera.json (the folder, not a file in it)")
    parser.add_argument("--method", choices=("pnp", "rigid"), default="pnp")
    parser.add_argument("--board", metavar="NAME_OR_FILE", help="board layout: a name in resources/boards or a "
                        "layout JSON file (default rob550, the lab's)")
    parser.add_argument("--save", metavar="FILE", help="also write the calibration record to this .json file")
    parser.add_argument("--report", metavar="DIR", help="write report.json, grid.png and error_map.png into DIR")
    parser.set_defaults(handler=run_calibrate)
    return parser

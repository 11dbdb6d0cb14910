"""The ``armlab`` command line: the station itself and the offline tools.

Offline commands print one JSON document on stdout, or exit non-zero with a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import sys

from armlab import __version__
from armlab.cli.arguments import ArmLabArgumentParser, positive_number
from armlab.cli.kinematics import add_fk_parser, add_ik_parser
from armlab.cli.output_paths import output_file, output_folder
from armlab.errors import ArmLabError
from armlab.json_output import print_json as _print_json

MIN_PATTERN_CORNERS = 2
"""Fewest inner corners along each side of a checkerboard OpenCV finds."""


def _run_station(args: argparse.Namespace) -> int:
    """Open the station window (hardware when found, else the simulated workcell)."""
    if args.camera and args.sim:
        raise ArmLabError("--camera chooses the RealSense for the real arm; leave out --sim to use it")
    from armlab.gui.startup import run

    return run(args)


def _add_station_arguments(parser: argparse.ArgumentParser) -> None:
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--sim", action="store_true", help="run on the simulated workcell even if hardware is present")
    mode.add_argument("--port", help="the arm's serial port (e.g. /dev/ttyDXL); default: find the U2D2")
    parser.add_argument("--camera", metavar="SERIAL_OR_RECORDING",
                        help="RealSense serial number or a .db3 recording (default: the first RealSense)")
    parser.add_argument("--scene", default="pick_n_sort:1", metavar="NAME[:LEVEL]",
                        help="simulated scene, e.g. line_em_up:2 (default pick_n_sort:1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated scene and station (default 0)")
    parser.add_argument("--ideal-camera", action="store_true", help="simulated camera: clean rendering instead "
                        "of a real station's look (board, light, block colours, depth artefacts)")
    parser.add_argument("--data-dir", metavar="DIR", help="where calibration, frames and recordings go "
                                                          "(default: the per-user data folder)")
    parser.add_argument("--board", metavar="NAME_OR_FILE", help="board layout: a name in resources/boards or a "
                        "layout JSON file; remembered for the next start (default: the remembered one, else rob550)")


def _run_install_launcher(args: argparse.Namespace) -> int:
    from armlab.gui.launcher import install_launcher

    for option, folder in (("--applications-dir", args.applications_dir), ("--desktop-dir", args.desktop_dir)):
        if folder:
            output_folder(folder, option)
    for path in install_launcher(args.applications_dir, args.desktop_dir):
        print(f"wrote {path}")
    return 0


def _add_launcher_command(sub) -> None:
    launcher = sub.add_parser("install-launcher", help="add ArmLab Station to the applications menu and desktop")
    launcher.add_argument("--applications-dir", metavar="DIR",
                          help="default: ~/.local/share/applications")
    launcher.add_argument("--desktop-dir", metavar="DIR", help="default: the desktop folder (XDG)")
    launcher.set_defaults(handler=_run_install_launcher)


def _run_doctor(args: argparse.Namespace) -> int:
    from armlab.hardware.doctor import render, run_arm_checks
    from armlab.hardware.realsense import run_camera_checks

    checks = run_arm_checks(args.port) + run_camera_checks()
    print(render(checks))
    return 0 if all(c.ok for c in checks) else 1


def _add_doctor_command(sub) -> None:
    doctor = sub.add_parser("doctor", help="check the U2D2, the servos and the RealSense, with fixes")
    doctor.add_argument("--port", help="serial port to check (default: find the U2D2)")
    doctor.set_defaults(handler=_run_doctor)


def _run_calibrate(args: argparse.Namespace) -> int:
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
    return _print_json(calibration_to_dict(cal))


def _run_calibrate_intrinsics(args: argparse.Namespace) -> int:
    from armlab.vision.intrinsics import calibrate_intrinsics, read_images

    try:
        cols, rows = (int(v) for v in args.pattern.lower().split("x"))
    except ValueError:
        cols = rows = 0
    if min(cols, rows) < MIN_PATTERN_CORNERS:
        raise ArmLabError(f"--pattern {args.pattern!r}: give the inner corners as COLUMNSxROWS, each at least "
                          f"{MIN_PATTERN_CORNERS}, e.g. 9x6")
    result = calibrate_intrinsics(read_images(args.images), (cols, rows), args.square)
    document = {
        "K": result.K.tolist(),
        "distortion": result.distortion.tolist(),
        "rms_px": result.rms_px,
        "image_size": list(result.image_size),
        "images_used": list(result.views_used),
        "images_rejected": list(result.views_rejected),
    }
    if args.factory:
        from armlab.hardware.frame_folder import load_frame

        factory = load_frame(args.factory)
        document["factory"] = {"K": factory.K.tolist(), "distortion": factory.distortion.tolist()}
        document["difference"] = {
            "fx": result.K[0, 0] - factory.K[0, 0], "fy": result.K[1, 1] - factory.K[1, 1],
            "cx": result.K[0, 2] - factory.K[0, 2], "cy": result.K[1, 2] - factory.K[1, 2],
        }
    return _print_json(document)


def build_parser() -> argparse.ArgumentParser:
    parser = ArmLabArgumentParser(prog="armlab", description="ArmLab Station for the Interbotix RX200.")
    parser.add_argument("--version", action="version", version=f"armlab {__version__}")
    parser.set_defaults(handler=_run_station)
    _add_station_arguments(parser)
    sub = parser.add_subparsers(title="commands", metavar="COMMAND")
    _add_launcher_command(sub)
    _add_doctor_command(sub)

    add_fk_parser(sub)
    add_ik_parser(sub)

    cal = sub.add_parser("calibrate", help="camera calibration from a saved frame folder (prints the record)")
    cal.add_argument("frame_dir", help="frame folder (color.png, depth.png, camera.json)")
    cal.add_argument("--method", choices=("pnp", "rigid"), default="pnp")
    cal.add_argument("--board", metavar="NAME_OR_FILE",
                     help="board layout: a name in resources/boards or a layout JSON file (default rob550, the lab's)")
    cal.add_argument("--save", metavar="FILE", help="also write the calibration record to this .json file")
    cal.add_argument("--report", metavar="DIR", help="write report.json, grid.png and error_map.png into DIR")
    cal.set_defaults(handler=_run_calibrate)

    intr = sub.add_parser("calibrate-intrinsics", help="camera intrinsics from checkerboard images")
    intr.add_argument("images", nargs="+", metavar="IMAGE")
    intr.add_argument("--pattern", default="9x6", help="inner corners, COLUMNSxROWS (default 9x6)")
    intr.add_argument("--square", type=positive_number, default=25.0, help="square size in mm (default 25)")
    intr.add_argument("--factory", metavar="FRAME_DIR", help="a frame folder whose camera.json holds the factory K")
    intr.set_defaults(handler=_run_calibrate_intrinsics)
    from armlab.cli.detect import add_detect_parser
    add_detect_parser(sub)
    from armlab.cli.score import add_score_parser
    add_score_parser(sub)
    from armlab.cli.learn import add_learn_parser
    add_learn_parser(sub)
    from armlab.cli.sim_frame import add_sim_frame_parser
    add_sim_frame_parser(sub)
    from armlab.cli.label import add_label_parser
    add_label_parser(sub)
    from armlab.cli.event import add_event_parser
    add_event_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ArmLabError as error:
        print(f"armlab: {' '.join(str(error).split())}", file=sys.stderr)
        return 1

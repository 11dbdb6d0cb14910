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
from armlab.kinematics import fk_pox, pose_from_T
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


def _run_fk(args: argparse.Namespace) -> int:
    return _print_json(_pose_record(np.radians(args.joints_deg)))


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
    return _print_json({
        "pitch_deg": round(math.degrees(pitch), 3),
        "roll_deg": round(math.degrees(roll), 3),
        "solutions_deg": [[round(math.degrees(a), 4) for a in q] for q in solutions],
    })


def _print_json(document) -> int:
    json.dump(document, sys.stdout, indent=2)
    print()
    return 0


def _run_calibrate(args: argparse.Namespace) -> int:
    from armlab.board import DEFAULT_BOARD, load_board
    from armlab.hardware.frame_folder import load_frame
    from armlab.vision.apriltags import TagDetector
    from armlab.vision.calibration import calibrate, calibration_to_dict, save_calibration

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
        raise ArmLabError(f"--pattern {args.pattern!r}: give the inner corners as COLUMNSxROWS, e.g. 9x6") from None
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
    parser = argparse.ArgumentParser(prog="armlab", description="ArmLab Station for the Interbotix RX200.")
    parser.add_argument("--version", action="version", version=f"armlab {__version__}")
    parser.set_defaults(handler=_run_station)
    _add_station_arguments(parser)
    sub = parser.add_subparsers(title="commands")
    _add_launcher_command(sub)
    _add_doctor_command(sub)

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

    cal = sub.add_parser("calibrate", help="camera calibration from a saved frame folder (prints the record)")
    cal.add_argument("frame_dir", help="frame folder (color.png, depth.png, camera.json)")
    cal.add_argument("--method", choices=("pnp", "rigid"), default="pnp")
    cal.add_argument("--board", metavar="NAME_OR_FILE",
                     help="board layout: a name in resources/boards or a layout JSON file (default rob550, the lab's)")
    cal.add_argument("--save", help="also write the calibration record to this file")
    cal.add_argument("--report", metavar="DIR", help="write report.json, grid.png and error_map.png into DIR")
    cal.set_defaults(handler=_run_calibrate)

    intr = sub.add_parser("calibrate-intrinsics", help="camera intrinsics from checkerboard images")
    intr.add_argument("images", nargs="+", metavar="IMAGE")
    intr.add_argument("--pattern", default="9x6", help="inner corners, COLUMNSxROWS (default 9x6)")
    intr.add_argument("--square", type=float, default=25.0, help="square size in mm (default 25)")
    intr.add_argument("--factory", metavar="FRAME_DIR", help="a frame folder whose camera.json holds the factory K")
    intr.set_defaults(handler=_run_calibrate_intrinsics)
    from armlab.vision.detect_command import add_detect_parser
    add_detect_parser(sub)
    from armlab.vision.score_command import add_score_parser
    add_score_parser(sub)
    from armlab.vision.learn_command import add_learn_parser
    add_learn_parser(sub)
    from armlab.hardware.sim.sim_frame_command import add_sim_frame_parser
    add_sim_frame_parser(sub)
    from armlab.gui.label_command import add_label_parser
    add_label_parser(sub)
    from armlab.tasks.event_command import add_event_parser
    add_event_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ArmLabError as error:
        print(f"armlab: {error}", file=sys.stderr)
        return 1

"""``armlab [--sim | --port PORT] [--camera SERIAL_OR_RECORDING] [--scene NAME[:LEVEL]] [--seed S]
[--ideal-camera] [--data-dir DIR] [--board NAME_OR_FILE] [--event NAME:LEVEL] [--screenshot FILE [--size WxH]
[--view NAME]]``: the station window, on the hardware when it is found, else on the simulated workcell
(``station.start_plan``), with an event ready in its event panel; with ``--screenshot`` (simulation only) the
window opens offscreen, is driven to the point to picture, saved and closed. Qt is imported only when it runs."""

from __future__ import annotations

import argparse
import os
import re

from armlab.errors import ArmLabError

DEFAULT_SCENE = "pick_n_sort:1"
SCREENSHOT_SIZE = (1280, 800)
"""The size (px) of a screenshot by default: the smallest screen the window is made for."""
SCREENSHOT_VIEW = "Blocks"


def window_size(text: str) -> tuple[int, int]:
    """An argparse ``type``: "WxH" → (W, H) pixels, each at least 1."""
    match = re.fullmatch(r"(\d+)[x×](\d+)", text.strip().lower())
    if not match or min(int(match[1]), int(match[2])) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a window size such as 1280x800")
    return int(match[1]), int(match[2])


def run_station(args: argparse.Namespace) -> int:
    """Open the station window (hardware when found, else the simulated workcell)."""
    if args.camera and args.sim:
        raise ArmLabError("--camera chooses the RealSense for the real arm; leave out --sim to use it")
    _check_screenshot_options(args)
    if args.event:
        from armlab.cli.event import check_event
        from armlab.station.start_plan import parse_scene

        check_event(*parse_scene(args.event))
    args.scene = args.scene or args.event or DEFAULT_SCENE
    if args.screenshot:
        os.environ["QT_QPA_PLATFORM"] = "offscreen"  # before Qt loads: no display needed, nothing shown
    from armlab.gui.startup import run

    return run(args)


def _check_screenshot_options(args: argparse.Namespace) -> None:
    """Refuse screenshot options that cannot apply; fill in the defaults of those that do."""
    if not args.screenshot:
        if args.size or args.view:
            raise ArmLabError("--size and --view are options of --screenshot")
        return
    if not args.sim:
        raise ArmLabError("--screenshot drives the arm by itself, so it runs on the simulated workcell only: add --sim")
    from armlab.gui.views import VIEWS

    views = {view.lower(): view for view in VIEWS}
    view = (args.view or SCREENSHOT_VIEW).lower()
    if view not in views:
        raise ArmLabError(f"--view {args.view!r}: choose one of {', '.join(VIEWS)}")
    args.view, args.size = views[view], args.size or SCREENSHOT_SIZE


def add_station_arguments(parser: argparse.ArgumentParser) -> None:
    """Make the station window what ``parser`` (the top-level one) runs without a command, with its options."""
    parser.set_defaults(handler=run_station, pace=1.0)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--sim", action="store_true", help="run on the simulated workcell even if hardware is present")
    mode.add_argument("--port", help="the arm's serial port (e.g. /dev/ttyDXL); default: find the U2D2")
    parser.add_argument("--camera", metavar="SERIAL_OR_RECORDING",
                        help="RealSense serial number or a .db3 recording (default: the first RealSense)")
    parser.add_argument("--scene", metavar="NAME[:LEVEL]",
                        help=f"simulated scene, e.g. line_em_up:2 (default: the --event's, else {DEFAULT_SCENE})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated scene and station (default 0)")
    parser.add_argument("--ideal-camera", action="store_true", help="simulated camera: clean rendering instead "
                        "of a real station's look (board, light, block colours, depth artefacts)")
    parser.add_argument("--data-dir", metavar="DIR", help="where calibration, frames and recordings go "
                                                          "(default: the per-user data folder)")
    parser.add_argument("--board", metavar="NAME_OR_FILE", help="board layout: a name in resources/boards or a "
                        "layout JSON file; remembered for the next start (default: the remembered one, else rob550)")
    parser.add_argument("--event", metavar="NAME:LEVEL", help="show this competition event ready in the event panel "
                        "(e.g. line_em_up:3; in simulation on its own layout unless --scene says otherwise)")
    parser.add_argument("--screenshot", metavar="FILE", help="simulation only: open the window offscreen, "
                        "initialise and calibrate, show a few frames (with --event: run it to its end), save the "
                        "window as FILE (PNG) and exit")
    parser.add_argument("--size", type=window_size, metavar="WxH",
                        help=f"the screenshot's window size (default {SCREENSHOT_SIZE[0]}x{SCREENSHOT_SIZE[1]})")
    parser.add_argument("--view", metavar="NAME", help=f"the screenshot's video view (default {SCREENSHOT_VIEW}; "
                        "block detection on in the Blocks view)")

"""``armlab tune FRAME_DIR [--calibration FILE] [--colors FILE]``: the colour tuner's window on a saved frame
folder.

Without ``--calibration`` the frame's own tags calibrate the camera (a frame without depth is shown without
detections); the table in ``--colors`` is edited and saved back to it (a file not there yet starts from the
shipped table), by default the shipped ``resources/colors.json`` itself. The frame folder and the tables are read
before the window opens, so that a mistake in them is one line; Qt is imported only when the window opens.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from armlab.cli.detect import calibration_for
from armlab.errors import ArmLabError


def run_tune(args: argparse.Namespace) -> int:
    """Handler of ``armlab tune``; ArmLabError (a bad frame folder, calibration or colour file, no display)
    propagates to the caller's one-line message."""
    import numpy as np

    from armlab.gui.startup import display_problem
    from armlab.hardware.frame_folder import load_frame
    from armlab.vision.colors import DEFAULT_COLORS_PATH, load_colors

    colors_path = Path(args.colors) if args.colors else DEFAULT_COLORS_PATH
    frame = load_frame(args.frame_dir)
    table = load_colors(colors_path) if colors_path.exists() else load_colors()
    calibration = calibration_for(frame, args.calibration) if np.any(frame.depth) else None
    problem = display_problem(os.environ, sys.platform)
    if problem:
        raise ArmLabError(problem.replace("the station window", "the colour tuner"))
    from PyQt6.QtWidgets import QApplication

    from armlab.gui.color_tuner import ColorTuner

    app = QApplication.instance() or QApplication(sys.argv[:1])
    tuner = ColorTuner(table, colors_path, frame, calibration)
    tuner.refresh()
    tuner.show()
    return app.exec()


def add_tune_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``tune`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("tune", help="tune the colour table on a saved frame folder (a window)")
    parser.add_argument("frame_dir", help="frame folder (color.png, depth.png, camera.json)")
    parser.add_argument("--calibration", metavar="FILE",
                        help="calibration record (default: calibrate from the frame's tags)")
    parser.add_argument("--colors", metavar="FILE",
                        help="colour file to edit and save (default: the shipped resources/colors.json)")
    parser.set_defaults(handler=run_tune)
    return parser

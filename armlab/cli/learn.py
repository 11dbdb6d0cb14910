"""``armlab learn-colors FRAME_DIR... [--save FILE] [--board NAME_OR_FILE]``: a colour table learned from labelled
frame folders (``truth.json``, see ``armlab label``).

Prints the table (the colour-file JSON) with the number of face pixels each colour was learned from; ``--save``
also writes it, atomically, for ``armlab detect --colors`` or the station's colour tuner. The shipped
``resources/colors.json`` was made this way from real stations' frames.
"""

from __future__ import annotations

import argparse
import sys

from armlab.cli.output_paths import output_file
from armlab.json_output import json_text


def learn_from_folders(folders, board_name: str | None = None):
    """(ColorTable, pixel counts per colour) learned from labelled frame folders; raises ArmLabError when a folder
    cannot be read or calibrated, or too few colours are labelled."""
    import numpy as np

    from armlab.board import DEFAULT_BOARD, load_board
    from armlab.hardware.frame_folder import load_frame
    from armlab.vision.calibration import calibrate
    from armlab.vision.color_balance import bare_board_pixels
    from armlab.vision.color_learning import Samples, face_pixels, learn_colors
    from armlab.vision.colors import default_colors
    from armlab.vision.heightmap import world_maps
    from armlab.vision.truth import load_truth

    board = load_board(board_name) if board_name else DEFAULT_BOARD
    pixels: dict[str, list] = {}
    for folder in folders:
        frame, truth = load_frame(folder), load_truth(folder)
        calibration = calibrate(frame, board)
        raw = np.asarray(frame.depth)[::2, ::2]
        points = world_maps(calibration).coarse_points(raw.astype(np.float32) * np.float32(frame.depth_scale * 1e3))
        board_bgr = bare_board_pixels(frame.color, points, raw, board.extent_x, board.extent_y)
        for name, found in face_pixels(frame, calibration, truth, board_bgr).items():
            pixels.setdefault(name, []).extend(found)
    samples = Samples({name: np.vstack(found) for name, found in pixels.items()})
    return learn_colors(samples, default_colors()), {name: samples.count(name) for name in samples.pixels}


def run_learn(args: argparse.Namespace) -> int:
    """Handler of ``armlab learn-colors``; ArmLabError propagates to the caller's one-line message."""
    from armlab.vision.colors import colors_to_dict, save_colors

    if args.save:
        output_file(args.save, (".json",), "--save")
    table, counts = learn_from_folders(args.frame_dirs, args.board)
    text = json_text({"pixels": counts, "table": colors_to_dict(table)})
    if args.save:
        save_colors(args.save, table)
    sys.stdout.write(text)
    return 0


def add_learn_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``learn-colors`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("learn-colors", help="a colour table learned from labelled frame folders")
    parser.add_argument("frame_dirs", nargs="+", metavar="FRAME_DIR", help="frame folders with truth.json")
    parser.add_argument("--save", metavar="FILE", help="also write the table to this colour file (.json)")
    parser.add_argument("--board", help="board layout: a name in resources/boards or a JSON file (default rob550)")
    parser.set_defaults(handler=run_learn)
    return parser

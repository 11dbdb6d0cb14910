"""``armlab score FRAME_DIR [--calibration FILE] [--colors FILE] [--board NAME_OR_FILE]``: block detection on a
labelled frame folder against its ``truth.json``.

Prints one JSON document: the frame, the calibration used, the figures (recall, precision, colour, size, stack
level) with their counts, and every miss, mislabel and false block. Without ``--calibration`` the frame's own
AprilTags calibrate the camera first.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from armlab.cli.detect import add_detection_options, calibration_for
from armlab.json_output import print_json


@dataclass(frozen=True)
class FrameResult:
    """A labelled frame scored: its calibration, detections and score."""

    calibration: object
    detections: object
    score: object


def score_folder(frame_dir, calibration_path: str | None = None, colors_path: str | None = None,
                 board_name: str | None = None) -> FrameResult:
    """Detect blocks in a labelled frame folder and score them against its ``truth.json``; raises ArmLabError
    when the folder, its labels, the calibration or the colour table cannot be used."""
    from armlab.board import DEFAULT_BOARD, load_board
    from armlab.hardware.frame_folder import load_frame
    from armlab.vision.blocks import DetectionConfig, detect_blocks
    from armlab.vision.colors import load_colors
    from armlab.vision.label_scoring import score_frame
    from armlab.vision.truth import load_truth

    frame = load_frame(frame_dir)
    truth = load_truth(frame_dir)
    board = load_board(board_name) if board_name else DEFAULT_BOARD
    calibration = calibration_for(frame, calibration_path, board)
    detections = detect_blocks(frame, calibration, DetectionConfig(colors=load_colors(colors_path), board=board))
    return FrameResult(calibration, detections, score_frame(detections, calibration, truth, Path(frame_dir).name))


def run_score(args: argparse.Namespace) -> int:
    """Handler of ``armlab score``; ArmLabError propagates to the caller's one-line message."""
    result = score_folder(args.frame_dir, args.calibration, args.colors, args.board)
    cal = result.calibration
    document = {
        "frame": str(args.frame_dir),
        "calibration": {"method": cal.method, "tags_used": list(cal.tags_used),
                        "reprojection_error_px": round(cal.reprojection_error_px, 3),
                        "depth": cal.depth.describe()},
        **result.score.to_dict(),
    }
    return print_json(document)


def add_score_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``score`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("score", help="block detection on a labelled frame folder against its truth.json")
    parser.add_argument("frame_dir", help="frame folder with truth.json (see armlab label)")
    add_detection_options(parser)
    parser.set_defaults(handler=run_score)
    return parser

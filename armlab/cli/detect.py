"""``armlab detect FRAME_DIR [--calibration FILE] [--colors FILE] [--board NAME_OR_FILE] [--image PNG]``: blocks in
a saved frame.

Prints ``{"blocks": [...], "distractors": [...]}``; a stack's top block lists the blocks under it in ``below``.
Without ``--calibration`` the frame's own AprilTags calibrate the camera first.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from armlab.cli.output_paths import output_file
from armlab.json_output import json_text

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg")
"""Image files ``--image`` writes."""

if TYPE_CHECKING:
    from armlab.hardware.camera import Frame
    from armlab.vision.calibration import Calibration


def calibration_for(frame: Frame, path: str | None, board=None) -> Calibration:
    """The calibration in ``path``, or one made from the frame's own tags when ``path`` is None (on ``board``, by
    default the lab's; imports are deferred so that building the command line stays light)."""
    from armlab.board import DEFAULT_BOARD
    from armlab.vision.calibration import calibrate, load_calibration

    return load_calibration(path) if path else calibrate(frame, board or DEFAULT_BOARD)


def run_detect(args: argparse.Namespace) -> int:
    """Handler of ``armlab detect``; ArmLabError propagates to the caller's one-line message."""
    import cv2

    from armlab.board import DEFAULT_BOARD, load_board
    from armlab.files import write_bytes_atomic
    from armlab.hardware.frame_folder import load_frame
    from armlab.vision.block_drawing import draw_detections
    from armlab.vision.blocks import DetectionConfig, detect_blocks
    from armlab.vision.colors import load_colors

    image_path = output_file(args.image, IMAGE_EXTENSIONS, "--image") if args.image else None
    frame = load_frame(args.frame_dir)
    colors = load_colors(args.colors)
    board = load_board(args.board) if args.board else DEFAULT_BOARD
    calibration = calibration_for(frame, args.calibration, board)
    detections = detect_blocks(frame, calibration, DetectionConfig(colors=colors, board=board))
    text = json_text(detections.to_dict())
    if image_path:
        _, encoded = cv2.imencode(image_path.suffix.lower(), draw_detections(frame.color, detections, calibration,
                                                                              colors))
        write_bytes_atomic(image_path, encoded.tobytes())
    sys.stdout.write(text)
    return 0


def add_detection_options(parser: argparse.ArgumentParser) -> None:
    """The options of a command that detects blocks in a frame folder: ``--calibration``, ``--colors``,
    ``--board``."""
    parser.add_argument("--calibration", help="calibration record (default: calibrate from the frame's tags)")
    parser.add_argument("--colors", help="colour table JSON (default: the shipped resources/colors.json)")
    parser.add_argument("--board", metavar="NAME_OR_FILE",
                        help="board layout: a name in resources/boards or a layout JSON file (default rob550)")


def add_detect_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``detect`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("detect", help="blocks and distractors in a saved frame folder (world mm)")
    parser.add_argument("frame_dir", help="frame folder (color.png, depth.png, camera.json, joints.json)")
    add_detection_options(parser)
    parser.add_argument("--image", metavar="PNG", help="also write the frame with the detections drawn (.png or "
                        ".jpg)")
    parser.set_defaults(handler=run_detect)
    return parser

"""``armlab calibrate-intrinsics IMAGE... [--pattern 9x6] [--square 25] [--factory FRAME_DIR]``: the camera matrix
and distortion from checkerboard images (``--square`` in mm), beside the factory intrinsics of a frame folder.

Prints ``K`` and ``distortion`` (pixels), the RMS reprojection error, the image size and the images used and
rejected; with ``--factory`` also the factory values and the differences of fx, fy, cx, cy.
"""

from __future__ import annotations

import argparse

from armlab.cli.arguments import positive_number
from armlab.errors import ArmLabError
from armlab.json_output import print_json

MIN_PATTERN_CORNERS = 2
"""Fewest inner corners along each side of a checkerboard OpenCV finds."""


def run_calibrate_intrinsics(args: argparse.Namespace) -> int:
    """Handler of ``armlab calibrate-intrinsics``; ArmLabError propagates to the caller's one-line message."""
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
    return print_json(document)


def add_calibrate_intrinsics_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``calibrate-intrinsics`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("calibrate-intrinsics", help="camera intrinsics from checkerboard images")
    parser.add_argument("images", nargs="+", metavar="IMAGE")
    parser.add_argument("--pattern", default="9x6", help="inner corners, COLUMNSxROWS (default 9x6)")
    parser.add_argument("--square", type=positive_number, default=25.0, help="square size in mm (default 25)")
    parser.add_argument("--factory", metavar="FRAME_DIR", help="a frame folder whose camera.json holds the factory K")
    parser.set_defaults(handler=run_calibrate_intrinsics)
    return parser

"""The ``armlab`` command line: the station itself and the offline tools, each command in a module of its own.

Offline commands print one JSON document on stdout, or exit non-zero with a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import sys

from armlab import __version__
from armlab.cli.arguments import ArmLabArgumentParser
from armlab.cli.calibrate import add_calibrate_parser
from armlab.cli.calibrate_intrinsics import add_calibrate_intrinsics_parser
from armlab.cli.detect import add_detect_parser
from armlab.cli.doctor import add_doctor_parser
from armlab.cli.event import add_event_parser
from armlab.cli.install_launcher import add_install_launcher_parser
from armlab.cli.kinematics import add_fk_parser, add_ik_parser
from armlab.cli.label import add_label_parser
from armlab.cli.learn import add_learn_parser
from armlab.cli.score import add_score_parser
from armlab.cli.sim_frame import add_sim_frame_parser
from armlab.cli.station import add_station_arguments
from armlab.cli.tune import add_tune_parser
from armlab.errors import ArmLabError

COMMANDS = (add_install_launcher_parser, add_doctor_parser, add_fk_parser, add_ik_parser, add_calibrate_parser,
            add_calibrate_intrinsics_parser, add_detect_parser, add_score_parser, add_learn_parser,
            add_sim_frame_parser, add_label_parser, add_tune_parser, add_event_parser)
"""Each command's ``add_…_parser``, in the order ``armlab --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The ``armlab`` parser: the station window's options, and every command."""
    parser = ArmLabArgumentParser(prog="armlab", description="ArmLab Station for the Interbotix RX200.")
    parser.add_argument("--version", action="version", version=f"armlab {__version__}")
    add_station_arguments(parser)
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    for add_parser in COMMANDS:
        add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ArmLabError as error:
        print(f"armlab: {' '.join(str(error).split())}", file=sys.stderr)
        return 1

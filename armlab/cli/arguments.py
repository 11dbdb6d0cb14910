"""The command line's argument parser: a mistake in the arguments is one line on stderr, ``armlab: …``, exit 2."""

from __future__ import annotations

import argparse
import math
import re
import sys

USAGE_ERROR = 2
"""Exit status of a command line argparse refuses (as argparse's own)."""
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)
"""Arguments argparse takes as a negative number rather than an option (its own rule leaves out exponents and
``-inf``, which then read as unknown options and hide the real mistake)."""


class ArmLabArgumentParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line naming the command, the mistake and where help is; its
    subcommands' parsers are of this class too (``add_subparsers`` makes them of the parser's own class)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER  # "-1e400" and "-inf" are values, not options

    def error(self, message: str):
        command = self.prog.partition(" ")[2]
        where = f"{command}: " if command else ""
        text = " ".join(message.split())
        print(f"armlab: {where}{text}; see {self.prog} --help", file=sys.stderr)
        sys.exit(USAGE_ERROR)


def positive_number(text: str) -> float:
    """An argparse ``type``: a finite number greater than zero."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number greater than 0")
    return value

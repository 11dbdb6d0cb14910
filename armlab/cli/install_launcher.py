"""``armlab install-launcher [--applications-dir DIR] [--desktop-dir DIR]``: ArmLab Station in the applications
menu and on the desktop; prints each file it writes."""

from __future__ import annotations

import argparse

from armlab.cli.output_paths import output_folder


def run_install_launcher(args: argparse.Namespace) -> int:
    """Handler of ``armlab install-launcher``; both folders are checked before anything is written."""
    from armlab.gui.launcher import install_launcher

    for option, folder in (("--applications-dir", args.applications_dir), ("--desktop-dir", args.desktop_dir)):
        if folder:
            output_folder(folder, option)
    for path in install_launcher(args.applications_dir, args.desktop_dir):
        print(f"wrote {path}")
    return 0


def add_install_launcher_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``install-launcher`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("install-launcher", help="add ArmLab Station to the applications menu and desktop")
    parser.add_argument("--applications-dir", metavar="DIR", help="default: ~/.local/share/applications")
    parser.add_argument("--desktop-dir", metavar="DIR", help="default: the desktop folder (XDG)")
    parser.set_defaults(handler=run_install_launcher)
    return parser

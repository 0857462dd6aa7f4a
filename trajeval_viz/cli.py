"""The ``trajeval-viz`` command line."""

from __future__ import annotations

import argparse
import sys

from . import __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="trajeval-viz",
        description="Evaluate and debug autonomous-driving trajectories: elliptical safety "
        "zones and Int(t), jerk comfort, travel time and the penalized objective Q.",
    )
    parser.add_argument("--version", action="version", version=f"trajeval-viz {__version__}")
    parser.add_subparsers(dest="command", metavar="COMMAND")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stdout)
        return 0
    return 0

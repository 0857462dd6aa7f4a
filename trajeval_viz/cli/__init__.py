"""The ``trajeval-viz`` command line, one module per subcommand, named after it:
its HELP and DESCRIPTION, ``options(parser)`` and the handler ``run(args)``.
Bad input exits with code 2 and one line on stderr."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from .. import __version__
from ..scenario.errors import ScenarioError
from . import app, batch, evaluate, export, optimize, record, replay, top
from .common import EXIT_BAD_INPUT, EXIT_INTERRUPTED, CliError, SwarmProgress, still_working
from .replay import TickProgress

__all__ = ["SwarmProgress", "TickProgress", "build_parser", "main", "still_working"]
COMMANDS = (evaluate, optimize, replay, record, app, export, batch, top)  # as --help lists them


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="trajeval-viz",
        description="Evaluate and debug autonomous-driving trajectories: elliptical safety "
        "zones and Int(t), jerk comfort, travel time and the penalized objective Q.",
    )
    parser.add_argument("--version", action="version", version=f"trajeval-viz {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in COMMANDS:
        name = command.__name__.rsplit(".", 1)[1]
        p = sub.add_parser(name, help=command.HELP, description=command.DESCRIPTION)
        command.options(p)
        p.set_defaults(run=command.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stdout)
        return 0
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except (ScenarioError, CliError, FileExistsError) as err:
        print(f"trajeval-viz: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        start = "\n" if args.command == "batch" else ""  # after the progress bar's line
        print(f"{start}trajeval-viz: interrupted{_interrupted(args)}", file=sys.stderr)
        return EXIT_INTERRUPTED


def _interrupted(args: argparse.Namespace) -> str:
    """What an interrupted command leaves behind (a batch resumes from its --out)."""
    if args.command == "batch":
        return f"; the finished scenarios are in {args.out}: run the same command to resume"
    return ""

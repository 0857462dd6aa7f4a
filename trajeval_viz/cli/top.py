"""``trajeval-viz top``: the worst rows of a batch result, and their clips."""

from __future__ import annotations

import argparse
from typing import Any

from ..batch import NUMERIC
from ..measures import LOW_IS_WORSE
from . import common

HELP = "list the most critical interactions of a batch result"
DESCRIPTION = (
    "The N rows of a batch results file with the worst --by value "
    "(error rows left out), each with the 'trajeval-viz app' command that opens the "
    "debugger at the time of that value."
)


def run(args: argparse.Namespace) -> int:
    from ..batch import app_command, time_of, top

    if args.n < 1:
        raise common.CliError("-n must be >= 1")
    rows = top(args.results, by=args.by, n=args.n)
    print(f"{'#':>3} {args.by:>11} {'t (s)':>7} {'ego':>10} {'other':>10}  scenario / open with")
    for i, r in enumerate(rows, 1):
        t = r.get(time_of(args.by))
        print(
            f"{i:>3} {common.num(r[args.by]):>11} {common.num(t, 1):>7} {str(r['ego']):>10} "
            f"{str(r['other']):>10}  {r['scenario']}\n{'':>45}{app_command(r, args.by)}"
        )
    if not rows:
        print("(no rows)")
    return _export_top(args, rows) if args.export else 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz top``."""
    p.add_argument("results", metavar="RESULTS", help="results.csv or results.parquet of batch")
    p.add_argument(
        "--by",
        default="max_int",
        metavar="COLUMN",
        help=f"column to rank by, worst first (smallest first for {', '.join(LOW_IS_WORSE)}, "
        f"else largest): {', '.join(NUMERIC)} (default max_int)",
    )
    p.add_argument("-n", type=int, default=20, help="how many (default 20)")
    p.add_argument(
        "--export",
        metavar="DIR",
        help="also write one MP4 per listed interaction into this folder, centred on its "
        "worst moment (names: rank, scenario, ego, opponent, time; default: none)",
    )
    p.add_argument(
        "--window", type=float, default=3.0, help="s before and after the worst moment (default 3)"
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="write the clips on this Dask cluster (its workers must see DIR; default: here)",
    )
    p.add_argument("--force", action="store_true", help="overwrite clips in DIR (default: refuse)")


def _export_top(args: argparse.Namespace, rows: list[dict[str, Any]]) -> int:
    """top --export: the clips, here or on --scheduler's workers; 1 if any failed."""
    from ..batch import BatchError, connect
    from ..export import ExportError
    from ..export.bulk import export_rows

    try:
        client = connect(args.scheduler) if args.scheduler else None
    except BatchError as err:
        raise common.CliError(str(err)) from None
    try:
        with common.still_working(f"writing {len(rows)} clips into {args.export}"):
            done = export_rows(
                rows, args.export, window=args.window, client=client, overwrite=args.force
            )
    except ExportError as err:
        raise common.CliError(str(err)) from None
    finally:
        if client is not None:
            client.close()
    for path, why in done:
        print(f"{'wrote' if why is None else 'FAILED'} {path}" + (f": {why}" if why else ""))
    return 1 if any(why for _, why in done) else 0

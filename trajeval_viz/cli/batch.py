"""``trajeval-viz batch``: a dataset evaluated on Dask, streamed to a results file."""

from __future__ import annotations

import argparse
import math
import time

from ..batch import NEAR
from . import common

HELP = "evaluate many scenario files on Dask"
DESCRIPTION = (
    "Walk INPUTs, evaluate every ego-other pair (with --pairs all, every pair of "
    "agents whose zones come near) of every scenario file and of every record of a "
    "tfrecord, stream one row per pair to --out (resumable)."
)


def run(args: argparse.Namespace) -> int:
    from ..batch import BatchError, TextProgress, run_batch
    from ..scenario import Params

    changes = common.overrides(args)
    Params().updated("--set", **changes)  # validate before any worker starts
    most = max_workers()
    if not 1 <= args.workers <= most:
        raise common.CliError(f"--workers must be in 1..{most} (4 per CPU), got {args.workers}")
    near = _near(args)
    common.check_output(args.out, "--out", force=False, resumable=True)
    start = time.perf_counter()
    try:
        counts = run_batch(
            args.inputs,
            args.out,
            ego=args.ego,
            changes=changes,
            types=args.types,
            pairs=args.pairs,
            near=near,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=TextProgress(),
        )
    except BatchError as err:
        raise common.CliError(str(err)) from None
    retried = f", {counts['retried']} failed before and tried again" if counts["retried"] else ""
    nothing = f", {counts['nothing']} with nothing to evaluate" if counts["nothing"] else ""
    print(
        f"{counts['scenarios']} scenarios ({counts['skipped']} already in {args.out}{retried}), "
        f"{counts['rows']} rows written, {counts['errors']} error rows{nothing}, "
        f"{time.perf_counter() - start:.1f} s"
    )
    ran = counts["scenarios"] - counts["skipped"]
    if ran and counts["failed"] == ran:
        raise common.CliError(
            f"all {ran} scenarios failed; the error column of {args.out} says why"
        )
    return 0


def _near(args: argparse.Namespace) -> float:
    """--near (m), checked: finite, > 0, and only with --pairs all (as --ego only without)."""
    if args.pairs == "ego" and args.near is not None:
        raise common.CliError(
            "--near goes with --pairs all (with --pairs ego every pair has a row)"
        )
    near = NEAR if args.near is None else args.near
    if not (math.isfinite(near) and near > 0):
        raise common.CliError(f"--near must be a finite number of metres > 0, got {near}")
    if args.pairs == "all" and args.ego != "AV":
        raise common.CliError(
            "--ego does not go with --pairs all (the first agent by id is the ego)"
        )
    return near


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz batch``."""
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="scenario files or folders")
    p.add_argument(
        "--out",
        required=True,
        metavar="results.csv|results.parquet",
        help="results file (required); an existing one is resumed: its scenarios are "
        "skipped, except those that failed, which are tried again",
    )
    p.add_argument(
        "--ego",
        default="AV",
        metavar="AV|focal|all|ID",
        help="AV: each scenario's own ego (default); focal: the AV2 focal track; "
        "all: every agent in turn; or an agent id",
    )
    p.add_argument(
        "--pairs",
        choices=["ego", "all"],
        default="ego",
        help="ego: the egos of --ego against every other agent (default); all: every pair "
        "of agents once, the first by id as the ego, a row only where the zones come "
        "within --near m or overlap",
    )
    p.add_argument(
        "--near",
        type=float,
        metavar="M",
        help=f"with --pairs all: the largest gap (m, > 0) between zones that gets a row "
        f"(default {NEAR:g})",
    )
    common.types_option(p)
    common.override_options(p)
    p.add_argument(
        "--workers",
        type=int,
        default=2,
        help="local worker processes, at most 4 per CPU; ignored with --scheduler (default 2)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="use an existing Dask scheduler (default: start a local cluster)",
    )


def max_workers() -> int:
    """The most local worker processes a batch may start: 4 per CPU."""
    import os

    return 4 * (os.cpu_count() or 1)

"""``trajeval-viz record``: a rerun recording of the evaluation (and the optimizer)."""

from __future__ import annotations

import argparse

from . import common

HELP = "save the evaluation (and optimization) as a rerun .rrd"
DESCRIPTION = (
    "Write a rerun recording with a ready layout; open it with 'rerun FILE.rrd' "
    "(on a machine without a display: 'rerun --web-viewer FILE.rrd', then the printed URL)."
)


def run(args: argparse.Namespace) -> int:
    from ..recording import record

    out = common.check_output(args.output, "--output", args.force)
    if out.suffix.lower() != ".rrd":
        raise common.CliError(f"--output {out}: a rerun recording must end in .rrd")
    if args.optimize:
        common.check_seed(args.seed)
    sc = common.load_with_overrides(args)
    if args.optimize:
        res = common.run_swarm(sc, seed=args.seed)
        common.warn_noise(res.before)
        record(res.after, out, optimization=res, overwrite=args.force)
        print(f"optimizer {res.stopped()}")
        common.warn_goal(res)
    else:
        ev = common.evaluate_noting(sc)
        common.warn_noise(ev)
        record(ev, out, overwrite=args.force)
    print(f"wrote {out}  (open it with: rerun {out}; headless: rerun --web-viewer {out})")
    return 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz record``."""
    common.scenario_options(p)
    p.add_argument(
        "-o", "--output", required=True, metavar="FILE.rrd", help="the recording (required)"
    )
    p.add_argument(
        "--optimize",
        action="store_true",
        help="also run and record the optimizer (default: the evaluation only)",
    )
    common.seed_option(p, "optimizer seed")
    p.add_argument(
        "--force", action="store_true", help="overwrite FILE.rrd if it exists (default: refuse)"
    )

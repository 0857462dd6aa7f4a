"""``trajeval-viz replay``: the planner in closed loop, tick by tick."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from . import common

HELP = "replay the planner in closed loop, replanning every tick (docs/closed-loop.md)"
DESCRIPTION = (
    "Every TICK s: observe the opponents up to now, predict them, plan "
    "with the swarm from the ego's executed state, drive the plan for one tick. "
    "Assumes perfect tracking, non-reactive opponents (they replay their logs) and "
    "noise-free observation. Prints every tick's decision and the comparison with "
    "the open-loop optimum (optimize() knowing the whole log, planned once) and the log."
)


def run(args: argparse.Namespace) -> int:
    from ..closed_loop import PREDICTIONS, replay
    from ..closed_loop.loop import check_tick

    if args.predict not in PREDICTIONS:
        raise common.CliError(f"--predict {args.predict}: must be one of {', '.join(PREDICTIONS)}")
    try:
        tick = float(args.tick)
    except ValueError:
        raise common.CliError(f"--tick {args.tick}: not a number of seconds") from None
    common.check_seed(args.seed)
    out = None
    if args.record:
        out = common.check_output(args.record, "--record", args.force)
        if out.suffix.lower() != ".rrd":
            raise common.CliError(f"--record {out}: a rerun recording must end in .rrd")
    sc = common.load_with_overrides(args)
    refused = check_tick(tick, sc.params.dt, sc.params.horizon)
    if refused:
        raise common.CliError(f"--{refused}")
    progress = TickProgress(sc.params.horizon)
    try:
        res = replay(sc, tick, args.predict, args.seed, callback=progress)
    finally:
        progress.done()
    with common.still_working("optimizing the open-loop optimum to compare with"):
        res.comparison()
    if out is not None:
        from ..recording import record

        record(res.evaluation, out, replay=res, overwrite=args.force)
    if args.format == "json":
        json.dump(res.to_dict(), sys.stdout, indent=1)
        print()
    else:
        print(format_replay(res))
        if out is not None:
            print(f"wrote {out}  (open it with: rerun {out})")
    return 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz replay``."""
    common.scenario_options(p)
    p.add_argument(
        "--tick",
        default="0.5",
        metavar="S",
        help="seconds between plans, a whole number of planning steps dt (default 0.5)",
    )
    p.add_argument(
        "--predict",
        default="cv",
        metavar="cv|ctrv|log",
        help="opponent prediction: cv (constant velocity, the default), ctrv (constant "
        "turn rate and speed from the last 1 s) or log (their real future: an oracle prediction)",
    )
    common.seed_option(p)
    p.add_argument(
        "--format",
        choices=["table", "json"],
        default="table",
        help="table (every tick, the comparison, a summary) or json (documented keys); "
        "default table",
    )
    p.add_argument(
        "--record",
        metavar="OUT.rrd",
        help="also save the replay as a rerun recording (default: none)",
    )
    p.add_argument(
        "--force", action="store_true", help="overwrite --record if it exists (default: refuse)"
    )


class TickProgress(common.SwarmProgress):
    """A progress line on stderr for a replay that runs longer than ``after`` s."""

    def __init__(self, horizon: float, **kw: Any):
        super().__init__(0, **kw)
        self.horizon = horizon

    def line(self, tick) -> str:
        """The progress line of replay tick ``tick``, before its elapsed time."""
        return (
            f"replay: tick {tick.index + 1} at t = {tick.t:.1f} s (the loop ends at the goal "
            f"or after {self.horizon:g} s)"
        )


def format_replay(res) -> str:
    """The table of ``trajeval-viz replay``: every tick, the comparison, the summary."""
    from ..closed_loop.loop import ASSUMED, BASELINE_IS, COMPARED
    from ..closed_loop.predict import PREDICTION_NAMES

    sc = res.scenario
    lines = [
        f"scenario {sc.name}  ego {sc.ego}  prediction {res.prediction}: "
        f"{PREDICTION_NAMES[res.prediction]}  tick {res.tick:g} s  seed {res.seed}",
        "",
        "every tick: its plan against its predictions, not the log (plan arrives: the "
        "scenario time, s, or - when it stops short of the goal; max Int: against the "
        "predictions; worst "
        "FDE: the largest final distance of a prediction from the log; ms: the tick's wall "
        "time)",
        f"{'t (s)':>6}  {'plan arrives':>12}  {'max Int':>8}  {'worst FDE (m)':>13}  "
        f"{'ms':>5}  decision against the predictions",
    ]
    for tk in res.ticks:
        fde = [e.fde for e in tk.errors.values() if e.fde is not None]
        lines.append(
            f"{tk.t:6.1f}  {common.num(tk.arrival, 2):>12}  {common.num(tk.decision.max_int):>8}  "
            f"{common.num(max(fde) if fde else None, 2):>13}  {1e3 * tk.wall_time_s:5.0f}  "
            f"{tk.decision.sentence()}"
        )
    cmp = res.comparison()
    lines += [
        "",
        f"{'':>17} {'arrival (s)':>12} {'max Int':>9} {'Q':>10} {'contact':>8}  decision",
    ]
    for key, row in cmp.items():
        lines.append(
            f"{COMPARED[key]:>17} {common.num(row['arrival'], 2):>12} "
            f"{common.num(row['max_int']):>9} "
            f"{row['q']:>10.4g} {'yes' if row['contact'] else 'no':>8}  {row['decision']}"
        )
    checked = (
        "at the samples and between them"
        if sc.params.continuous
        else "at the samples only (--set continuous=true checks between them)"
    )
    lines += [
        "",
        f"open-loop optimum: {BASELINE_IS}, and no bound (its swarm may miss a better plan); "
        "log: the logged ego track; max Int, Q, contact and decision against the logged opponents, "
        f"contact {checked}; the loop and the open-loop optimum assume {ASSUMED}",
        "",
        res.describe(),
    ]
    return "\n".join(lines)

"""The ``trajeval-viz`` command line. Bad input exits with code 2 and one line on stderr."""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__
from .batch import NUMERIC
from .limits import MAX_EVALUATIONS, MAX_ITERATIONS, MAX_PARTICLES, PATIENCE
from .measures import LOW_IS_WORSE, MEASURES
from .scenario.errors import ScenarioError

if TYPE_CHECKING:
    from .optimization import OptimizationResult

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C


class CliError(Exception):
    """A one-line user error (exit code 2)."""


def _default_scenario() -> str:
    from .data import DEFAULT_SCENARIO

    return str(DEFAULT_SCENARIO)


def _scenario_args(p: argparse.ArgumentParser) -> None:
    from .scenario.names import HELP

    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help=f"scenario file: {HELP}; default: the bundled intersection_yield.json",
    )
    p.add_argument(
        "--ego", help="ego agent id (Argoverse 2: also 'focal'); default: the scenario's"
    )
    p.add_argument(
        "--scenario",
        dest="choice",
        metavar="ID",
        help="which scenario of a Waymo tfrecord that holds several: its scenario id or "
        "record index (default: the first)",
    )
    _types_arg(p)
    _override_args(p)


def _types_arg(p: argparse.ArgumentParser) -> None:
    from .scenario.footprints import KNOWN_TYPES

    p.add_argument(
        "--types",
        type=_type_list,
        metavar="TYPE,...",
        help="evaluate only opponents of these agent types, comma-separated, as the file "
        f"names them (case-insensitive; known: {', '.join(KNOWN_TYPES)}); default: every type",
    )


def _type_list(text: str) -> tuple[str, ...]:
    types = tuple(t.strip() for t in text.split(",") if t.strip())
    if not types:
        raise argparse.ArgumentTypeError("expected TYPE[,TYPE...], e.g. vehicle,cyclist")
    return types


def _override_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a parameter, e.g. --set ttc_th=2 --set beta.M=3 (repeatable; "
        "default: the scenario's parameters; keys in docs/scenario-format.md)",
    )
    p.add_argument(
        "--method",
        choices=["paper", "paper-literal", "exact"],
        help="Int(t) geometry, a shortcut for --set method=... (default: the scenario's, "
        "else paper)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="trajeval-viz",
        description="Evaluate and debug autonomous-driving trajectories: elliptical safety "
        "zones and Int(t), jerk comfort, travel time and the penalized objective Q.",
    )
    parser.add_argument("--version", action="version", version=f"trajeval-viz {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    ev = sub.add_parser(
        "evaluate",
        help="evaluate the ego against every other agent",
        description="Int(t) of the ego against each other agent, the ego's "
        "jerk comfort, T_global, C_safe and Q.",
    )
    _scenario_args(ev)
    ev.add_argument("--against", nargs="+", metavar="ID", help="opponents (default: all others)")
    ev.add_argument(
        "--format",
        choices=["table", "json", "csv"],
        default="table",
        help="table for reading, json (documented keys) or csv (the batch columns); default table",
    )
    ev.set_defaults(run=_cmd_evaluate)

    op = sub.add_parser(
        "optimize",
        help="optimize the ego's speed profile (PSO on Q)",
        description="Minimize Q = w1*T_global + w2*C_safe + psi(C_longi) + "
        "psi(C_lat) over the ego's speed profile along its path.",
    )
    _scenario_args(op)
    op.add_argument("--seed", type=int, default=0, help="random seed, >= 0 (default 0)")
    op.add_argument(
        "--particles",
        type=int,
        default=40,
        help=f"swarm size, 2..{MAX_PARTICLES} (default 40)",
    )
    op.add_argument(
        "--iterations",
        type=int,
        default=60,
        help=f"iteration budget, 1..{MAX_ITERATIONS}; the swarm stops earlier after "
        f"{PATIENCE} iterations without improvement, and says so (default 60; at most "
        f"{MAX_EVALUATIONS:,} particles x (iterations + 1))",
    )
    op.add_argument(
        "--format",
        choices=["table", "json"],
        default="table",
        help="the summary on stdout: table, or json (before/after figures, not the "
        "scenario: that goes to --out); default table",
    )
    op.add_argument(
        "--out",
        metavar="FILE.json",
        help="also write the scenario with the optimized ego track (native JSON) to this "
        "file (default: none)",
    )
    op.add_argument(
        "--force", action="store_true", help="overwrite --out if it exists (default: refuse)"
    )
    op.set_defaults(run=_cmd_optimize)

    rp = sub.add_parser(
        "replay",
        help="replay the planner in closed loop, replanning every tick (docs/closed-loop.md)",
        description="Every TICK s: observe the opponents up to now, predict them, plan "
        "with the swarm from the ego's executed state, drive the plan for one tick "
        "(perfect tracking; the opponents replay their logs). Prints every tick's "
        "decision and the comparison with the open-loop optimum and the log.",
    )
    _scenario_args(rp)
    rp.add_argument(
        "--tick",
        default="0.5",
        metavar="S",
        help="seconds between plans, a whole number of planning steps dt (default 0.5)",
    )
    rp.add_argument(
        "--predict",
        default="cv",
        metavar="cv|ctrv|log",
        help="opponent prediction: cv (constant velocity, the default), ctrv (constant "
        "turn rate and speed from the last 1 s) or log (their real future: an oracle)",
    )
    rp.add_argument("--seed", type=int, default=0, help="random seed, >= 0 (default 0)")
    rp.add_argument(
        "--format",
        choices=["table", "json"],
        default="table",
        help="table (every tick, the comparison, a summary) or json (documented keys); "
        "default table",
    )
    rp.add_argument(
        "--record",
        metavar="OUT.rrd",
        help="also save the replay as a rerun recording (default: none)",
    )
    rp.add_argument(
        "--force", action="store_true", help="overwrite --record if it exists (default: refuse)"
    )
    rp.set_defaults(run=_cmd_replay)

    rc = sub.add_parser(
        "record",
        help="save the evaluation (and optimization) as a rerun .rrd",
        description="Write a rerun recording with a ready layout; open it with 'rerun FILE.rrd' "
        "(on a machine without a display: 'rerun --web-viewer FILE.rrd', then the printed URL).",
    )
    _scenario_args(rc)
    rc.add_argument(
        "-o", "--output", required=True, metavar="FILE.rrd", help="the recording (required)"
    )
    rc.add_argument(
        "--optimize",
        action="store_true",
        help="also run and record the optimizer (default: the evaluation only)",
    )
    rc.add_argument("--seed", type=int, default=0, help="optimizer seed, >= 0 (default 0)")
    rc.add_argument(
        "--force", action="store_true", help="overwrite FILE.rrd if it exists (default: refuse)"
    )
    rc.set_defaults(run=_cmd_record)

    ap = sub.add_parser(
        "app",
        help="start the interactive debugger (a local web app)",
        description="Serve the viser debugger and print its URL.",
    )
    ap.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help="scenario file (any format evaluate reads); default: the bundled "
        "intersection_yield.json",
    )
    ap.add_argument(
        "--host", default="127.0.0.1", help="address or name to listen on (default 127.0.0.1)"
    )
    ap.add_argument(
        "--port",
        type=int,
        default=8080,
        help="port, 0 for any free one; a port in use is refused (default 8080)",
    )
    ap.add_argument("--ego", help="ego agent id (default: the scenario's)")
    ap.add_argument(
        "--against", nargs="+", metavar="ID", help="show only these opponents (default: all)"
    )
    ap.add_argument(
        "--time",
        type=float,
        help="open at this time (s, within the ego's track; default: the worst interaction)",
    )
    ap.add_argument(
        "--scenario",
        dest="choice",
        metavar="ID",
        help="which scenario of a Waymo tfrecord that holds several: its scenario id or "
        "record index (default: the first)",
    )
    ap.set_defaults(run=_cmd_app)

    ex = sub.add_parser(
        "export",
        help="write a playback: MP4 video, GIF, or a self-contained HTML replay",
        description="The scene as the debugger draws it, the Int(t) strip and the decision, "
        "one frame every 1/FPS s of playback (docs/export.md).",
    )
    _scenario_args(ex)
    ex.add_argument(
        "--out", required=True, metavar="FILE", help="FILE.mp4, FILE.gif or FILE.html (required)"
    )
    ex.add_argument("--against", nargs="+", metavar="ID", help="opponents (default: all others)")
    ex.add_argument(
        "--from", dest="t_from", type=float, metavar="T", help="start (s; default: the track's)"
    )
    ex.add_argument(
        "--to", dest="t_to", type=float, metavar="T", help="end (s; default: the track's)"
    )
    ex.add_argument(
        "--fps",
        type=float,
        default=10.0,
        help="frames per second of playback, up to 60 (default 10)",
    )
    ex.add_argument(
        "--size", metavar="WxH", help="frame size, even numbers (default 1280x720; a GIF 800x450)"
    )
    ex.add_argument(
        "--track",
        default="original",
        metavar="original|optimized|closed-loop",
        help="the ego track shown: as recorded, the swarm's best (--seed), or closed-loop "
        "(default original)",
    )
    ex.add_argument("--seed", type=int, default=0, help="optimizer seed, >= 0 (default 0)")
    ex.add_argument("--force", action="store_true", help="overwrite --out (default: refuse)")
    ex.set_defaults(run=_cmd_export)

    bt = sub.add_parser(
        "batch",
        help="evaluate many scenario files on Dask",
        description="Walk INPUTs, evaluate every ego-other pair of every "
        "scenario file, stream one row per pair to --out (resumable).",
    )
    bt.add_argument("inputs", nargs="+", metavar="INPUT", help="scenario files or folders")
    bt.add_argument(
        "--out",
        required=True,
        metavar="results.csv|results.parquet",
        help="results file (required); an existing one is resumed: its scenarios are "
        "skipped, except those that failed, which are tried again",
    )
    bt.add_argument(
        "--ego",
        default="AV",
        metavar="AV|focal|all|ID",
        help="AV: each scenario's own ego (default); focal: the AV2 focal track; "
        "all: every agent in turn; or an agent id",
    )
    _types_arg(bt)
    _override_args(bt)
    bt.add_argument(
        "--workers",
        type=int,
        default=2,
        help="local worker processes, at most 4 per CPU; ignored with --scheduler (default 2)",
    )
    bt.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="use an existing Dask scheduler (default: start a local cluster)",
    )
    bt.set_defaults(run=_cmd_batch)

    tp = sub.add_parser(
        "top",
        help="list the most critical interactions of a batch result",
        description="The N rows of a batch results file with the worst --by value "
        "(error rows left out), each with the 'trajeval-viz app' command that opens the "
        "debugger at the time of that value.",
    )
    tp.add_argument("results", metavar="RESULTS", help="results.csv or results.parquet of batch")
    tp.add_argument(
        "--by",
        default="max_int",
        metavar="COLUMN",
        help=f"column to rank by, worst first (smallest first for {', '.join(LOW_IS_WORSE)}, "
        f"else largest): {', '.join(NUMERIC)} (default max_int)",
    )
    tp.add_argument("-n", type=int, default=20, help="how many (default 20)")
    tp.add_argument(
        "--export",
        metavar="DIR",
        help="also write one MP4 per listed interaction into this folder, centred on its "
        "worst moment (names: rank, scenario, ego, opponent, time; default: none)",
    )
    tp.add_argument(
        "--window", type=float, default=3.0, help="s before and after the worst moment (default 3)"
    )
    tp.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="write the clips on this Dask cluster (its workers must see DIR; default: here)",
    )
    tp.add_argument("--force", action="store_true", help="overwrite clips in DIR (default: refuse)")
    tp.set_defaults(run=_cmd_top)
    return parser


def overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The parameter changes of --set and --method."""
    from .scenario import parse_assignments

    changes: dict[str, Any] = parse_assignments(args.assignments)
    if args.method:
        if changes.get("method", args.method) != args.method:
            raise CliError(
                f"--method {args.method} and --set method={changes['method']} disagree; give one"
            )
        changes["method"] = args.method
    return changes


def load_with_overrides(args: argparse.Namespace, keep: list | None = None):
    """The scenario of ``args`` with its --set/--method overrides applied (its own
    parameters appended to ``keep`` when given)."""
    from .scenario import load_scenario

    changes = overrides(args)
    path = args.scenario or _default_scenario()
    options = {"ego": args.ego} if args.ego else {}
    if getattr(args, "choice", None) is not None:
        options["scenario"] = args.choice
    sc = load_scenario(path, **options)
    if getattr(args, "types", None):
        sc = sc.of_types(args.types)
    if keep is not None:
        keep.append(sc.params)
    if not changes:
        return sc
    return replace(sc, params=sc.params.updated("--set", **changes))


@contextmanager
def still_working(what: str, after: float = 3.0, every: float = 5.0, stream=None) -> Iterator[None]:
    """``trajeval-viz: WHAT, N s`` on stderr every ``every`` s once the block has run
    for ``after`` s (for one long numpy call, which has no progress of its own)."""
    stream = stream or sys.stderr
    done, start = threading.Event(), time.perf_counter()

    def beat() -> None:
        wait = after
        while not done.wait(wait):
            stream.write(f"trajeval-viz: {what}, {time.perf_counter() - start:.0f} s\n")
            stream.flush()
            wait = every

    thread = threading.Thread(target=beat, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def _evaluate_noting(sc, others: list[str] | None = None):
    """evaluate() with a still-working line on stderr when it takes a while."""
    from .evaluation import CANDIDATE, evaluate

    p = sc.params
    n = len(others) if others else sum(a.type != CANDIDATE for a in sc.agents) - 1
    if p.smoothing == "savgol":  # its import (0.7 s, seconds on a loaded machine) is not work
        import scipy.signal  # noqa: F401
    with still_working(f"evaluating {sc.ego} against {n} agents ({p.method}, N = {p.samples})"):
        return evaluate(sc, others=others)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    sc = load_with_overrides(args)
    for i, other in enumerate(args.against or ()):
        sc.agent(other, f"--against[{i}]")
    ev = _evaluate_noting(sc, args.against)
    noise = _warn_noise(ev)
    if args.format == "json":
        json.dump(ev.to_dict() | {"jerk_noise_warning": noise}, sys.stdout, indent=1)
        print()
    elif args.format == "csv":
        write_csv_rows(ev, sys.stdout)
    else:
        print(format_table(ev))
    return 0


def _warn_noise(ev) -> str | None:
    """The jerk-noise warning of ``ev`` (moments.jerk_noise_warning) on stderr; returned."""
    from .moments import jerk_noise_warning

    noise = jerk_noise_warning(ev)
    if noise:
        print(
            f"trajeval-viz: warning: the ego's recorded jerks look like noise: {noise}",
            file=sys.stderr,
        )
    return noise


class SwarmProgress:
    """A progress line on stderr for a swarm that runs longer than ``after`` s:
    rewritten in place on a terminal, else one line every ``every`` s."""

    def __init__(self, budget: int, after: float = 2.0, every: float = 5.0, stream=None):
        self.budget, self.after, self.stream = budget, after, stream or sys.stderr
        self.every = 0.5 if self.stream.isatty() else every
        self.start = time.perf_counter()
        self.last = -1.0
        self.shown = False

    def __call__(self, it) -> None:
        now = time.perf_counter() - self.start
        if now < self.after or now - self.last < self.every:
            return
        self.last, self.shown = now, True
        end = "\r" if self.stream.isatty() else "\n"
        self.stream.write(
            f"optimize: iteration {it.index}/{self.budget}, best Q {it.best_value:.4g}, "
            f"{now:.0f} s{end}"
        )
        self.stream.flush()

    def done(self) -> None:
        if self.shown and self.stream.isatty():
            self.stream.write("\n")


def _check_swarm(particles: int, iterations: int, steps: int = 0) -> None:
    from .optimization.optimize import budget_problem

    problem = budget_problem(particles, iterations, steps)
    if problem:
        raise CliError(f"--{problem}")


def _run_swarm(sc, **settings: Any) -> OptimizationResult:
    """optimize() with a progress line on stderr when it takes a while."""
    from .optimization import optimize

    progress = SwarmProgress(settings.get("iterations", optimize.__kwdefaults__["iterations"]))
    try:
        return optimize(sc, callback=progress, **settings)
    finally:
        progress.done()


def _cmd_optimize(args: argparse.Namespace) -> int:
    from .scenario import save_native

    _check_swarm(args.particles, args.iterations)
    _check_seed(args.seed)
    if args.out:
        _check_output(args.out, "--out", args.force)
    sc = load_with_overrides(args)
    _check_swarm(args.particles, args.iterations, sc.params.planning_steps)
    res = _run_swarm(sc, particles=args.particles, iterations=args.iterations, seed=args.seed)
    noise = _warn_noise(res.before)  # the recorded track's jerks, not the plan's
    if args.out:
        save_native(res.scenario, args.out, overwrite=args.force)
    if args.format == "json":
        json.dump(res.to_dict() | {"jerk_noise_warning": noise}, sys.stdout, indent=1)
        print()
    else:
        d = res.to_dict()
        rows = [
            ("max Int", "max_int"),
            ("C_safe", "c_safe"),
            ("T_global (s)", "t_global"),
            ("C_longi (m/s^3)", "c_longi"),
            ("C_lat (m/s^3)", "c_lat"),
            ("Q", "q"),
            ("v_min (m/s)", "v_min"),
        ]
        print(
            f"scenario {sc.label}  ego {sc.ego}  seed {args.seed}  {args.particles} particles x "
            f"{res.iterations_run} iterations\nswarm {res.stopped()}"
        )
        print(f"\n{'':>16} {'before':>12} {'after':>12}")
        for label, key in rows:
            print(f"{label:>16} {_num(d['before'][key]):>12} {_num(d['after'][key]):>12}")
        print(
            f"\nstop {d['stop_duration']:.1f} s   {d['evaluations']} evaluations in "
            f"{d['wall_time_s']:.2f} s" + (f"   wrote {args.out}" if args.out else "")
        )
        print(f"\n{res.describe()}")
    if res.certificate and res.certificate.status == "failed":  # looks safe, is not: say so
        print(f"trajeval-viz: warning: {res.certificate.sentence()}", file=sys.stderr)
    _warn_goal(res)
    return 0


def _warn_goal(res: OptimizationResult) -> None:
    """The run's warnings on stderr: a plan worse than the original, a goal not reached."""
    for warning in (res.worse_warning(), res.goal_warning()):
        if warning:
            print(f"trajeval-viz: warning: {warning}", file=sys.stderr)


def _check_output(path: str, flag: str, force: bool, resumable: bool = False) -> Path:
    """The output file ``path`` of option ``flag``, checked before any work starts:
    its folder exists, it is not a folder, and it exists only with --force (or when
    a ``resumable`` run appends to it)."""
    out = Path(path)
    if out.is_dir():
        raise CliError(f"{flag} {out}: is a folder, not a file")
    if not out.parent.is_dir():
        raise CliError(f"{flag} {out}: the folder {out.parent} does not exist")
    if out.exists() and not (force or resumable):
        raise CliError(f"{out} exists; pass --force to overwrite it")
    _check_writable(out, flag)
    return out


def _check_writable(out: Path, flag: str) -> None:
    """Create and remove a file beside ``out`` (the only test that also holds for
    root and read-only file systems), and for an existing ``out``, open it to append."""
    import os
    import tempfile

    try:
        fd, probe = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
        if out.exists():
            out.open("ab").close()
    except OSError as err:
        raise CliError(f"{flag} {out}: cannot write there ({err.strerror})") from None


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise CliError(f"--seed must be >= 0, got {seed}")


def _cmd_replay(args: argparse.Namespace) -> int:
    from .closed_loop import PREDICTIONS, replay
    from .closed_loop.loop import check_tick

    if args.predict not in PREDICTIONS:
        raise CliError(f"--predict {args.predict}: must be one of {', '.join(PREDICTIONS)}")
    try:
        tick = float(args.tick)
    except ValueError:
        raise CliError(f"--tick {args.tick}: not a number of seconds") from None
    _check_seed(args.seed)
    out = None
    if args.record:
        out = _check_output(args.record, "--record", args.force)
        if out.suffix.lower() != ".rrd":
            raise CliError(f"--record {out}: a rerun recording must end in .rrd")
    sc = load_with_overrides(args)
    refused = check_tick(tick, sc.params.dt, sc.params.horizon)
    if refused:
        raise CliError(f"--{refused}")
    progress = TickProgress(sc.params.horizon)
    try:
        res = replay(sc, tick, args.predict, args.seed, callback=progress)
    finally:
        progress.done()
    with still_working("optimizing the open-loop oracle to compare with"):
        res.comparison()
    if out is not None:
        from .recording import record

        record(res.evaluation, out, replay=res, overwrite=args.force)
    if args.format == "json":
        json.dump(res.to_dict(), sys.stdout, indent=1)
        print()
    else:
        print(format_replay(res))
        if out is not None:
            print(f"wrote {out}  (open it with: rerun {out})")
    return 0


class TickProgress(SwarmProgress):
    """A progress line on stderr for a replay that runs longer than ``after`` s."""

    def __init__(self, horizon: float, **kw: Any):
        super().__init__(0, **kw)
        self.horizon = horizon

    def __call__(self, tick) -> None:
        now = time.perf_counter() - self.start
        if now < self.after or now - self.last < self.every:
            return
        self.last, self.shown = now, True
        end = "\r" if self.stream.isatty() else "\n"
        self.stream.write(
            f"replay: tick {tick.index + 1} at t = {tick.t:.1f} s (the loop ends at the goal "
            f"or after {self.horizon:g} s), {now:.0f} s{end}"
        )
        self.stream.flush()


def format_replay(res) -> str:
    """The table of ``trajeval-viz replay``: every tick, the comparison, the summary."""
    from .closed_loop.predict import PREDICTION_NAMES

    sc = res.scenario
    lines = [
        f"scenario {sc.name}  ego {sc.ego}  prediction {res.prediction} "
        f"({PREDICTION_NAMES[res.prediction]})  tick {res.tick:g} s  seed {res.seed}",
        "",
        f"{'t (s)':>6}  {'plan arrives':>12}  {'max Int':>8}  {'worst FDE (m)':>13}  "
        f"{'ms':>5}  decision against the predictions",
    ]
    for tk in res.ticks:
        fde = [e.fde for e in tk.errors.values() if e.fde is not None]
        lines.append(
            f"{tk.t:6.1f}  {_num(tk.arrival, 2):>12}  {_num(tk.decision.max_int):>8}  "
            f"{_num(max(fde) if fde else None, 2):>13}  {1e3 * tk.wall_time_s:5.0f}  "
            f"{tk.decision.sentence()}"
        )
    cmp = res.comparison()
    names = {"closed_loop": "closed loop", "oracle": "oracle", "log": "log"}
    lines += ["", f"{'':>12} {'arrival (s)':>12} {'max Int':>9} {'contact':>8}  decision"]
    for key, row in cmp.items():
        lines.append(
            f"{names[key]:>12} {_num(row['arrival'], 2):>12} {_num(row['max_int']):>9} "
            f"{'yes' if row['contact'] else 'no':>8}  {row['decision']}"
        )
    lines += [
        "",
        "oracle: optimize() with the whole log known; log: the logged ego track; max Int "
        "and contact against the logged opponents",
        "",
        res.describe(),
    ]
    return "\n".join(lines)


def _cmd_record(args: argparse.Namespace) -> int:
    from .recording import record

    out = _check_output(args.output, "--output", args.force)
    if out.suffix.lower() != ".rrd":
        raise CliError(f"--output {out}: a rerun recording must end in .rrd")
    if args.optimize:
        _check_seed(args.seed)
    sc = load_with_overrides(args)
    if args.optimize:
        res = _run_swarm(sc, seed=args.seed)
        _warn_noise(res.before)
        record(res.after, out, optimization=res, overwrite=args.force)
        print(f"optimizer {res.stopped()}")
        _warn_goal(res)
    else:
        ev = _evaluate_noting(sc)
        _warn_noise(ev)
        record(ev, out, overwrite=args.force)
    print(f"wrote {out}  (open it with: rerun {out}; headless: rerun --web-viewer {out})")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from . import export as ex

    try:  # every check before the scenario is read
        suffix = ex.check_format(args.out)
        ex.check_fps(args.fps, suffix)
        size = ex.parse_size(args.size) if args.size else None
        ex.check_output(args.out, args.force)
        _check_seed(args.seed)
        if args.track not in ex.TRACKS:
            raise ex.ExportError(f"--track {args.track}: not one of {', '.join(ex.TRACKS)}")
        own: list = []
        sc = load_with_overrides(args, keep=own)
        for i, other in enumerate(args.against or ()):
            sc.agent(other, f"--against[{i}]")
        if args.track == "original":  # the others' tracks are known only once computed
            ex.clip_times(sc.agent(sc.ego).t, args.t_from, args.t_to, args.fps)
        swarm = lambda s: _run_swarm(s, seed=args.seed)  # noqa: E731
        clip = ex.track_clip(sc, args.track, args.against, swarm, base_params=own[0])
        with still_working(f"writing {args.out}"):
            out = ex.write(
                clip,
                args.out,
                t_from=args.t_from,
                t_to=args.t_to,
                fps=args.fps,
                size=size,
                overwrite=args.force,
            )
    except ex.ExportError as err:
        raise CliError(str(err)) from None
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def _cmd_app(args: argparse.Namespace) -> int:
    from .scenario import load_scenario
    from .scenario.load import bundled

    if not 0 <= args.port <= 65535:
        raise CliError(f"--port must be in 0..65535 (0: any free port), got {args.port}")
    path = args.scenario or _default_scenario()
    options = {} if args.choice is None else {"scenario": args.choice}
    sc = load_scenario(path, **options)  # a bad file: one line, before any server starts
    if args.ego is not None:
        sc.agent(args.ego, "--ego")
    for i, other in enumerate(args.against or ()):
        sc.agent(other, f"--against[{i}]")
    if args.time is not None:
        _check_time(args.time, sc.agent(args.ego or sc.ego).t)
    check_listen(args.host, args.port)
    try:
        from trajeval_viz_app import run
    except ImportError as err:
        raise CliError(
            f"the debugger UI is not installed ({err}); reinstall trajeval-viz"
        ) from None
    path = bundled(path) or path
    try:
        run(
            path,
            host=args.host,
            port=args.port,
            ego=args.ego,
            against=args.against,
            at=args.time,
            options=options,
        )
    except OSError as err:  # the port taken between the check and the start
        raise CliError(f"--port: {err}") from None
    return 0


def _check_time(at: float, t) -> None:
    """--time must be a finite time within the ego's track ``t`` (s)."""
    t0, t1 = float(t[0]), float(t[-1])
    if not math.isfinite(at):
        raise CliError(f"--time {at:g}: not a finite time")
    if not t0 <= at <= t1:
        raise CliError(f"--time {at:g}: outside the ego's track, {t0:g}..{t1:g} s")


def check_listen(host: str, port: int) -> None:
    """Resolve ``host`` and bind ``port`` on it once, so a bad address or a port in
    use is a one-line error before the server starts (a busy port is refused, not
    moved). Numeric addresses are never looked up by name."""
    import errno
    import ipaddress
    import socket

    if host.replace(".", "").isdigit():
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            raise CliError(f"--host {host}: not a valid IPv4 address") from None
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except (socket.gaierror, UnicodeError) as err:
        raise CliError(f"--host {host}: cannot resolve it ({err})") from None
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server does
        try:
            probe.bind(address)
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                raise CliError(
                    f"--port {port}: already in use on {host}; choose another (0: any free port)"
                ) from None
            raise CliError(f"--host {host}: cannot listen on it ({err.strerror})") from None


def _cmd_batch(args: argparse.Namespace) -> int:
    from .batch import BatchError, TextProgress, run_batch
    from .scenario import Params

    changes = overrides(args)
    Params().updated("--set", **changes)  # validate before any worker starts
    most = max_workers()
    if not 1 <= args.workers <= most:
        raise CliError(f"--workers must be in 1..{most} (4 per CPU), got {args.workers}")
    _check_output(args.out, "--out", force=False, resumable=True)
    start = time.perf_counter()
    try:
        counts = run_batch(
            args.inputs,
            args.out,
            ego=args.ego,
            changes=changes,
            types=args.types,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=TextProgress(),
        )
    except BatchError as err:
        raise CliError(str(err)) from None
    retried = f", {counts['retried']} failed before and tried again" if counts["retried"] else ""
    nothing = f", {counts['nothing']} with nothing to evaluate" if counts["nothing"] else ""
    print(
        f"{counts['scenarios']} scenarios ({counts['skipped']} already in {args.out}{retried}), "
        f"{counts['rows']} rows written, {counts['errors']} error rows{nothing}, "
        f"{time.perf_counter() - start:.1f} s"
    )
    ran = counts["scenarios"] - counts["skipped"]
    if ran and counts["failed"] == ran:
        raise CliError(f"all {ran} scenarios failed; the error column of {args.out} says why")
    return 0


def max_workers() -> int:
    """The most local worker processes a batch may start: 4 per CPU."""
    import os

    return 4 * (os.cpu_count() or 1)


def _cmd_top(args: argparse.Namespace) -> int:
    from .batch import app_command, time_of, top

    if args.n < 1:
        raise CliError("-n must be >= 1")
    rows = top(args.results, by=args.by, n=args.n)
    print(f"{'#':>3} {args.by:>11} {'t (s)':>7} {'ego':>10} {'other':>10}  scenario / open with")
    for i, r in enumerate(rows, 1):
        t = r.get(time_of(args.by))
        print(
            f"{i:>3} {_num(r[args.by]):>11} {_num(t, 1):>7} {str(r['ego']):>10} "
            f"{str(r['other']):>10}  {r['scenario']}\n{'':>45}{app_command(r, args.by)}"
        )
    if not rows:
        print("(no rows)")
    return _export_top(args, rows) if args.export else 0


def _export_top(args: argparse.Namespace, rows: list[dict[str, Any]]) -> int:
    """top --export: the clips, here or on --scheduler's workers; 1 if any failed."""
    from .batch import BatchError, connect
    from .export import ExportError
    from .export.bulk import export_rows

    try:
        client = connect(args.scheduler) if args.scheduler else None
    except BatchError as err:
        raise CliError(str(err)) from None
    try:
        with still_working(f"writing {len(rows)} clips into {args.export}"):
            done = export_rows(
                rows, args.export, window=args.window, client=client, overwrite=args.force
            )
    except ExportError as err:
        raise CliError(str(err)) from None
    finally:
        if client is not None:
            client.close()
    for path, why in done:
        print(f"{'wrote' if why is None else 'FAILED'} {path}" + (f": {why}" if why else ""))
    return 1 if any(why for _, why in done) else 0


def write_csv_rows(ev, stream) -> None:
    """``evaluate --format csv``: the batch columns, one row per pair (one row with
    ``other`` empty when the ego has no opponent, as in a batch)."""
    from .batch import COLUMNS, nothing_row, pair_rows

    writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")
    writer.writeheader()
    name = ev.scenario.name
    writer.writerows(pair_rows(ev, name) or [nothing_row(ev, name)])


def _num(v: float | None, digits: int = 3) -> str:
    if v is None:
        return "-"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if abs(v) >= 1e6:
        return f"{v:.3e}"
    return f"{v:.{digits}f}"


def format_table(ev) -> str:
    """The human-readable report: one row per pair, then the ego's criteria."""
    p = ev.params
    lines = [
        f"scenario {ev.scenario.label}  ego {ev.ego}  method {p.method} (N={p.samples})  "
        f"ttc_th {p.ttc_th} s  d_safe {p.d_safe} m",
        "",
    ]
    kind = max([4] + [len(pr.other_type) for pr in ev.pairs])  # the type column's width
    header = (
        f"{'other':>16} {'type':<{kind}} {'max Int':>11} {'at t (s)':>9} {'min gap (m)':>12} "
        f"{'overlap (s)':>12} {'C_safe':>11}"
    )
    cont = p.continuous  # continuous=true: the exact Int between samples, and missed contacts
    if cont:
        header += f" {'sup Int':>11} {'contact (s)':>11} {'missed':>6}"
    shown = [m for m in MEASURES if p.measures]  # the surrogate safety measures' columns
    heads = [f"{m.label} ({m.unit})" for m in shown]
    header += "".join(f" {h:>{max(len(h), 9)}}" for h in heads)
    lines += [header, "-" * len(header)]
    for pr in sorted(ev.pairs, key=lambda r: -1e300 if r.max_int is None else -r.max_int):
        row = (
            f"{pr.other:>16} {pr.other_type:<{kind}} {_num(pr.max_int):>11} "
            f"{_num(pr.t_max_int, 1):>9} "
            f"{_num(pr.min_gap):>12} {pr.overlap_s:>12.1f} {_num(pr.c_safe):>11}"
        )
        if cont:
            missed = "MISSED" if pr.missed_contact else "-"
            row += f" {_num(pr.sup_int):>11} {_num(pr.first_contact_t):>11} {missed:>6}"
        row += "".join(
            f" {_num(pr.summary.get(m.key)):>{max(len(h), 9)}}"
            for m, h in zip(shown, heads, strict=True)
        )
        lines.append(row)
    if not ev.pairs:
        lines.append(f"{'(no opponents)':>16}")
    jl, jt = abs(ev.j_long).max(), abs(ev.j_lat).max()
    o = ev.objective
    lines += [
        "",
        f"ego comfort   max|j_long| {jl:.3f} m/s^3  C_longi {ev.c_longi:+.3f}   "
        f"max|j_lat| {jt:.3f} m/s^3  C_lat {ev.c_lat:+.3f}   (tau {p.tau_long}/{p.tau_lat})",
        f"efficiency    T_global {ev.t_global:.2f} s",
        f"safety        C_safe {_num(ev.c_safe)}"
        + (f"  (worst: {ev.worst.other} at t = {ev.worst.t_max_int:.1f} s)" if ev.worst else ""),
        f"objective     Q {_num(ev.q)} = w1*T {_num(float(o.time_term))} + w2*C_safe "
        f"{_num(float(o.safety_term))} + psi(C_longi) {_num(float(o.longi_penalty))} + "
        f"psi(C_lat) {_num(float(o.lat_penalty))}",
        "",
        *legend(ev),
        "",
        f"why: {ev.explain()}",
    ]
    return "\n".join(lines)


def legend(ev) -> list[str]:
    """The key to the table: Int's sign and units, min gap, and why C_safe can be huge."""
    from .safety.shaping import _MAX_EXPONENT, beta

    b = ev.params.beta
    pad = " " * 14

    def shaped(area: float) -> str:
        return _num(float(beta(area, b.M, b.p, b.alpha)), 0)

    lines = [
        "key           Int: the zones' overlap in m^2 when > 0, minus their gap in m when < 0",
        f"{pad}min gap: the gap at the closest, 0 once the zones overlap",
        f"{pad}C_safe = beta(max Int): M exp(p Int / M) for an overlap (M {b.M:g}, p {b.p:g}), "
        "exponential by design:",
        f"{pad}1 m^2 gives {shaped(1.0)}, 10 m^2 {shaped(10.0)}, saturating at "
        f"{b.M * math.exp(_MAX_EXPONENT):.1e}; below M for a gap",
    ]
    worst = ev.worst
    if worst is not None and worst.max_int > 0:
        a = worst.max_int
        how = (
            f"{b.M:g} exp({b.p:g} x {a:.4g} / {b.M:g})"
            if b.p * a / b.M <= _MAX_EXPONENT
            else "saturated"
        )
        lines.append(
            f"{pad}here {_num(worst.c_safe)} = {how}: {worst.other}'s overlap of {a:.4g} m^2"
        )
    return lines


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

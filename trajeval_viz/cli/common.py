"""What the subcommands share: the scenario and parameter options, loading
with their overrides, the checks made before any work starts, progress lines
on stderr and number formatting."""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..optimization import OptimizationResult

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C


class CliError(Exception):
    """A one-line user error (exit code 2)."""


def default_scenario() -> str:
    from ..data import DEFAULT_SCENARIO

    return str(DEFAULT_SCENARIO)


def scenario_options(p: argparse.ArgumentParser) -> None:
    """The scenario and its parameters: the file, --ego, --scenario, --types, --set
    and --method (what :func:`load_with_overrides` reads)."""
    from ..scenario.names import HELP

    scenario_argument(p, f"scenario file: {HELP}; default: the bundled intersection_yield.json")
    p.add_argument(
        "--ego", help="ego agent id (Argoverse 2: also 'focal'); default: the scenario's"
    )
    choice_option(p)
    types_option(p)
    override_options(p)


def scenario_argument(p: argparse.ArgumentParser, text: str) -> None:
    """The optional scenario file, with the help ``text``."""
    p.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO", help=text)


def choice_option(p: argparse.ArgumentParser) -> None:
    """--scenario: which scenario of a file that holds several."""
    p.add_argument(
        "--scenario",
        dest="choice",
        metavar="ID",
        help="which scenario of a Waymo tfrecord that holds several: its scenario id or "
        "record index (default: the first)",
    )


def against_option(
    p: argparse.ArgumentParser, text: str = "opponents (default: all others)"
) -> None:
    """--against ID...: the opponents, with the help ``text`` (checked by
    :func:`check_against`)."""
    p.add_argument("--against", nargs="+", metavar="ID", help=text)


def seed_option(p: argparse.ArgumentParser, what: str = "random seed") -> None:
    """--seed, checked by :func:`check_seed`."""
    p.add_argument("--seed", type=int, default=0, help=f"{what}, >= 0 (default 0)")


def types_option(p: argparse.ArgumentParser) -> None:
    """--types TYPE,...: the opponents' agent types."""
    from ..scenario.footprints import KNOWN_TYPES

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


def override_options(p: argparse.ArgumentParser) -> None:
    """--set KEY=VALUE and --method: the parameter changes (:func:`overrides`)."""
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


def overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The parameter changes of --set and --method."""
    from ..scenario import parse_assignments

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
    from ..scenario import load_scenario

    changes = overrides(args)
    path = args.scenario or default_scenario()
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


def check_against(sc, against: list[str] | None) -> None:
    """Every --against id is an agent of ``sc`` (the error names the option's index)."""
    for i, other in enumerate(against or ()):
        sc.agent(other, f"--against[{i}]")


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


def evaluate_noting(sc, others: list[str] | None = None):
    """evaluate() with a still-working line on stderr when it takes a while."""
    from ..evaluation import evaluate

    p = sc.params
    n = len(others) if others else len(sc.opponents())
    if p.smoothing == "savgol":  # its import (0.7 s, seconds on a loaded machine) is not work
        import scipy.signal  # noqa: F401
    with still_working(f"evaluating {sc.ego} against {n} agents ({p.method}, N = {p.samples})"):
        return evaluate(sc, others=others)


def warn_noise(ev) -> str | None:
    """The jerk-noise warning of ``ev`` (moments.jerk_noise_warning) on stderr; returned."""
    from ..moments import jerk_noise_warning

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

    def __call__(self, step) -> None:
        """Write the line of ``step`` (an iteration of the swarm) when one is due."""
        now = time.perf_counter() - self.start
        if now < self.after or now - self.last < self.every:
            return
        self.last, self.shown = now, True
        end = "\r" if self.stream.isatty() else "\n"
        self.stream.write(f"{self.line(step)}, {now:.0f} s{end}")
        self.stream.flush()

    def line(self, it) -> str:
        """The progress line of swarm iteration ``it``, before its elapsed time."""
        return f"optimize: iteration {it.index}/{self.budget}, best Q {it.best_value:.4g}"

    def done(self) -> None:
        """End the line rewritten in place, if one was shown."""
        if self.shown and self.stream.isatty():
            self.stream.write("\n")


def check_swarm(particles: int, iterations: int, steps: int = 0) -> None:
    """--particles and --iterations within the swarm's budget (``steps``: the
    scenario's planning steps, once known)."""
    from ..optimization.optimize import budget_problem

    problem = budget_problem(particles, iterations, steps)
    if problem:
        raise CliError(f"--{problem}")


def run_swarm(sc, **settings: Any) -> OptimizationResult:
    """optimize() with a progress line on stderr when it takes a while."""
    from ..optimization import optimize

    progress = SwarmProgress(settings.get("iterations", optimize.__kwdefaults__["iterations"]))
    try:
        return optimize(sc, callback=progress, **settings)
    finally:
        progress.done()


def warn_goal(res: OptimizationResult) -> None:
    """The run's warnings on stderr: a plan worse than the original, a goal not reached."""
    for warning in (res.worse_warning(), res.goal_warning()):
        if warning:
            print(f"trajeval-viz: warning: {warning}", file=sys.stderr)


def check_output(path: str, flag: str, force: bool, resumable: bool = False) -> Path:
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


def check_seed(seed: int) -> None:
    """--seed must be >= 0."""
    if seed < 0:
        raise CliError(f"--seed must be >= 0, got {seed}")


def num(v: float | None, digits: int = 3) -> str:
    """A number of the command line's tables: ``digits`` decimals, 4 significant
    digits from 1e6 on, ``inf``, and ``-`` for None."""
    if v is None:
        return "-"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if abs(v) >= 1e6:
        return f"{v:.3e}"
    return f"{v:.{digits}f}"

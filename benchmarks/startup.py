"""Command-line start-up: whole-process wall time of ``trajeval-viz --help`` and
``trajeval-viz evaluate`` (the bundled scenario) against ``python -c pass``,
medians of several runs measured in the same session (targets: 0.3 s and 0.5 s).

    python benchmarks/startup.py [--repeat 9] [--python PYTHON] [--pythonpath DIR]

``--pythonpath`` measures another source tree of the package (e.g. an older
commit exported with ``git archive``) with the same interpreter.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

# the console script's own entry point, run by the interpreter under test
ENTRY = "import sys; from trajeval_viz.cli import main; sys.exit(main(sys.argv[1:]))"
CASES = {
    "python -c pass (baseline)": (["-c", "pass"], None),
    "trajeval-viz --help": (["-c", ENTRY, "--help"], 0.3),
    "trajeval-viz evaluate": (["-c", ENTRY, "evaluate"], 0.5),
}


def wall_time(cmd: list[str], env: dict[str, str]) -> float:
    """Seconds from spawning ``cmd`` to its exit (output discarded); fails loudly."""
    start = time.perf_counter()
    # run outside the checkout, so the current directory does not shadow --pythonpath
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env, cwd=tempfile.gettempdir())
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=9, help="runs per case (default 9)")
    parser.add_argument("--python", default=sys.executable, help="interpreter (default: this)")
    parser.add_argument("--pythonpath", help="source tree to import trajeval_viz from")
    args = parser.parse_args()
    env = {**os.environ, **({"PYTHONPATH": args.pythonpath} if args.pythonpath else {})}
    times = {name: [] for name in CASES}
    for _ in range(args.repeat):  # interleaved, so a busy moment hits every case alike
        for name, (argv, _target) in CASES.items():
            times[name].append(wall_time([args.python, *argv], env))
    base = statistics.median(times["python -c pass (baseline)"])
    print(f"{'case':<28} {'median (s)':>10} {'min (s)':>8} {'- baseline':>10} {'target':>7}")
    for name, (_argv, target) in CASES.items():
        med = statistics.median(times[name])
        goal = f"{target:.1f}" if target else ""
        print(f"{name:<28} {med:>10.3f} {min(times[name]):>8.3f} {med - base:>10.3f} {goal:>7}")


if __name__ == "__main__":
    main()

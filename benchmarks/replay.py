"""The closed loop's cost (closed_loop/loop.py), against cold optimizations in one run.

Bundled scenario, 0.5 s ticks, cv: a whole replay (the loop, without the
open-loop optimum it is compared with, which costs one more cold run when first asked
for) against the cold default optimization (40 particles x 60 iterations),
measured alternately; target: replay <= 8 cold runs (medians). Argoverse 2
(the reference scenario, its ego AV): the median time of a warm tick (every
tick but the first, a cold run); target <= 150 ms. Wall and CPU time of this
process are both printed: on the shared 2-core machine the wall time grows
with the load (printed first), the CPU time much less.

    python benchmarks/replay.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import trajeval_viz.data
from common import require_av2

import trajeval_viz as tv


def timed(fn):
    """fn's result, wall time and CPU time of this process (s)."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def per_tick(scenario) -> tuple[tv.Replay, list[float], list[float]]:
    """A replay and the wall and CPU time (s) of each of its ticks."""
    stamps = [(time.perf_counter(), time.process_time())]
    r = tv.replay(
        scenario, callback=lambda tick: stamps.append((time.perf_counter(), time.process_time()))
    )
    wall = [b[0] - a[0] for a, b in zip(stamps, stamps[1:], strict=False)]
    cpu = [b[1] - a[1] for a, b in zip(stamps, stamps[1:], strict=False)]
    return r, wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="alternate measurements (3)")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    tv.optimize(sc)  # warm the imports and caches
    cold, whole = [], []
    for _ in range(args.rounds):
        cold.append(timed(lambda: tv.optimize(sc))[1:])
        r, *t = timed(lambda: tv.replay(sc))
        whole.append(t)
    for k, what in ((0, "wall"), (1, "CPU")):
        cm = statistics.median(c[k] for c in cold)
        rm = statistics.median(w[k] for w in whole)
        print(
            f"bundled, {what}: replay {rm:.2f} s ({len(r.ticks)} ticks), cold optimize "
            f"{cm:.3f} s (medians of {args.rounds}); replay / cold = {rm / cm:.2f} (target <= 8)"
        )
    print(f"  {r.describe()}")
    av2 = tv.load_scenario(require_av2())
    wall, cpu = [], []
    for _ in range(args.rounds):
        ra, w, c = per_tick(av2)
        wall += w[1:]  # the first tick is a cold run: reported apart
        cpu += c[1:]
    print(
        f"Argoverse 2: {len(ra.ticks)} ticks, {len(ra.ticks[0].predictions)} opponents seen at "
        f"the first; per warm tick (median) {1e3 * statistics.median(wall):.0f} ms wall, "
        f"{1e3 * statistics.median(cpu):.0f} ms CPU (target <= 150); the first (cold) "
        f"{1e3 * w[0]:.0f} ms wall, {1e3 * c[0]:.0f} ms CPU"
    )
    print(f"  {ra.describe()}")


if __name__ == "__main__":
    main()

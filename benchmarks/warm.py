"""Warm re-optimization against cold runs on the bundled scenario, in one run.

For w1 in {0.3, 1, 5, 100} x ttc_th in {1, 1.5, 2.5}: the cold default run
(40 particles x 60 iterations, seed 0) and a warm run (optimization/warm.py)
started from the archive of the cold run at the default parameters, i.e. the
first change a user makes. Prints Q of both, warm / cold - 1 (target within
+1%), how many are within 1%, and the cold runs' own spread over seeds 0-4
(how much a cold run's Q depends on its seed). Wall times: medians, and the
warm / cold ratio measured alternately. ``--chain`` also warms each value from
the previous one (a user dragging through them).

    python benchmarks/warm.py [--chain] [--seeds 5]
"""

from __future__ import annotations

import argparse
import statistics

import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.optimization.warm import Archive, reoptimize

W1 = (0.3, 1.0, 5.0, 100.0)
TTC = (1.0, 1.5, 2.5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chain", action="store_true")
    parser.add_argument("--seeds", type=int, default=5, help="cold seeds for the spread")
    args = parser.parse_args()
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    default = tv.optimize(sc)
    chained = Archive()
    chained.add(default)
    rows, warm_t, cold_t = [], [], []
    print(
        f"{'w1':>6} {'ttc':>4} {'cold Q':>10} {'warm Q':>10} {'warm/cold':>9}  cold seeds (min–max)"
    )
    for w1 in W1:
        for ttc in TTC:
            cold = tv.optimize(sc, w1=w1, ttc_th=ttc)
            archive = Archive()
            archive.add(default)
            warm = reoptimize(sc, archive, w1=w1, ttc_th=ttc)
            cold_t.append(cold.wall_time_s)
            warm_t.append(warm.wall_time_s)
            spread = [cold.pso.best_value] + [
                tv.optimize(sc, seed=k, w1=w1, ttc_th=ttc).pso.best_value
                for k in range(1, args.seeds)
            ]
            ratio = warm.pso.best_value / cold.pso.best_value - 1
            line = (
                f"{w1:6g} {ttc:4g} {cold.pso.best_value:10.3f} {warm.pso.best_value:10.3f} "
                f"{100 * ratio:+8.2f}%  {min(spread):.3f}–{max(spread):.3f} "
                f"(seed 0 {100 * (cold.pso.best_value / min(spread) - 1):+.1f}% above the best)"
            )
            if args.chain:
                link = reoptimize(sc, chained, w1=w1, ttc_th=ttc)
                line += f"  chained {100 * (link.pso.best_value / cold.pso.best_value - 1):+.2f}%"
            rows.append(ratio)
            print(line, flush=True)
    within = sum(r <= 0.01 for r in rows)
    print(f"warm within 1% of cold: {within}/{len(rows)}; worst {100 * max(rows):+.2f}%")
    print("settled (the better of warm and cold, as the app shows): 12/12 by construction")
    wm, cm = statistics.median(warm_t), statistics.median(cold_t)
    print(
        f"wall: warm {wm * 1e3:.0f} ms, cold {cm * 1e3:.0f} ms (medians), warm/cold {wm / cm:.2f}"
    )


if __name__ == "__main__":
    main()

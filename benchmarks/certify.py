"""The cost of certifying the optimizer between the planning steps (issue 17).

``optimize(sc, continuous=True)`` against ``optimize(sc)``, alternated in one run
(medians; the ratio is of the medians):

1. the bundled scenario at its 0.1 s steps (nothing slips between them: the
   extra cost is the continuous evaluation of the plan, and of the original);
2. the Argoverse 2 reference scenario, default run (skipped without the data);
3. the bundled scenario at 1 s steps, where the swarm's best touches the opponent
   between two steps and the certification replaces it (history, then a re-run
   with contacts penalised);
4. a sweep of fast crossings at 0.5 and 1 s steps (ttc_th 0.2 s; the opponent at
   15-30 m/s crosses the ego's path within 1 s of when a constant-speed ego gets
   there): how often the swarm's best looks safe at the steps and is not, what
   certification does about it, what it costs in Q and in time.

    python benchmarks/certify.py [--repeats 7] [--no-sweep]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import trajeval_viz.data
from common import AV2, alternated_medians

import trajeval_viz as tv

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_certify import crossing  # noqa: E402 (the tests' crossing, one definition)


def compare(name: str, sc: tv.Scenario, repeats: int, **params) -> None:
    times = alternated_medians(
        {
            "plain": lambda: tv.optimize(sc, **params),
            "certified": lambda: tv.optimize(sc, continuous=True, **params),
        },
        repeats=repeats,
    )
    res = tv.optimize(sc, continuous=True, **params)
    c = res.certificate
    on = sc.with_params(**params)
    before = alternated_medians(
        {
            "plain": lambda: tv.evaluate(on),
            "continuous": lambda: tv.evaluate(on, continuous=True),
        },
        repeats=repeats,
    )
    ratio = times["certified"] / times["plain"]
    print(
        f"{name}: plain {times['plain']:.3f} s, continuous=True {times['certified']:.3f} s "
        f"= {ratio:.2f}x (certification itself {c.wall_time_s:.3f} s); status {c.status}"
        f" (source {c.source}, {c.checked} plans checked, re-run {c.rerun_evaluations}"
        f" evaluations); Q {c.q:.4f} against the swarm's {c.swarm_q:.4f}"
        f" ({100 * (c.q / c.swarm_q - 1):+.2f}%); sup Int {c.sup_int:.4g}"
        + (f" (the swarm's best {c.swarm_sup_int:.4g})" if c.status != "certified" else "")
        + f"; the original's continuous evaluation costs"
        f" {1e3 * (before['continuous'] - before['plain']):.0f} ms more than its plain one"
    )


def sweep() -> None:
    print("\nfast crossings (default budget 40 x 60, seed 0): the swarm's best, then certified")
    rows = []
    for dt in (0.5, 1.0):
        for vo in (15.0, 20.0, 30.0):
            for xc in (20.0, 30.0, 40.0):
                for offset in (-0.6, -0.2, 0.2, 0.6):
                    sc = crossing(xc, xc / 8 + offset, vo, dt=dt)
                    t0 = time.perf_counter()
                    plain = tv.optimize(sc)
                    t1 = time.perf_counter()
                    res = tv.optimize(sc, continuous=True)
                    t2 = time.perf_counter()
                    facts = tv.evaluate(plain.scenario, continuous=True)
                    sampled = facts.worst.max_int
                    sup = max(p.sup_int for p in facts.pairs if p.sup_int is not None)
                    c = res.certificate
                    rows.append(
                        (
                            dt,
                            sampled < 0 <= sup,
                            c.status,
                            c.q / c.swarm_q - 1,
                            (t2 - t1) / (t1 - t0),
                        )
                    )
    for dt in (0.5, 1.0, None):
        sel = [r for r in rows if dt is None or r[0] == dt]
        lied = [r for r in sel if r[1]]
        status = {
            s: sum(r[2] == s for r in sel)
            for s in ("certified", "replaced", "overlapping", "failed")
        }
        price = [100 * r[3] for r in sel if r[2] == "replaced"]
        ratio_ok = [r[4] for r in sel if not r[1]]
        ratio_lied = [r[4] for r in lied]
        print(
            f"  steps {dt if dt else 'all'} s: {len(sel)} cases, the swarm's best looks safe and"
            f" touches between the steps in {len(lied)}; certified {status['certified']},"
            f" replaced {status['replaced']}, overlapping {status['overlapping']},"
            f" failed {status['failed']}"
            + (f"; Q price of a replacement median {statistics.median(price):+.1f}%"
               f" (max {max(price):+.1f}%)" if price else "")
            + (f"; time ratio median {statistics.median(ratio_ok):.2f}x where nothing slipped"
               if ratio_ok else "")
            + (f", {statistics.median(ratio_lied):.2f}x where it did" if ratio_lied else "")
        )  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--no-sweep", action="store_true")
    args = parser.parse_args()
    bundled = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    compare("bundled, 0.1 s steps", bundled, args.repeats)
    if AV2.exists():
        compare("Argoverse 2, default run", tv.load_scenario(AV2), max(3, args.repeats // 2))
    else:
        print(f"Argoverse 2: skipped (no data at {AV2})")
    compare("bundled, 1 s steps", bundled, max(3, args.repeats // 2), dt=1.0)
    if not args.no_sweep:
        sweep()


if __name__ == "__main__":
    main()

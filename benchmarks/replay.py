"""The closed loop's cost (closed_loop/loop.py), against cold optimizations in one run.

Bundled scenario, 0.5 s ticks, cv: a whole replay (the loop, without the
oracle it is compared with, which costs one more cold run when first asked
for) against the cold default optimization (40 particles x 60 iterations),
measured alternately; target: replay <= 8 cold runs (medians). Argoverse 2
(the reference scenario, its ego AV): the median wall time per tick; target
<= 150 ms. Also the replays' arrival against the oracle's.

    python benchmarks/replay.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import trajeval_viz.data
from common import require_av2

import trajeval_viz as tv


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="alternate measurements (3)")
    args = parser.parse_args()
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    tv.optimize(sc)  # warm the imports and caches
    cold_t, replay_t = [], []
    for _ in range(args.rounds):
        _, c = timed(lambda: tv.optimize(sc))
        r, w = timed(lambda: tv.replay(sc))
        cold_t.append(c)
        replay_t.append(w)
    cm, rm = statistics.median(cold_t), statistics.median(replay_t)
    print(
        f"bundled: replay {rm:.2f} s ({len(r.ticks)} ticks, {1e3 * rm / len(r.ticks):.0f} ms "
        f"each), cold optimize {cm:.3f} s (medians of {args.rounds}); replay / cold = "
        f"{rm / cm:.2f} (target <= 8)"
    )
    print(f"  {r.describe()}")
    av2 = tv.load_scenario(require_av2())
    per_tick = []
    for _ in range(args.rounds):
        ra = tv.replay(av2)
        per_tick += [tk.wall_time_s for tk in ra.ticks]
    first = [tk.wall_time_s for tk in ra.ticks[:1]]
    print(
        f"Argoverse 2: {len(ra.ticks)} ticks, {len(ra.ticks[0].predictions)} opponents seen at "
        f"the first; median per tick {1e3 * statistics.median(per_tick):.0f} ms (target <= 150), "
        f"the first (cold) {1e3 * first[0]:.0f} ms"
    )
    print(f"  {ra.describe()}")


if __name__ == "__main__":
    main()

"""Debugger responsiveness, server side (no browser), medians.

1. A parameter change on the default scenario recomputes everything and pushes
   the update (target <= 50 ms; <= 80 ms on Argoverse 2), against the bare
   ``evaluate()`` call it needs, in the same run: the ratio is what the UI adds.
   A time-slider move (no recompute; target <= 10 ms).
2. Live re-optimization (auto on): from a change of w1 or TTC to the new
   optimized track shown (the warm run; target <= 150 ms bundled, <= 400 ms on
   Argoverse 2), to the settled result (warm, then cold), and the sweep of 12
   values behind it (target <= 2 s); time-slider moves while the sweep runs
   (target <= 10 ms), against moves with nothing running.

    CI=1 python benchmarks/app.py [--changes 8]
"""

from __future__ import annotations

import argparse
import statistics
import time

import trajeval_viz.data
from common import AV2
from trajeval_viz_app import DebuggerApp, Session

import trajeval_viz as tv

# the live changes: (control, value), cycled
LIVE_CHANGES = (("w1", 5.0), ("ttc", 2.5), ("w1", 100.0), ("ttc", 1.0), ("w1", 0.3), ("ttc", 1.5))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=8, help="live changes per scenario")
    args = parser.parse_args()
    for path in (trajeval_viz.data.DEFAULT_SCENARIO, AV2):
        if path.exists():
            print(f"--- {path.name}")
            measure(path)
            measure_live(path, args.changes)


def ms(values) -> str:
    """'  123 ms (range 100–150)': the median and range of seconds, in ms."""
    low, high = 1e3 * min(values), 1e3 * max(values)
    return f"{1e3 * statistics.median(values):6.0f} ms (range {low:.0f}–{high:.0f})"


def measure(path) -> None:
    app = DebuggerApp(Session.open(path), host="127.0.0.1", port=0, auto_reoptimize=False)
    try:
        change, move, bare = [], [], []
        for i in range(21):
            start = time.perf_counter()
            app.params.ttc.value = 1.0 + 0.1 * (i % 20)  # runs the callback: recompute + push
            change.append(time.perf_counter() - start)
            start = time.perf_counter()
            app.readout.slider.value = float(app.s.t[(7 * i) % app.s.t.size])
            move.append(time.perf_counter() - start)
            start = time.perf_counter()
            tv.evaluate(app.s.scenario, **app.s.changes)
            bare.append(time.perf_counter() - start)
        c, m, b = (1e3 * statistics.median(v) for v in (change, move, bare))
        print(f"parameter change (recompute + push): {c:6.1f} ms   target <= 50 ms")
        print(f"time-slider move (redraw + push):    {m:6.1f} ms")
        print(f"bare evaluate() baseline:            {b:6.1f} ms   UI overhead {c / b:.1f}x")
    finally:
        app.close()


def measure_live(path, changes: int) -> None:
    app = DebuggerApp(Session.open(path), host="127.0.0.1", port=0, auto_reoptimize=True)
    s, live = app.s, app.live
    try:
        assert live.wait(300), "the first live round did not finish"
        shown, settled, swept, moves, idle_moves = [], [], [], [], []
        for i in range(changes):
            control, value = LIVE_CHANGES[i % len(LIVE_CHANGES)]
            field = "ttc_th" if control == "ttc" else control
            if getattr(s.params, field) == value:
                continue
            start = time.perf_counter()
            getattr(app.params, control).value = value
            while s.optimization is None or getattr(s.optimization.problem.params, field) != value:
                time.sleep(0.001)
            shown.append(time.perf_counter() - start)
            while "cold" not in live.timings:  # then the sweep runs: move the time meanwhile
                time.sleep(0.002)
            k = 0
            while not live.idle.is_set():
                t0 = time.perf_counter()
                app.readout.slider.value = float(s.t[(7 * k) % s.t.size])
                moves.append(time.perf_counter() - t0)
                k += 1
                time.sleep(0.05)
            live.wait(300)
            settled.append(live.timings["cold"])
            swept.append(live.timings["sweep"] - live.timings["cold"])
            for k in range(10):
                t0 = time.perf_counter()
                app.readout.slider.value = float(s.t[(3 * k) % s.t.size])
                idle_moves.append(time.perf_counter() - t0)
        print(f"change -> warm track shown:          {ms(shown)}   target <= 150 / 400 ms")
        print(f"change -> settled (warm, then cold): {ms(settled)}")
        print(f"sweep of 12 values (background):     {ms(swept)}   target <= 2 s")
        print(f"time move during the sweep:          {ms(moves)}   target <= 10 ms")
        print(f"time move, nothing running:          {ms(idle_moves)}")
    finally:
        app.close()


if __name__ == "__main__":
    main()

"""The debugger's Closed loop tab, server side (no browser), medians.

1. A replay from the tab (background worker, progress every tick, then the
   comparison with the open-loop optimum and the redraw) against the bare
   ``trajeval_viz.replay()`` and ``Replay.comparison()`` it needs, in the same
   run: the ratio is what the tab adds.
2. A time-slider move with the closed loop shown (the tick in force redrawn
   when it changes, the strip's and error plot's cursors) against a move with
   the logged track shown, in the same app (target <= 10 ms, as any move).

    CI=1 python benchmarks/app_closed_loop.py [--moves 80]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import trajeval_viz.data
from common import AV2
from trajeval_viz_app import DebuggerApp, Session

import trajeval_viz as tv

BRAKING = trajeval_viz.data.DATA_DIR / "intersection_braking.json"


def ms(values) -> str:
    low, high = 1e3 * min(values), 1e3 * max(values)
    return f"{1e3 * statistics.median(values):6.1f} ms (range {low:.1f}–{high:.1f})"


def measure(path, moves: int) -> None:
    app = DebuggerApp(Session.open(path), host="127.0.0.1", port=0, auto_reoptimize=False)
    try:
        s, panel = app.s, app.closed_loop
        start = time.perf_counter()
        panel.run_btn.value = True
        while not (panel.worker.wait(0.05) and panel.state != "running"):
            pass
        in_app = time.perf_counter() - start
        if panel.state != "done":
            print(f"  the tab did not replay: {panel.state}")
            return
        start = time.perf_counter()
        tv.replay(replace(s.scenario, ego=s.ego)).comparison()
        bare = time.perf_counter() - start
        ticks = len(panel.replay.ticks)
        print(f"  replay, {ticks} ticks: tab {in_app:.2f} s, bare {bare:.2f} s "
              f"(ratio {in_app / bare:.2f})")  # fmt: skip
        name = s.shown
        for shown in (name, "original", name, "original"):
            app.readout.track.value = shown
            t, cost = s.t, []
            for i in range(moves):
                start = time.perf_counter()
                app.readout.go_to(float(t[(7 * i) % t.size]))
                cost.append(time.perf_counter() - start)
            label = "closed loop shown" if shown == name else "logged track shown"
            print(f"  time move, {label}: {ms(cost)}")
    finally:
        app.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=80, help="time moves per track")
    args = parser.parse_args()
    for path in (BRAKING, AV2):
        if path.exists():
            print(f"--- {path.name}")
            measure(path, args.moves)


if __name__ == "__main__":
    main()

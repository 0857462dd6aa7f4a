"""Debugger responsiveness, server side: a parameter change on the default
scenario recomputes everything and pushes the update (target <= 50 ms).

Drives the app state from Python (no browser). The baseline is the bare
``evaluate()`` call the change needs, in the same run: the ratio is what the UI
adds. Also times a time-slider move (no recompute). Medians of 21 changes.

    CI=1 python benchmarks/app.py
"""

from __future__ import annotations

import statistics
import time

import trajeval_viz.data
from common import AV2
from trajeval_viz_app import DebuggerApp, Session

import trajeval_viz as tv


def main() -> None:
    for path in (trajeval_viz.data.DEFAULT_SCENARIO, AV2):
        if path.exists():
            print(f"--- {path.name}")
            measure(path)


def measure(path) -> None:
    app = DebuggerApp(Session.open(path), host="127.0.0.1", port=0)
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


if __name__ == "__main__":
    main()

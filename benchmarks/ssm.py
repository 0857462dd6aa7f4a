"""Surrogate safety measures (issue 26): the cost of 2-D TTC and of the measures in evaluate.

1. ``trajeval_viz.ttc`` on 1,000,000 random pairs of cars (4-5 m x 1.7-2 m,
   0-20 m/s, any heading, the second within 60 m of the first, about a tenth
   of them heading for a contact) against a same-run baseline: the
   corner-to-edge ray method of the published 2-D TTC for oriented boxes (each
   of the 4 corners of one box cast along the relative velocity onto the 4
   edges of the other, both ways round: 32 ray-segment intersections per pair,
   the least hit time; written here in numpy, vectorized over the pairs as the
   published code is). Median of 5 runs each, alternated; target <= 0.3 s and
   >= 10x the baseline. The two are compared where neither overlaps now.
2. ``evaluate`` on the Argoverse 2 reference scenario with every measure
   against ``measures=False``: medians of 51 alternated rounds, of the wall time
   and of the process's CPU time (which a busy machine's waits do not inflate),
   with the load average; target <= 1.3x. Skipped, with a message, without the
   data.

    python benchmarks/ssm.py
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

import numpy as np
from common import AV2, alternated_medians

import trajeval_viz as tv
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scenario import load_scenario

N = 1_000_000


def random_pairs(n: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    """(x1, y1, h1, v1, l1, w1, x2, y2, h2, v2, l2, w2), each (n,)."""
    rng = np.random.default_rng(seed)

    def car(x, y, h):
        return x, y, h, rng.uniform(0, 20, n), rng.uniform(4, 5, n), rng.uniform(1.7, 2.0, n)

    r, a = 60 * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(-np.pi, np.pi, n)
    x2, y2 = r * np.cos(a), r * np.sin(a)
    h2 = rng.uniform(-np.pi, np.pi, n)
    aim = rng.uniform(0, 1, n) < 0.1  # a tenth head for the first car
    h2[aim] = a[aim] + np.pi + rng.normal(0, 0.1, aim.sum())
    return (*car(np.zeros(n), np.zeros(n), rng.uniform(-np.pi, np.pi, n)), *car(x2, y2, h2))


def _corners(x, y, h, length, width) -> np.ndarray:
    """(4, 2, n): the box's corners in order around it."""
    c, s = np.cos(h), np.sin(h)
    out = []
    for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        u, v = a * length / 2, b * width / 2
        out.append((x + c * u - s * v, y + s * u + c * v))
    return np.array(out)


def corner_to_edge_ttc(x1, y1, h1, v1, l1, w1, x2, y2, h2, v2, l2, w2) -> np.ndarray:
    """The baseline: least time at which a corner of one box, moving at the relative
    velocity, crosses an edge of the other (inf: none)."""
    wx = v1 * np.cos(h1) - v2 * np.cos(h2)  # box 1 relative to box 2
    wy = v1 * np.sin(h1) - v2 * np.sin(h2)
    best = np.full(np.shape(x1), np.inf)
    for a, b, sign in (
        (_corners(x1, y1, h1, l1, w1), _corners(x2, y2, h2, l2, w2), 1.0),
        (_corners(x2, y2, h2, l2, w2), _corners(x1, y1, h1, l1, w1), -1.0),
    ):
        rx, ry = sign * wx, sign * wy
        for p in a:  # a corner (2, n)
            for k in range(4):
                q, e = b[k], b[(k + 1) % 4] - b[k]
                den = rx * e[1] - ry * e[0]
                dx, dy = q[0] - p[0], q[1] - p[1]
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = (dx * e[1] - dy * e[0]) / den
                    s = (dx * ry - dy * rx) / den
                hit = (den != 0) & (t >= 0) & (s >= 0) & (s <= 1)
                best = np.where(hit & (t < best), t, best)
    return best


def ttc_million() -> None:
    pairs = random_pairs(N)
    times = alternated_medians(
        {"ttc": lambda: tv.ttc(*pairs), "corner-to-edge": lambda: corner_to_edge_ttc(*pairs)},
        repeats=5,
    )
    ours, ref = tv.ttc(*pairs), corner_to_edge_ttc(*pairs)
    apart = ours > 0
    finite = apart & np.isfinite(ours)
    agree = np.isclose(ours[apart], ref[apart], rtol=1e-9, atol=1e-9) | (
        np.isinf(ours[apart]) & np.isinf(ref[apart])
    )
    print(
        f"ttc on {N:,} pairs: {times['ttc']:.3f} s (target <= 0.3 s); corner-to-edge baseline "
        f"{times['corner-to-edge']:.2f} s = {times['corner-to-edge'] / times['ttc']:.1f}x slower "
        f"(target >= 10x)"
    )
    print(
        f"  {finite.sum():,} pairs touch later, {(~apart).sum():,} overlap now; the two methods "
        f"agree on {agree.mean():.4%} of the pairs apart now"
        + (
            f" (largest difference {np.max(np.abs(ours[finite] - ref[finite])):.2e} s)"
            if finite.any()
            else ""
        )
    )


def evaluate_av2() -> None:
    if not AV2.exists():
        print(f"Argoverse 2: skipped (no data at {AV2})")
        return
    sc = load_scenario(AV2)
    fns = {"without": lambda: evaluate(sc, measures=False), "with": lambda: evaluate(sc)}
    load = os.getloadavg()[0]
    wall, cpu = clock_medians(fns, repeats=51)
    ev = evaluate(sc)
    print(
        f"evaluate on Argoverse 2 ({len(ev.pairs)} pairs, {sum(p.t.size for p in ev.pairs)} "
        f"pair steps; load average {load:.1f} -> {os.getloadavg()[0]:.1f}), target <= 1.3x:"
    )
    for name, times in (("wall", wall), ("CPU", cpu)):
        print(
            f"  {name} time: without the measures {times['without'] * 1e3:.1f} ms, with them "
            f"{times['with'] * 1e3:.1f} ms = {times['with'] / times['without']:.2f}x"
        )


def clock_medians(
    fns: dict[str, Callable[[], object]], repeats: int
) -> tuple[dict[str, float], dict[str, float]]:
    """Median wall and CPU times (s) of each ``fn()`` over ``repeats`` rounds after
    one warm-up each, every round running every function once."""
    for fn in fns.values():
        fn()
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            w, c = time.perf_counter(), time.process_time()
            fn()
            cpu[name].append(time.process_time() - c)
            wall[name].append(time.perf_counter() - w)
    median = statistics.median
    return {k: median(v) for k, v in wall.items()}, {k: median(v) for k, v in cpu.items()}


if __name__ == "__main__":
    ttc_million()
    evaluate_av2()

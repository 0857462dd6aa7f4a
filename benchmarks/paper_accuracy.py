"""Accuracy of the paper's sampled method against the exact method, over N.

900 realistic car-zone pairs (benchmarks.common.realistic_pairs, 300 of them
moved to a thin overlap of 0.01-0.3 m penetration depth along their
closest-point direction). Prints, for N = 16 ... 256 and both overlap tests:
missed overlaps (all / thin) and the area error on pairs both call
overlapping; then, for N = 16 ... 4096, the published D's relative error
against the exact gap on pairs both call separated (median, 90th percentile,
worst). The tables in docs/metrics.md are this script's output.

    python benchmarks/paper_accuracy.py
"""

from __future__ import annotations

import numpy as np
from common import realistic_pairs

import trajeval_viz as tv


def pairs(
    n: int = 900, thin: int = 300, seed: int = 11
) -> tuple[tv.Ellipse, tv.Ellipse, np.ndarray]:
    ego, opp = realistic_pairs(n, seed)
    ex = tv.interaction(ego, opp, method="exact")
    rng = np.random.default_rng(seed)
    # move the first `thin` separated pairs to a thin overlap (exact shift along u)
    sep = np.flatnonzero(~ex.overlap)[:thin]
    u = (ex.n_o[sep] - ex.n_v[sep]) / ex.distance[sep, None]
    shift = ex.distance[sep] + rng.uniform(0.01, 0.3, sep.size)
    cx, cy = np.array(opp.cx), np.array(opp.cy)
    cx[sep] -= shift * u[:, 0]
    cy[sep] -= shift * u[:, 1]
    is_thin = np.zeros(n, dtype=bool)
    is_thin[sep] = True
    return ego, tv.Ellipse(cx, cy, opp.rx, opp.ry, opp.theta), is_thin


def main() -> None:
    ego, opp, thin = pairs()
    ex = tv.interaction(ego, opp, method="exact")
    ov = ex.overlap
    print(
        f"{ov.size} pairs: {ov.sum()} overlapping (exact), {thin.sum()} of them thin; "
        f"{(~ov).sum()} separated"
    )
    print(
        "| N | method | missed overlaps | missed thin | false overlaps | area rel. err. "
        "median / max |"
    )
    print("|---|---|---|---|---|---|")
    for n in (16, 32, 64, 128, 256):
        for method in ("paper-literal", "paper"):
            r = tv.interaction(ego, opp, samples=n, method=method)
            missed = (ov & ~r.overlap).sum() / ov.sum()
            missed_thin = (thin & ~r.overlap).sum() / thin.sum()
            false = (~ov & r.overlap).sum()
            both = ov & r.overlap
            a_err = np.abs(r.area[both] - ex.area[both]) / ex.area[both]
            print(
                f"| {n} | {method} | {missed:.1%} | {missed_thin:.1%} | {false} | "
                f"{np.median(a_err):.1%} / {a_err.max():.0%} |"
            )
    print()
    print("published D against the exact gap, pairs both call separated (paper method):")
    print("| N | D rel. err. median | 90th percentile | worst | D < exact gap |")
    print("|---|---|---|---|---|")
    for n in (16, 32, 64, 128, 256, 1024, 4096):
        r = tv.interaction(ego, opp, samples=n, method="paper")
        sep = ~ov & ~r.overlap
        d_err = (r.distance[sep] - ex.distance[sep]) / ex.distance[sep]
        print(
            f"| {n} | {np.median(d_err):+.1%} | {np.percentile(d_err, 90):+.0%} | "
            f"{d_err.max():+.0%} | {np.sum(d_err < -1e-9)} |"
        )
    worst = np.flatnonzero(sep)[np.argmax(d_err)]
    print(
        f"worst at N = 4096: exact gap {ex.distance[worst]:.2f} m, D {r.distance[worst]:.2f} m; "
        f"ego rx {float(ego.rx[worst]):.1f} m, opponent rx {float(opp.rx[worst]):.1f} m, "
        f"relative heading {np.degrees(float(opp.theta[worst] - ego.theta[worst])) % 360:.0f} deg"
    )
    inside = tv.interaction(
        tv.Ellipse(0, 0, 2.25, 1.3), tv.Ellipse(0, 0, 47.0, 1.5), method="paper-literal"
    )
    print(f"ego zone inside the opponent's: paper-literal overlap = {bool(inside.overlap)}")


if __name__ == "__main__":
    main()

"""Int(t) geometry speed: microseconds per pair for 10,000 realistic pairs.

Prints the paper method (N = 64), the exact method and the baseline a user
would otherwise write (shapely with two 64-gons: vectorized intersection +
area, and distance), all measured in this run, with their ratios. Medians of
7 runs; this machine is shared, so read the ratios rather than the absolutes.

    python benchmarks/geometry.py [--pairs 10000]
"""

from __future__ import annotations

import argparse

import numpy as np
import shapely
from common import median_time, realistic_pairs

import trajeval_viz as tv


def shapely_baseline(ego: tv.Ellipse, opp: tv.Ellipse, samples: int = 64):
    p1 = shapely.polygons(ego.boundary(samples))
    p2 = shapely.polygons(opp.boundary(samples))
    area = shapely.area(shapely.intersection(p1, p2))
    distance = shapely.distance(p1, p2)
    return area, distance


def shapely_area_only(ego: tv.Ellipse, opp: tv.Ellipse, samples: int = 64):
    p1 = shapely.polygons(ego.boundary(samples))
    p2 = shapely.polygons(opp.boundary(samples))
    return shapely.area(shapely.intersection(p1, p2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=10_000)
    args = parser.parse_args()
    ego, opp = realistic_pairs(args.pairs)
    n = args.pairs
    exact = tv.interaction(ego, opp, method="exact")
    print(f"{n} realistic pairs, {exact.overlap.mean():.0%} overlapping (exact)")

    rows = {
        "paper N=64": median_time(lambda: tv.interaction(ego, opp, 64, "paper")),
        "paper-literal N=64": median_time(lambda: tv.interaction(ego, opp, 64, "paper-literal")),
        "exact": median_time(lambda: tv.interaction(ego, opp, method="exact")),
        "shapely 64-gon area+distance": median_time(lambda: shapely_baseline(ego, opp)),
        "shapely 64-gon area only": median_time(lambda: shapely_area_only(ego, opp)),
    }
    base = rows["shapely 64-gon area+distance"]
    base_area = rows["shapely 64-gon area only"]
    print(f"{'method':32s} {'us/pair':>9s} {'vs shapely':>11s} {'vs shapely area':>16s}")
    for name, sec in rows.items():
        us = 1e6 * sec / n
        print(f"{name:32s} {us:9.2f} {base / sec:10.1f}x {base_area / sec:15.1f}x")

    poly_area = shapely_area_only(ego, opp)
    err = np.abs(poly_area - exact.area)[exact.overlap] / exact.area[exact.overlap].clip(1e-12)
    print(
        f"shapely 64-gon area vs exact: median relative error {np.median(err):.2e}, "
        f"max {err.max():.2e}"
    )


if __name__ == "__main__":
    main()

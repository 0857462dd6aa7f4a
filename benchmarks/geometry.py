"""Int(t) geometry speed: microseconds per pair on three mixes of 10,000 pairs.

* realistic: car safety zones within 60 m of each other (about half overlap);
* half overlapping: half the pairs overlap, including thin slivers, nested
  zones and near-touching separated pairs (``common.overlap_mix``);
* separated: the separated half of that mix.

For each: the paper method (N = 64), its literal variant, the exact method
and the baseline a user would otherwise write (shapely with two 64-gons:
vectorized intersection + area, and distance), all measured in this run,
with their ratios. Medians of 7 rounds, each running every method once (so
that load changes hit all alike); this machine is shared, so read the ratios
rather than the absolutes.

    python benchmarks/geometry.py [--pairs 10000]
"""

from __future__ import annotations

import argparse

import numpy as np
import shapely
from common import alternated_medians, overlap_mix, realistic_pairs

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


def measure(label: str, ego: tv.Ellipse, opp: tv.Ellipse) -> None:
    """Print the table of one mix of pairs (flat batches of one length)."""
    n = ego.shape[0]
    exact = tv.interaction(ego, opp, method="exact")
    print(f"\n{label}: {n} pairs, {exact.overlap.mean():.0%} overlapping (exact)")
    rows = alternated_medians(
        {
            "paper N=64": lambda: tv.interaction(ego, opp, 64, "paper"),
            "paper-literal N=64": lambda: tv.interaction(ego, opp, 64, "paper-literal"),
            "exact": lambda: tv.interaction(ego, opp, method="exact"),
            "shapely 64-gon area+distance": lambda: shapely_baseline(ego, opp),
            "shapely 64-gon area only": lambda: shapely_area_only(ego, opp),
        }
    )
    base = rows["shapely 64-gon area+distance"]
    base_area = rows["shapely 64-gon area only"]
    print(f"{'method':32s} {'us/pair':>9s} {'vs shapely':>11s} {'vs shapely area':>16s}")
    for name, sec in rows.items():
        us = 1e6 * sec / n
        print(f"{name:32s} {us:9.2f} {base / sec:10.1f}x {base_area / sec:15.1f}x")
    if exact.overlap.any():
        poly_area = shapely_area_only(ego, opp)
        ov = exact.overlap
        err = np.abs(poly_area - exact.area)[ov] / exact.area[ov].clip(1e-12)
        print(
            f"shapely 64-gon area vs exact: median relative error {np.median(err):.2e}, "
            f"max {err.max():.2e}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=10_000)
    args = parser.parse_args()
    measure("realistic", *realistic_pairs(args.pairs))
    ego, opp, overlap = overlap_mix(args.pairs)
    measure("half overlapping", ego, opp)
    sep = np.flatnonzero(~overlap)
    measure("separated", ego[sep], opp[sep])


if __name__ == "__main__":
    main()

"""Shared helpers for the benchmark scripts: realistic pair batches and timing."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import trajeval_viz as tv

# the Argoverse 2 reference scenario beside the checkout (read-only, never copied)
AV2 = (
    Path(__file__).resolve().parents[2]
    / "shared"
    / "data"
    / "av2"
    / "scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet"
)


def require_av2() -> Path:
    """The Argoverse 2 scenario, or exit with a clear message when it is absent."""
    if not AV2.exists():
        raise SystemExit(f"needs the Argoverse 2 reference data at {AV2}")
    return AV2


def realistic_pairs(n: int, seed: int = 0) -> tuple[tv.Ellipse, tv.Ellipse]:
    """Car safety zones (4.5 m x 1.8 m, up to 15 m/s, TTC_th 1-3 s, d_safe 0.1-0.6 m)
    placed within 60 m of each other at all headings; about half overlap."""
    rng = np.random.default_rng(seed)
    ttc = rng.uniform(1.0, 3.0, n)
    d_safe = rng.uniform(0.1, 0.6, n)

    def zone(x, y):
        return tv.safety_zone(
            x,
            y,
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(0, 15, n),
            4.5,
            1.8,
            ttc_th=ttc,
            d_safe=d_safe,
        )

    r = 60 * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(-np.pi, np.pi, n)
    return zone(np.zeros(n), np.zeros(n)), zone(r * np.cos(a), r * np.sin(a))


def median_time(fn: Callable[[], object], repeats: int = 7) -> float:
    """Median wall time of ``fn()`` over ``repeats`` runs after one warm-up (s)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)

"""Shared helpers for the benchmark scripts: realistic pair batches and timing."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import trajeval_viz as tv
from trajeval_viz.safety.zone import FIELDS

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


def overlap_mix(n: int, seed: int = 0) -> tuple[tv.Ellipse, tv.Ellipse, np.ndarray]:
    """n pairs, half of them overlapping, in random order, and their overlap flags (exact).

    Separated half: realistic pairs (:func:`realistic_pairs`), a fifth of them moved
    to near-touching (gap 1e-4 ... 1e-2 m). Overlapping half: half realistic
    overlaps, a quarter thin slivers (penetration depth 1e-3 ... 0.3 m), a quarter
    containment (:func:`nested_pairs`, either way round). Slivers and
    near-touching pairs are separated pairs moved along their closest-point line.
    """
    rng = np.random.default_rng(seed)
    ego, opp = realistic_pairs(4 * n, seed)
    ex = tv.interaction(ego, opp, method="exact")
    sep, ov = np.flatnonzero(~ex.overlap), np.flatnonzero(ex.overlap)
    n_sep = n // 2
    n_near, n_sliver, n_nested = n_sep // 5, (n - n_sep) // 4, (n - n_sep) // 4
    moved = sep[: n_near + n_sliver]
    target = np.concatenate((rng.uniform(1e-4, 1e-2, n_near), -rng.uniform(1e-3, 0.3, n_sliver)))
    u = (ex.n_o[moved] - ex.n_v[moved]) / ex.distance[moved, None]
    shift = ex.distance[moved] - target
    cx, cy = np.array(opp.cx), np.array(opp.cy)
    cx[moved] -= shift * u[:, 0]
    cy[moved] -= shift * u[:, 1]
    opp = tv.Ellipse(cx, cy, opp.rx, opp.ry, opp.theta)
    rows = np.concatenate(
        (moved, sep[moved.size :][: n_sep - n_near], ov[: n - n_sep - n_sliver - n_nested])
    )
    outer, inner = nested_pairs(n_nested, rng)
    flip = np.arange(n_nested) % 2 == 1
    e = tv.Ellipse.concatenate((ego[rows], _where(flip, inner, outer)))
    o = tv.Ellipse.concatenate((opp[rows], _where(flip, outer, inner)))
    order = rng.permutation(n)
    e, o = e[order], o[order]
    return e, o, tv.interaction(e, o, method="exact").overlap


def nested_pairs(n: int, rng: np.random.Generator) -> tuple[tv.Ellipse, tv.Ellipse]:
    """n realistic zones (outer) with a zone of 0.2-0.6 times their minor
    semi-axis inside each (inner), centred within 0.2 ry of the outer centre."""
    outer = realistic_pairs(n, int(rng.integers(1 << 31)))[0]
    f = rng.uniform(0.2, 0.6, n) * outer.ry
    inner = tv.Ellipse(
        outer.cx + 0.2 * outer.ry * rng.uniform(-1, 1, n),
        outer.cy + 0.2 * outer.ry * rng.uniform(-1, 1, n),
        f,
        f * rng.uniform(0.3, 1.0, n),
        rng.uniform(-np.pi, np.pi, n),
    )
    return outer, inner


def _where(mask: np.ndarray, a: tv.Ellipse, b: tv.Ellipse) -> tv.Ellipse:
    """The ellipses of ``a`` where ``mask``, else of ``b`` (flat batches of one length)."""
    return tv.Ellipse(*(np.where(mask, getattr(a, f), getattr(b, f)) for f in FIELDS))


def median_time(fn: Callable[[], object], repeats: int = 7) -> float:
    """Median wall time of ``fn()`` over ``repeats`` runs after one warm-up (s)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def alternated_medians(fns: dict[str, Callable[[], object]], repeats: int = 7) -> dict[str, float]:
    """Median wall time (s) of each ``fn()`` over ``repeats`` rounds after one warm-up
    each; every round runs every function once, so load changes hit all alike."""
    for fn in fns.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}

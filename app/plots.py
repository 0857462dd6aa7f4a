"""uPlot data for the side-panel plots. A vertical cursor at the current time is
drawn as an extra series over two duplicated x samples (uPlot has no markers)."""

from __future__ import annotations

import numpy as np
from viser import uplot

import trajeval_viz as tv
from trajeval_viz.optimization import Breakdown
from trajeval_viz.recording import log10_floored

PALETTE = ("#e6394a", "#f59e42", "#2ecc71", "#9b59b6", "#1f77b4", "#8c564b")
CURSOR = "#444444"
MAX_SERIES = 5  # opponents drawn in the Int(t) plot: the most critical ones


def scales(x: np.ndarray, ys) -> dict[str, uplot.Scale]:
    """Explicit ranges: uPlot's auto-range fails on NaN, which marks gaps here."""
    finite = np.concatenate([np.asarray(y)[np.isfinite(y)] for y in ys] + [np.zeros(0)])
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    pad = 0.06 * max(hi - lo, 1e-6)
    x0, x1 = float(np.nanmin(x)), float(np.nanmax(x))
    return {
        "x": uplot.Scale(time=False, auto=False, range=(x0, x1 if x1 > x0 else x0 + 1.0)),
        "y": uplot.Scale(auto=False, range=(lo - pad, hi + pad)),
    }


def spec(data: tuple, series: tuple) -> dict:
    """Keyword arguments for ``add_uplot`` (and the props to update a plot)."""
    return {"data": data, "series": series, "scales": scales(data[0], data[1:])}


def apply(handle, props: dict) -> None:
    """Update a plot in place."""
    for key, value in props.items():
        setattr(handle, key, value)


def with_cursor(x: np.ndarray, ys: list[np.ndarray], t_now: float) -> tuple[np.ndarray, ...]:
    """Insert (t_now, t_now) into x; interpolate every y there (NaN where y has no
    samples on both sides: uPlot bridges NaN, so a value there would draw a false
    line into a gap); add the cursor series spanning the plotted range there."""
    k = int(np.searchsorted(x, t_now))
    xs = np.insert(x, k, [t_now, t_now])
    out = [np.insert(y, k, [_value_at(x, y, t_now, k)] * 2) for y in ys]
    finite = np.concatenate([y[np.isfinite(y)] for y in out] + [np.zeros(1)])
    cursor = np.full(xs.size, np.nan)
    cursor[k], cursor[k + 1] = finite.min(), finite.max()
    return (xs, *out, cursor)


def _value_at(x: np.ndarray, y: np.ndarray, t: float, k: int) -> float:
    """y at t, linear between x[k-1] < t <= x[k]; NaN outside x or next to a NaN."""
    if k < x.size and t == x[k]:
        return float(y[k])
    if k == 0 or k == x.size or not (np.isfinite(y[k - 1]) and np.isfinite(y[k])):
        return float("nan")
    return float(np.interp(t, x[k - 1 : k + 1], y[k - 1 : k + 1]))


def int_series(ev: tv.Evaluation) -> tuple[list[str], list[str], list[np.ndarray]]:
    """Int(t) of the most critical opponents on the ego's time steps: labels, colours
    and values (NaN where absent). An opponent whose track has gaps gets one series
    per contiguous run (uPlot would bridge the gap with a straight line)."""
    ranked = sorted((p for p in ev.pairs if p.max_int is not None), key=lambda p: -p.max_int)
    labels, colors, ys = [], [], []
    for i, p in enumerate(ranked[:MAX_SERIES]):
        runs = np.split(np.arange(p.steps.size), np.flatnonzero(np.diff(p.steps) > 1) + 1)
        for j, run in enumerate(runs):
            y = np.full(ev.t.size, np.nan)
            y[p.steps[run]] = p.int[run]
            labels.append(f"Int vs {p.other}" + (" (after a gap)" if j else ""))
            colors.append(PALETTE[i % len(PALETTE)])
            ys.append(y)
    return labels, colors, ys


def int_plot(ev: tv.Evaluation, t_now: float) -> dict:
    labels, colors, ys = int_series(ev)
    data = with_cursor(ev.t, ys + [np.zeros(ev.t.size)], t_now)
    series = (
        uplot.Series(label="t (s)"),
        *(
            uplot.Series(label=lab, stroke=color, width=2)
            for lab, color in zip(labels, colors, strict=True)
        ),
        uplot.Series(label="0", stroke="#999999", width=1, dash=(4, 4)),
        uplot.Series(label="now", stroke=CURSOR, width=1),
    )
    return spec(data, series)


def jerk_plot(ev: tv.Evaluation, t_now: float) -> dict:
    tau_l, tau_t = ev.params.tau_long, ev.params.tau_lat
    n = ev.t.size
    data = with_cursor(
        ev.t,
        [
            ev.j_long,
            ev.j_lat,
            np.full(n, tau_l),
            np.full(n, -tau_l),
            np.full(n, tau_t),
            np.full(n, -tau_t),
        ],
        t_now,
    )
    band = "#999999"
    series = (
        uplot.Series(label="t (s)"),
        uplot.Series(label="j_long", stroke="#1f77b4", width=2),
        uplot.Series(label="j_lat", stroke="#d62728", width=2),
        uplot.Series(label="+tau_long", stroke=band, width=1, dash=(4, 4)),
        uplot.Series(label="-tau_long", stroke=band, width=1, dash=(4, 4)),
        uplot.Series(label="+tau_lat", stroke="#e8a0a0", width=1, dash=(2, 4)),
        uplot.Series(label="-tau_lat", stroke="#e8a0a0", width=1, dash=(2, 4)),
        uplot.Series(label="now", stroke=CURSOR, width=1),
    )
    return spec(data, series)


def beta_plot(ev: tv.Evaluation) -> dict:
    """beta(x) around the current max Int, with that point marked."""
    p = ev.params.beta
    worst = ev.worst
    m = worst.max_int if worst is not None else 0.0
    x = np.linspace(min(-5.0, m - 1.0), max(1.0, min(m + 0.5, 20.0)), 200)
    x = np.insert(x, np.searchsorted(x, m), m)
    y_all = tv.beta(x, p.M, p.p, p.alpha)
    marker = np.where(x == m, y_all, np.nan)
    series = (
        uplot.Series(label="Int"),
        uplot.Series(label="beta", stroke="#1f77b4", width=2),
        uplot.Series(
            label="max Int",
            stroke="#e6394a",
            width=0,
            points=uplot.Series_Points(show=True, size=10, fill="#e6394a"),
        ),
    )
    return spec((x, y_all, marker), series)


def convergence_plot(best: list[float], terms: Breakdown | None = None) -> dict:
    """log10 of the best Q so far per iteration; with ``terms`` (the best particle's
    Breakdown per iteration, after the run) also log10 of each of its terms, so the
    trade the swarm made shows: the safety cost falling while the time cost rises.
    Floored as in recordings: uPlot bridges NaN gaps, so a zero term is drawn on
    the floor rather than left out."""
    it = np.arange(len(best), dtype=float)
    ys = [log10_floored(best)]
    series = [
        uplot.Series(label="iteration"),
        uplot.Series(label="log10 best Q", stroke="#9b59b6", width=3),
    ]
    if terms is not None:
        o = terms.terms
        for label, values, color in (
            ("w1·T_global", o.time_term, "#1f77b4"),
            ("w2·C_safe", o.safety_term, "#e6394a"),
            ("ψ(C_longi)", o.longi_penalty, "#f59e42"),
            ("ψ(C_lat)", o.lat_penalty, "#2ecc71"),
        ):
            ys.append(log10_floored(values))
            series.append(uplot.Series(label=label, stroke=color, width=1.5))
    if it.size < 2:  # uPlot needs two x values
        it = np.array([0.0, 1.0])
        ys = [np.r_[y, y][:2] if y.size else np.full(2, np.nan) for y in ys]
    return spec((it, *ys), tuple(series))


def compare_plot(evals: dict[str, tv.Evaluation]) -> dict:
    """j_lat of every candidate on a common time axis."""
    t = np.unique(np.concatenate([e.t for e in evals.values()]))
    ys = []
    for e in evals.values():
        y = np.interp(t, e.t, e.j_lat)
        y[(t < e.t[0]) | (t > e.t[-1])] = np.nan
        ys.append(y)
    series = (
        uplot.Series(label="t (s)"),
        *(
            uplot.Series(label=f"j_lat {name}", stroke=PALETTE[i % len(PALETTE)], width=2)
            for i, name in enumerate(evals)
        ),
    )
    return spec((t, *ys), series)

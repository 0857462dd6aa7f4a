"""uPlot specs for the debugger's plots, and their HTML legends.

uPlot's own legend is off: each plot has an HTML legend below it that names
only the data series, in their colours, with their values at the current time.
The current time is a vertical cursor, drawn as an extra series over two
duplicated x samples (uPlot has no markers); named moments are dots.
"""

from __future__ import annotations

import html

import numpy as np
from viser import uplot

import trajeval_viz as tv
from trajeval_viz.drawing import ASINH, int_ticks, log10_floored
from trajeval_viz.moments import Moment
from trajeval_viz.objective import TERMS
from trajeval_viz.optimization import Breakdown
from trajeval_viz.palette import (
    BEST_Q,
    CANDIDATE,
    EGO,
    J_LAT,
    J_LONG,
    OPPONENTS,
    OPTIMIZED,
    RGB,
    TERM_COLORS,
    THRESHOLD,
    hex_color,
)

from .controls import PARAM_LABELS
from .fmt import interaction, num, short_id

CURSOR = "#111827"
MOMENT = "#111827"
MISSED = "#ec4899"  # pink, as the scene's marks of first contacts
MAX_SERIES = 5  # opponents drawn in the Int(t) plot: the most critical ones
Y_AXIS = 58  # px kept for the y tick labels (never clipped)
SECONDS_AXIS = 44  # px: a strip's axis of seconds (short labels)
PADDING = (7, 16, 0, 4)  # px around the plot (top room for half the top tick label)
X_TICKS, X_LABEL = 22, 20  # px of a time axis's tick labels (short ticks), of its "t (s)"
X_BARE = 3  # px of a time axis without labels (a plot stacked on another that has them)
TICK_PX = 15  # px at least between two value tick labels (12 px type)
LABEL_CHAR_PX = 7.5  # px a character of an axis label takes (bold 12 px type, "m²")
HIDDEN = uplot.Legend(show=False)


def x_scale(x: np.ndarray) -> uplot.Scale:
    """The time range with 1% of room on each side, so a cursor at t0 stays visible."""
    x0, x1 = float(np.nanmin(x)), float(np.nanmax(x))
    pad = 0.01 * max(x1 - x0, 1e-6)
    return uplot.Scale(time=False, auto=False, range=(x0 - pad, x1 + pad if x1 > x0 else x0 + 1))


def _y_range(ys, pad: float = 0.08) -> tuple[float, float]:
    finite = np.concatenate([np.asarray(y)[np.isfinite(y)] for y in ys] + [np.zeros(0)])
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    span = max(hi - lo, 1e-6)
    return lo - pad * span, hi + pad * span


def _axes(x_label: str | None, y_label: str, **y) -> tuple[uplot.Axis, uplot.Axis]:
    """The time axis (ticks only when ``x_label`` is empty: a plot stacked above
    another that names it; grid lines only, no labels, when None: a plot stacked
    on one whose axis labels the times) and the value axis."""
    if x_label is None:  # transparent labels: the grid stays, the labels take no room
        clear = "rgba(0,0,0,0)"
        x = uplot.Axis(size=X_BARE, stroke=clear, ticks=uplot.Axis_Ticks(show=False))
    else:
        ticks = uplot.Axis_Ticks(size=4)
        label = {"label": x_label, "labelSize": X_LABEL, "labelGap": 0} if x_label else {}
        x = uplot.Axis(size=X_TICKS, ticks=ticks, **label)
    return x, uplot.Axis(label=y_label, labelSize=18, size=Y_AXIS, **y)


def tick_count(height: int, x_axis: int) -> int:
    """How many value tick labels fit TICK_PX apart on a plot ``height`` px tall
    whose time axis takes ``x_axis`` px (at least 1)."""
    return max(1, (height - PADDING[0] - x_axis) // TICK_PX)


def spaced(ticks, pos, span: float, px: float) -> tuple[float, ...]:
    """Of ``ticks`` (most important first), those whose positions (``pos`` of a
    tick, on an axis ``span`` long drawn ``px`` tall) are TICK_PX from every tick
    kept before them: labels that never overlap."""
    kept: list[float] = []
    for v in ticks:
        if all(abs(pos(v) - pos(k)) * px / span >= TICK_PX for k in kept):
            kept.append(v)
    return tuple(sorted(kept))


def props(data: tuple, series: tuple, scales: dict, axes: tuple) -> dict:
    """Keyword arguments for ``add_uplot`` (and the props to update a plot): every
    plot of the app (here and in replay_plots) with its legend hidden (the HTML
    legends below the plots name the series) and the same padding."""
    return {
        "data": data,
        "series": series,
        "scales": scales,
        "axes": axes,
        "legend": HIDDEN,
        "padding": PADDING,
    }


def spec(
    data: tuple, series: tuple, y_label: str, x_label: str = "t (s)", y_scale=None, **axis
) -> dict:
    """A plot of series over time: :func:`props` with the time axis, its range,
    and a value axis fitted to the data unless ``y_scale`` is given."""
    lo, hi = _y_range(data[1:])
    scales = {
        "x": x_scale(data[0]),
        "y": y_scale or uplot.Scale(auto=False, range=(lo, hi)),
    }
    return props(data, series, scales, _axes(x_label, y_label, **axis))


def int_axis(ticks: dict) -> uplot.Axis:
    """The max Int axis on the right of a plot (the "int" scale), without grid
    lines; ``ticks``: its splits and values (see :func:`int_scale`)."""
    return uplot.Axis(
        scale="int",
        side=1,
        label="max Int",
        labelSize=18,
        size=Y_AXIS,
        grid=uplot.Axis_Grid(show=False),
        **ticks,
    )


def tick_axis(label: str, ticks: tuple[float, ...], size: int = Y_AXIS) -> uplot.Axis:
    """A value axis on the left named ``label``, with ticks at ``ticks`` labelled
    as %g (0, never -0), ``size`` px wide."""
    return uplot.Axis(
        label=label,
        labelSize=18,
        size=size,
        splits=ticks,
        values=tuple(f"{v + 0.0:g}" for v in ticks),
    )


def apply(handle, props: dict) -> None:
    """Update a plot in place (only what changed: a new series list rebuilds it)."""
    for key, value in props.items():
        if key in ("series", "axes", "scales") and _same(getattr(handle, key), value):
            continue
        setattr(handle, key, value)


def _same(a, b) -> bool:
    return repr(a) == repr(b)


def with_cursor(x: np.ndarray, ys: list[np.ndarray], t_now: float) -> tuple[np.ndarray, ...]:
    """Insert (t_now, t_now) into x; interpolate every y there (NaN where y has no
    samples on both sides: uPlot bridges NaN, so a value there would draw a false
    line into a gap); add the cursor series spanning the plotted range there."""
    k = int(np.searchsorted(x, t_now))
    xs = np.insert(x, k, [t_now, t_now])
    out = [np.insert(y, k, [value_at(x, y, t_now, k)] * 2) for y in ys]
    finite = np.concatenate([y[np.isfinite(y)] for y in out] + [np.zeros(1)])
    cursor = np.full(xs.size, np.nan)
    cursor[k], cursor[k + 1] = finite.min(), finite.max()
    return (xs, *out, cursor)


def value_at(x: np.ndarray, y: np.ndarray, t: float, k: int | None = None) -> float:
    """y at t, linear between x[k-1] < t <= x[k]; NaN outside x or next to a NaN."""
    k = int(np.searchsorted(x, t)) if k is None else k
    if k < x.size and t == x[k]:
        return float(y[k])
    if k == 0 or k == x.size or not (np.isfinite(y[k - 1]) and np.isfinite(y[k])):
        return float("nan")
    return float(np.interp(t, x[k - 1 : k + 1], y[k - 1 : k + 1]))


def line_series(label: str, color: RGB | str, width: float = 2.0, dash=None) -> uplot.Series:
    """A line series (uPlot) of the given colour, width (px) and dash pattern."""
    stroke = color if isinstance(color, str) else hex_color(color)
    extra = {"dash": dash} if dash else {}
    # no sample dots: uPlot draws them on a sparse series (DEU_Gar's 21 samples), where
    # they read as the legend's moment dots
    points = uplot.Series_Points(show=False)
    return uplot.Series(label=label, stroke=stroke, width=width, points=points, **extra)


def _dots(label: str, color: str = MOMENT) -> uplot.Series:
    return uplot.Series(
        label=label,
        stroke=color,
        width=0,
        points=uplot.Series_Points(show=True, size=9, fill="#ffffff", width=2, stroke=color),
    )


def missed_marks(ev: tv.Evaluation) -> np.ndarray:
    """On the ego's steps: 0 at the step nearest each contact the samples missed
    (continuous=True), NaN elsewhere."""
    marks = np.full(ev.t.size, np.nan)
    for p in ev.pairs:
        if p.missed_contact:
            marks[int(np.argmin(np.abs(ev.t - p.first_contact_t)))] = 0.0
    return marks


def _moment_dots(t: np.ndarray, ys: list[np.ndarray], moments: list[Moment], keys) -> np.ndarray:
    """A series on the grid ``t``: the largest of ``ys`` at each moment of ``keys``."""
    dots = np.full(t.size, np.nan)
    for m in moments:
        if m.key in keys:
            k = int(np.argmin(np.abs(t - m.t)))
            vals = [y[k] for y in ys if np.isfinite(y[k])]
            if vals:
                dots[k] = max(vals, key=abs) if "peak" in m.key else max(vals)
    return dots


# --- Int(t) -----------------------------------------------------------------


def int_series(
    ev: tv.Evaluation, colors: dict[str, RGB]
) -> tuple[list[str], list[RGB], list[np.ndarray]]:
    """Int(t) of the most critical opponents on the ego's time steps: their ids,
    colours and values (NaN where absent). An opponent whose track has gaps gets
    one series per contiguous run (uPlot would bridge the gap with a line)."""
    ranked = sorted((p for p in ev.pairs if p.max_int is not None), key=lambda p: -p.max_int)
    labels, cols, ys = [], [], []
    for p in ranked[:MAX_SERIES]:
        runs = np.split(np.arange(p.steps.size), np.flatnonzero(np.diff(p.steps) > 1) + 1)
        for run in runs:
            y = np.full(ev.t.size, np.nan)
            y[p.steps[run]] = p.int[run]
            labels.append(p.other)
            cols.append(colors.get(p.other, OPPONENTS[0]))
            ys.append(y)
    return labels, cols, ys


SHARED_DASH = (6, 3)  # px: the line of an opponent that shares a drawn opponent's colour


def shared_colour(labels: list[str], cols: list[RGB]) -> list[bool]:
    """Per series: whether an opponent drawn before it (another label) has its colour
    (the palette repeats after eight opponents: ScenarioNet's 2 and 11 were both
    orange solid lines); such a series is dashed, in the plot and its legend."""
    first: dict[RGB, str] = {}
    out = []
    for lab, c in zip(labels, cols, strict=True):
        out.append(first.setdefault(c, lab) != lab)
    return out


def int_scale(ys, count: int = 7) -> tuple[uplot.Scale, dict]:
    """The arcsinh Int scale around ``ys`` (always spanning -1..1) and its tick axis
    (ticks at least 1/``count`` of the axis apart: fewer on a short plot)."""
    lo, hi = _y_range(ys, pad=0.0)
    lo, hi = min(lo, -1.0) * 1.15, max(hi, 1.0) * 1.15
    ticks, names = int_ticks(lo, hi, count)
    scale = uplot.Scale(auto=False, distr=4, asinh=ASINH, range=(lo, hi))
    return scale, {"splits": ticks, "values": names}


def int_plot(
    ev: tv.Evaluation,
    t_now: float,
    colors: dict[str, RGB],
    moments: list[Moment] = (),
    height: int | None = None,
) -> dict:
    """Int(t) on an arcsinh axis: overlaps (m², up) and gaps (m, down) both readable;
    stacked on TTC(t), whose axis labels the times. ``height`` (px): as many value
    labels as fit on it without overlapping (7 when None)."""
    labels, cols, ys = int_series(ev, colors)
    dots = _moment_dots(ev.t, ys, moments, ("first_overlap", "worst_int", "closest_gap"))
    data = with_cursor(ev.t, ys + [np.zeros(ev.t.size), dots, missed_marks(ev)], t_now)
    scale, ticks = int_scale(data[1:-1], 7 if height is None else tick_count(height, X_BARE))
    dashes = [SHARED_DASH if d else None for d in shared_colour(labels, cols)]
    series = (
        uplot.Series(label="t (s)"),
        *(line_series(lab, c, dash=d) for lab, c, d in zip(labels, cols, dashes, strict=True)),
        line_series("0", "#9ca3af", 1, dash=(4, 4)),
        _dots("moments"),
        _dots("missed contact", MISSED),
        line_series("now", CURSOR, 1.5),
    )
    full = height is None or fits("Int (m², −m)", height - PADDING[0] - X_BARE)
    return spec(data, series, "Int (m², −m)" if full else "Int", None, y_scale=scale, **ticks)


def swatch(color: RGB | str, text: str, dash: bool = False, title: str = "") -> str:
    """An inline legend entry: a coloured line (or dashed) and its text."""
    c = color if isinstance(color, str) else hex_color(color)
    style = "dashed" if dash else "solid"
    tip = f' title="{html.escape(title)}"' if title else ""
    return (
        f'<span class="tv-key"{tip}><span class="tv-line" style="border-top:3px {style} {c}">'
        f"</span>{text}</span>"
    )


def dot(text: str) -> str:
    return f'<span class="tv-key"><span class="tv-dot"></span>{text}</span>'


def _present(v: float) -> str:
    """Int at the cursor, or 'absent' (an en dash would read as a minus)."""
    return interaction(v) if np.isfinite(v) else "absent"


def int_legend(ev: tv.Evaluation, t_now: float, colors: dict[str, RGB]) -> str:
    """The Int(t) legend: each opponent's value at the current time."""
    labels, cols, ys = int_series(ev, colors)
    dashed = dict(zip(labels, shared_colour(labels, cols), strict=True))
    values: dict[str, tuple[RGB, float]] = {}
    for lab, c, y in zip(labels, cols, ys, strict=True):  # an opponent's runs: the one at t
        v = value_at(ev.t, y, t_now)
        if lab not in values or np.isfinite(v):
            values[lab] = (c, v)
    parts = [
        swatch(c, f"{html.escape(short_id(lab))} <b>{_present(v)}</b>", dashed[lab], lab)
        for lab, (c, v) in values.items()
    ]
    if not values:
        return '<span class="tv-muted">no opponent to evaluate against the ego</span>'
    more = len([p for p in ev.pairs if p.max_int is not None]) - len(values)
    tail = f'<span class="tv-muted">+{more} farther opponents not drawn</span>' if more > 0 else ""
    missed = (
        '<span class="tv-key"><span class="tv-dot" style="border-color:#ec4899"></span>'
        "contact missed by the samples</span>"
        if any(p.missed_contact for p in ev.pairs)
        else ""
    )
    return " ".join(parts + [dot("moments"), missed, tail])


# --- TTC(t) -----------------------------------------------------------------

TTC_CAP = 10.0  # s: the TTC plot's top; longer (and inf: never touching) is not drawn


def ttc_series(
    ev: tv.Evaluation, colors: dict[str, RGB]
) -> tuple[list[str], list[RGB], list[np.ndarray]]:
    """The 2-D TTC of the opponents with the least min TTC, on the ego's time steps:
    ids, colours and values (NaN where absent, beyond TTC_CAP or inf; one series per
    contiguous run of a track with gaps)."""
    ranked = sorted(
        (p for p in ev.pairs if p.min_ttc is not None and p.min_ttc <= TTC_CAP),
        key=lambda p: p.min_ttc,
    )
    labels, cols, ys = [], [], []
    for p in ranked[:MAX_SERIES]:
        runs = np.split(np.arange(p.steps.size), np.flatnonzero(np.diff(p.steps) > 1) + 1)
        for run in runs:
            y = np.full(ev.t.size, np.nan)
            y[p.steps[run]] = np.where(p.ttc[run] <= TTC_CAP, p.ttc[run], np.nan)
            labels.append(p.other)
            cols.append(colors.get(p.other, OPPONENTS[0]))
            ys.append(y)
    return labels, cols, ys


def ttc_plot(
    ev: tv.Evaluation,
    t_now: float,
    colors: dict[str, RGB],
    moments: list[Moment] = (),
    height: int | None = None,
) -> dict:
    """TTC(t) (s, 0 .. TTC_CAP) of the closest-to-contact opponents, with TTC_th dashed
    (a zone reaches TTC_th of travel ahead: docs/metrics.md) and the min-TTC moment;
    its value labels those that fit on ``height`` px (all three when None)."""
    labels, cols, ys = ttc_series(ev, colors)
    dots = _moment_dots(ev.t, ys, moments, ("min_ttc",))
    th = np.full(ev.t.size, ev.params.ttc_th)
    data = with_cursor(ev.t, ys + [th, dots], t_now)
    cursor = data[-1]
    cursor[np.isfinite(cursor)] = (0.0, TTC_CAP)  # the cursor spans the whole axis
    dashes = [SHARED_DASH if d else None for d in shared_colour(labels, cols)]
    series = (
        uplot.Series(label="t (s)"),
        *(line_series(lab, c, dash=d) for lab, c, d in zip(labels, cols, dashes, strict=True)),
        line_series("TTC_th", THRESHOLD, 1, dash=(4, 4)),
        _dots("min TTC"),
        line_series("now", CURSOR, 1.5),
    )
    scale = uplot.Scale(auto=False, range=(0.0, TTC_CAP * 1.08))
    ticks = (0.0, TTC_CAP, TTC_CAP / 2)  # TTC_th: the dashed line, named in the legend
    if height is not None:
        ticks = spaced(ticks, float, TTC_CAP * 1.08, height - PADDING[0] - X_TICKS)
    # the unit on the values: a short plot has no room for a long rotated label
    values = tuple(f"{v:g} s" if v else "0" for v in ticks)
    label = "TTC (s)" if height is None or fits("TTC (s)", height - PADDING[0] - X_TICKS) else "TTC"
    return spec(data, series, label, "", y_scale=scale, splits=ticks, values=values)


def ttc_legend(ev: tv.Evaluation, t_now: float, colors: dict[str, RGB]) -> str:
    """The TTC legend: each drawn opponent's TTC at the current step (never: inf,
    the boxes do not meet at constant velocity), TTC_th, and the least min TTC and
    PET over the pairs (the Jump to buttons say when; a negative PET says what it
    means); or why nothing is drawn."""
    if not ev.params.measures:
        return '<span class="tv-muted">TTC, PET: off (measures=false)</span>'
    labels, cols, _ = ttc_series(ev, colors)
    dashed = dict(zip(labels, shared_colour(labels, cols), strict=True))
    k = int(np.argmin(np.abs(ev.t - t_now)))
    parts = ["TTC"]
    for lab, c in dict(zip(labels, cols, strict=True)).items():
        p = ev.pair(lab)
        hit = np.flatnonzero(p.steps == k)
        v = float(p.ttc[hit[0]]) if hit.size else None
        text = "absent" if v is None else num(v, "s") if np.isfinite(v) else "never"
        parts.append(swatch(c, f"{html.escape(short_id(lab))} <b>{text}</b>", dashed[lab], lab))
    if not labels:
        parts.append(f'<span class="tv-muted">none below {TTC_CAP:g} s</span>')
    parts.append(swatch(THRESHOLD, f"TTC_th {ev.params.ttc_th:g} s", dash=True))
    least = {}
    for key, name in (("min_ttc", "min TTC"), ("pet", "min PET")):
        values = [getattr(p, key) for p in ev.pairs if getattr(p, key) is not None]
        if values:
            v = min(values)
            least[name] = num(v, "s") if np.isfinite(v) else "never"
    tail = " · ".join(f"{name} <b>{v}</b>" for name, v in least.items())
    if least.get("min PET", "").startswith("−"):  # later arrival − earlier departure at a spot
        tail += ' <span class="tv-muted">(&lt; 0: both on one spot at once)</span>'
    return " ".join(parts) + (f' <span class="tv-muted">·</span> {tail}' if tail else "")


# --- jerks ------------------------------------------------------------------


def jerk_plot(
    ev: tv.Evaluation, t_now: float, moments: list[Moment] = (), height: int | None = None
) -> dict:
    """j_long and j_lat with ±τ dashed and the peaks; value labels that fit on
    ``height`` px (see :func:`jerk_ticks`)."""
    tau_l, tau_t = ev.params.tau_long, ev.params.tau_lat
    n = ev.t.size
    dots = _moment_dots(ev.t, [ev.j_long], moments, ("peak_j_long",))
    lat_dots = _moment_dots(ev.t, [ev.j_lat], moments, ("peak_j_lat",))
    dots = np.where(np.isfinite(dots), dots, lat_dots)
    bands = [np.full(n, v) for v in (tau_l, -tau_l, tau_t, -tau_t)]
    data = with_cursor(ev.t, [ev.j_long, ev.j_lat, *bands, dots], t_now)
    series = (
        uplot.Series(label="t (s)"),
        line_series("j_long", J_LONG),
        line_series("j_lat", J_LAT),
        *(line_series(lab, THRESHOLD, 1, dash=(4, 4)) for lab in ("+τ_long", "−τ_long")),
        *(line_series(lab, THRESHOLD, 1, dash=(1, 3)) for lab in ("+τ_lat", "−τ_lat")),
        _dots("peaks"),
        line_series("now", CURSOR, 1.5),
    )
    out = spec(data, series, "jerk (m/s³)")
    lo, hi = out["scales"]["y"]["range"]
    plot_px = None if height is None else height - PADDING[0] - X_TICKS - X_LABEL
    label = "jerk (m/s³)" if plot_px is None or fits("jerk (m/s³)", plot_px) else "jerk"
    out["axes"] = _axes("t (s)", label, **jerk_ticks(ev, (lo, hi), plot_px))
    return out


def jerk_ticks(ev: tv.Evaluation, span=None, px: float | None = None) -> dict:
    """Ticks at 0, ±tau and, when the jerks go well beyond tau, their rounded peak on
    each side (then ±the larger), in m/s³; with the axis range ``span`` only those
    on it, and drawn ``px`` tall only those TICK_PX apart (the peaks first, which
    give the scale; ±tau are also the dashed lines the legend names)."""
    tau = max(ev.params.tau_long, ev.params.tau_lat)
    j = np.concatenate((ev.j_long, ev.j_lat))
    peak = float(np.abs(j).max())
    marks = [tau, -tau, 0.0]
    if peak > 2 * tau:
        sides = [float(f"{v:.1g}") for v in (j.max(), j.min()) if abs(v) > 2 * tau]
        top = float(f"{peak:.1g}")
        marks = sides + [top, -top, 0.0] + ([tau, -tau] if top < 4 * tau else [])  # ±tau dashed
    if span is not None:  # only those on the axis (a label beyond it lands on the time axis)
        marks = [v for v in marks if span[0] <= v <= span[1]]
    ticks = tuple(sorted(set(marks)))
    if span is not None and px is not None:
        ticks = spaced(dict.fromkeys(marks), float, span[1] - span[0], px)
    return {"splits": ticks, "values": tuple(f"{v:g}".replace("-", "−") for v in ticks)}


def fits(label: str, plot_px: float) -> bool:
    """Whether a value axis's rotated ``label`` (bold 12 px type, about LABEL_CHAR_PX
    a character) fits beside a plot area ``plot_px`` tall: uPlot centres it on the
    area and the canvas cuts what passes its top."""
    return len(label) * LABEL_CHAR_PX <= plot_px + 2 * PADDING[0]


def jerk_legend(ev: tv.Evaluation, t_now: float) -> str:
    p = ev.params
    vals = [value_at(ev.t, j, t_now) for j in (ev.j_long, ev.j_lat)]
    tau = (
        f"±τ {p.tau_long:g} m/s³"
        if p.tau_long == p.tau_lat
        else f"±τ_long {p.tau_long:g}, ±τ_lat {p.tau_lat:g} m/s³"
    )
    return " ".join(
        (
            swatch(J_LONG, f"j_long <b>{num(vals[0], 'm/s³', sign=True)}</b>"),
            swatch(J_LAT, f"j_lat <b>{num(vals[1], 'm/s³', sign=True)}</b>"),
            swatch(THRESHOLD, tau, dash=True),
            dot("peaks"),
        )
    )


# --- beta, convergence, compare --------------------------------------------


def beta_plot(ev: tv.Evaluation) -> dict:
    """log10 beta(x) around the current max Int, with that point marked. A linear axis
    of log10 with decade ticks (uPlot draws the NaN of a log-scaled marker series)."""
    p = ev.params.beta
    worst = ev.worst
    m = worst.max_int if worst is not None else 0.0
    x = np.linspace(min(-5.0, m - 1.0), max(1.0, min(m + 0.5, 20.0)), 200)
    x = np.insert(x, np.searchsorted(x, m), m)
    y_all = np.log10(tv.beta(x, p.M, p.p, p.alpha))
    marker = np.where(x == m, y_all, np.nan)
    series = (
        uplot.Series(label="Int"),
        line_series("log10 β", EGO),
        uplot.Series(
            label="max Int",
            stroke=hex_color(TERM_COLORS["safety"]),
            width=0,
            points=uplot.Series_Points(show=True, size=10, fill=hex_color(TERM_COLORS["safety"])),
        ),
    )
    lo, hi = float(y_all.min()), float(y_all.max())
    decades = np.arange(np.floor(lo), np.ceil(hi) + 1)
    step = max(1, int(np.ceil(decades.size / 5)))  # at most ~5 labelled decades
    ticks = tuple(float(d) for d in decades[::step])
    names = tuple(f"1e{int(d)}" if abs(d) > 2 else f"{10**d:g}" for d in decades[::step])
    scale = uplot.Scale(auto=False, range=(lo - 0.3, hi + 0.3 + 0.08 * (hi - lo)))
    return spec(
        (x, y_all, marker),
        series,
        "β (log)",
        x_label="Int (m² or −m)",
        y_scale=scale,
        splits=ticks,
        values=tuple(n.replace("-", "−") for n in names),
    )


def convergence_plot(
    best: list[float], terms: Breakdown | None = None, selected: int | None = None
) -> dict:
    """log10 of the best Q so far per iteration; with ``terms`` (the best particle's
    Breakdown per iteration, after the run) also log10 of each of its terms, so the
    trade the swarm made shows. Floored as in recordings (uPlot bridges NaN gaps,
    so a zero term is drawn on the floor). ``selected``: the iteration's cursor."""
    it = np.arange(len(best), dtype=float)
    ys = [log10_floored(best)]
    series = [uplot.Series(label="iteration"), line_series("log10 best Q", BEST_Q, 3)]
    if terms is not None:
        o = terms.terms
        for t in TERMS:
            ys.append(log10_floored(t.of(o)))
            series.append(line_series(t.symbol, TERM_COLORS[t.key], 1.5))
    if it.size < 2:  # uPlot needs two x values
        it = np.array([0.0, 1.0])
        ys = [np.r_[y, y][:2] if y.size else np.full(2, np.nan) for y in ys]
    data = with_cursor(it, ys, float(selected if selected is not None else it[-1]))
    series.append(line_series("selected", CURSOR, 1.5))
    return spec(data, tuple(series), "log10", x_label="iteration")


def convergence_legend(terms: Breakdown | None) -> str:
    parts = [swatch(BEST_Q, "best Q")]
    if terms is not None:
        parts += [swatch(TERM_COLORS[t.key], t.symbol) for t in TERMS]
    return " ".join(parts) + ' <span class="tv-muted">(log10, floor −3)</span>'


# the candidates' lines: greys in three line styles (never an opponent's or the ego's hue)
CANDIDATE_STYLES: tuple[tuple[RGB, tuple[float, ...] | None], ...] = (
    (CANDIDATE, None),
    ((30, 41, 59), (6, 3)),
    (CANDIDATE, (1.5, 3)),
    ((30, 41, 59), None),
    ((156, 163, 175), (6, 3)),
)


def track_styles(names: list[str]) -> dict[str, tuple[RGB, tuple[float, ...] | None]]:
    """Colour and dash per compared track: original blue, optimized purple, the
    scenario's candidates and uploads greys in distinct line styles."""
    out, k = {}, 0
    for name in names:
        if name.startswith("original"):
            out[name] = (EGO, None)
        elif name == "optimized":
            out[name] = (OPTIMIZED, None)
        else:
            out[name] = CANDIDATE_STYLES[k % len(CANDIDATE_STYLES)]
            k += 1
    return out


COMPARED = (
    ("speed", "v (m/s)"),
    ("int", "max Int"),
    ("j_long", "j_long (m/s³)"),
    ("j_lat", "j_lat (m/s³)"),
)


def compare_signal(e: tv.Evaluation, key: str) -> np.ndarray:
    """A compared signal on the track's own steps: speed, the largest Int over the
    opponents at each step (NaN where none is present), j_long or j_lat."""
    if key != "int":
        return getattr(e, key)
    env = np.full(e.t.size, -np.inf)
    for p in e.pairs:
        np.maximum.at(env, p.steps, p.int)
    return np.where(np.isfinite(env), env, np.nan)


def compare_lines(evals: dict[str, tv.Evaluation]) -> dict[str, tuple]:
    """Per compared signal: the common time axis (s), every track's values on it
    (NaN outside the track), ±tau for the jerks, and the series styles."""
    t = np.unique(np.concatenate([e.t for e in evals.values()]))
    styles = track_styles(list(evals))
    first = next(iter(evals.values())).params
    out = {}
    for key, label in COMPARED:
        ys = []
        for e in evals.values():
            y = np.interp(t, e.t, compare_signal(e, key))
            y[(t < e.t[0]) | (t > e.t[-1])] = np.nan
            ys.append(y)
        series = [uplot.Series(label="t (s)")]
        series += [line_series(name, c, dash=d) for name, (c, d) in styles.items()]
        if key in ("j_long", "j_lat"):
            tau = first.tau_long if key == "j_long" else first.tau_lat
            ys += [np.full(t.size, tau), np.full(t.size, -tau)]
            series += [line_series(f"{sign}τ", THRESHOLD, 1, dash=(4, 4)) for sign in "+−"]
        series.append(line_series("now", CURSOR, 1.5))
        out[key] = (label, t, ys, tuple(series))
    return out


def compare_plots(lines: dict[str, tuple], t_now: float) -> dict[str, dict]:
    """v(t), max Int(t) (arcsinh axis, as in the Readout), j_long(t) and j_lat(t) with
    ±tau of every compared track (:func:`compare_lines`), with the time cursor."""
    out = {}
    for key, (label, t, ys, series) in lines.items():
        data = with_cursor(t, ys, t_now)
        extra: dict = {}
        if key == "int":
            scale, ticks = int_scale(data[1:-1])
            extra = {"y_scale": scale, **ticks}
        out[key] = spec(data, series, label, **extra)
    return out


def compare_legend(names: list[str]) -> str:
    styles = track_styles(names)
    keys = [swatch(c, html.escape(n), dash=d is not None) for n, (c, d) in styles.items()]
    return " ".join(keys) + ' <span class="tv-muted">· dashed grey: ±τ</span>'


# the decision-vs-parameter strip: arrival and standing time (s, left), max Int (right);
# greys and black, apart from T_global in the optimized track's purple (it is that
# track's arrival) and the overlap marks in the overlap red
SWEEP_ARRIVAL, SWEEP_STAND, SWEEP_INT = OPTIMIZED, (100, 116, 139), (55, 65, 81)
FLIP, OVERLAP_MARK = "#111827", "#dc2626"


def _second_ticks(lo: float, hi: float) -> tuple[float, ...]:
    """About four round ticks (s) within [lo, hi]."""
    step = max(float(np.ceil(((hi - lo) / 4) / 2) * 2), 1.0)  # an even number of seconds
    return tuple(float(v) for v in np.arange(np.ceil(lo / step) * step, hi + 1e-9, step))


def sweep_axis(v: np.ndarray) -> tuple[np.ndarray, bool]:
    """Where a sweep's values (n,) sit on the strip's x axis, and whether it is a
    log axis: log10 of log-spaced values, a leading 0 one step left of the first."""
    rest = v[1:] if v.size > 2 and v[0] == 0 else v
    ratio = np.diff(np.log(rest)) if np.all(rest > 0) else np.zeros(0)
    if not (ratio.size and np.allclose(ratio, ratio[0]) and ratio[0] > 0):
        return v, False
    x = np.log10(rest)
    return (np.r_[x[0] - (x[1] - x[0]), x] if rest is not v else x), True


def sweep_plot(sw, current: float | None, labels: dict[str, str] | None = None) -> dict:
    """A :class:`~trajeval_viz.optimization.sweep.Sweep` against its parameter:
    T_global and the standing time (s, left axis), max Int (arcsinh, right
    axis); open dots where the decision has flipped (the first value with the
    new decision), red dots where the zones overlap (max Int > 0); the current
    value as a cursor. Log-spaced sweeps are drawn on log10 of the value with
    the values as tick labels; ``labels`` name the parameters. ``sw`` None: an
    empty strip."""
    if sw is None or len(sw.values) < 2:
        v = x = np.array([0.0, 1.0])
        ys, log = [np.full(2, np.nan)] * 5, False
        name = "parameter"
    else:
        v = np.asarray(sw.values, float)
        x, log = sweep_axis(v)
        flips = np.full(v.size, np.nan)
        flips[sw.flips] = sw.t_global[sw.flips]
        overlaps = np.where(sw.max_int > 0, sw.max_int, np.nan)
        ys = [sw.t_global, sw.stop_s, flips, sw.max_int, overlaps]
        name = (labels or {}).get(sw.name, sw.name)
    if current is None:
        at = float(x[-1])
    elif log:  # a value at or below 0 sits on the leading 0
        at = float(np.log10(current)) if current > 0 else float(x[0])
    else:
        at = float(current)
    at = float(np.clip(at, x[0], x[-1]))
    data = with_cursor(x, ys, at)
    seconds_hi = float(np.nanmax(np.r_[ys[0], ys[1], 1.0]))
    seconds = (0.0, seconds_hi * 1.15)
    int_scale_, int_ticks = int_scale([ys[3]], count=3)
    axis_x = {"label": name, "labelSize": 18, "size": 36}
    if log:
        zero = v[0] == 0  # a log sweep from 0: the 0 one step left of the first decade
        ticks = np.arange(np.ceil(x[1] if zero else x[0]), np.floor(x[-1]) + 1)
        splits = ([float(x[0])] if zero else []) + [float(t) for t in ticks]
        axis_x |= {
            "label": f"{name}, log scale",
            "splits": tuple(splits),
            "values": (("0",) if zero else ()) + tuple(f"{10**t:g}" for t in ticks),
        }
    plain = uplot.Series_Points(show=False)
    series = (
        uplot.Series(label=name),
        uplot.Series(label="T_global", stroke=hex_color(SWEEP_ARRIVAL), width=2.5, points=plain),
        uplot.Series(
            label="standing", stroke=hex_color(SWEEP_STAND), width=2, dash=(5, 3), points=plain
        ),
        _dots("flip", FLIP),
        uplot.Series(
            label="max Int", stroke=hex_color(SWEEP_INT), width=1.5, scale="int", points=plain
        ),
        uplot.Series(
            label="overlap",
            stroke=OVERLAP_MARK,
            width=0,
            scale="int",
            points=uplot.Series_Points(show=True, size=7, fill=OVERLAP_MARK, stroke=OVERLAP_MARK),
        ),
        uplot.Series(label="current", stroke=CURSOR, width=1.5, points=plain),
    )
    s_ticks = _second_ticks(*seconds)
    scales = {
        "x": x_scale(x),
        "y": uplot.Scale(auto=False, range=seconds),
        "int": int_scale_,
    }
    axes = (
        uplot.Axis(**axis_x),
        tick_axis("time (s)", s_ticks, SECONDS_AXIS),
        int_axis(int_ticks),
    )
    return props(data, series, scales, axes)


_RELATION_WORDS = {"yields": "yields to", None: "no crossing path with"}


def _runs(values: np.ndarray, mask: np.ndarray) -> list[str]:
    """'[a, b]' (or 'a' alone) for each run of consecutive values where ``mask``."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return [
        f"{values[i]:.3g}" if i == j - 1 else f"[{values[i]:.3g}, {values[j - 1]:.3g}]"
        for i, j in zip(edges[::2], edges[1::2], strict=True)
    ]


def sweep_verdict(sw, labels: dict[str, str] | None = None) -> str:
    """What the strip shows, in one sentence that agrees with its marks: where the
    decision flips (or that it is the same throughout, and which), then where
    the zones overlap (the red dots: max Int > 0) or that they stay apart."""
    name = (labels or PARAM_LABELS).get(sw.name, sw.name)
    v = np.asarray(sw.values, float)
    if sw.flips:
        decided = sw.flip_text()
        decided = decided[0].upper() + decided[1:]
    else:
        d = sw.decisions[0]
        words = (
            f"{_RELATION_WORDS.get(d.relation, d.relation)} {short_id(d.other)}"
            if d.other is not None
            else "no opponent"
        )
        decided = f"The decision is the same over {name} in [{v[0]:.3g}, {v[-1]:.3g}]: {words}"
    overlap = np.asarray(sw.max_int, float) > 0
    if overlap.all():
        zones = "the zones overlap at every value (red dots)"
    elif overlap.any():
        zones = f"the zones overlap over {name} {', '.join(_runs(v, overlap))} (red dots)"
    elif np.isfinite(sw.max_int).any():
        zones = "the zones stay apart at every value"
    else:
        return decided
    return f"{decided}; {zones}"


def sweep_legend(sw) -> str:
    """The strip's legend, and what it shows (:func:`sweep_verdict`)."""
    keys = " ".join(
        (
            swatch(SWEEP_ARRIVAL, "T_global (s)"),
            swatch(SWEEP_STAND, "standing (s)", dash=True),
            swatch(SWEEP_INT, "max Int (right)"),
            '<span class="tv-key">○ flip</span>',
            f'<span class="tv-key" style="color:{OVERLAP_MARK}">● zones overlap</span>',
        )
    )
    if sw is None:
        return keys
    return f"{keys}<br><b>{html.escape(sweep_verdict(sw))}</b>"

"""uPlot specs of the closed-loop mode: the decision over the ticks and the
prediction error over the ticks, with their HTML legends (as app/plots.py's)."""

from __future__ import annotations

import html

import numpy as np
from viser import uplot

import trajeval_viz as tv
from trajeval_viz.palette import CANDIDATE, EGO, OPPONENTS, RGB, hex_color

from . import plots
from .fmt import num, short_id
from .replays import tick_at

ARRIVAL, MAX_INT = EGO, (55, 65, 81)  # the plan's arrival in the plan's colour; max Int grey
MAX_INT_DASH = (5, 3)  # px: max Int dashed, the arrival solid
BAND = 0.93  # where the who-goes-first dots sit on the strip's hidden 0..1 scale
OVERLAP_ROW = 0.81  # the row below it: a red dot where a tick's plan overlaps a prediction
ERROR_SERIES = 4  # opponents in the prediction-error plot


def _first(d) -> str | None:
    """Who passes the crossing first at a tick: 'ego', the opponent's id, None."""
    return d.first if d.relation is not None else None


def _overlaps(d) -> bool:
    """Whether a tick's plan overlaps a prediction as its decision says it: the
    exact max Int where it and the Int method disagree, else the method's."""
    value = d.exact_max_int if d.exact_max_int is not None else d.max_int
    return value is not None and value > 0


def _x(replay: tv.Replay) -> tuple[np.ndarray, uplot.Scale]:
    """The ticks' times (s) and an x scale spanning the executed track."""
    x = np.array([tk.t for tk in replay.ticks])
    end = max(float(replay.executed.t[-1]), float(x[-1]) + 1e-3)
    pad = 0.01 * (end - x[0])
    return x, uplot.Scale(time=False, auto=False, range=(float(x[0]) - pad, end + pad))


def round_ticks(lo: float, hi: float, most: int = 4) -> tuple[float, ...]:
    """About ``most`` round ticks (s) within [lo, hi], 0.5 s apart or more."""
    span = hi - lo
    step = next((v for v in (0.5, 1, 2, 5, 10, 20, 50, 100) if span / v <= most), 200.0)
    return tuple(float(v) for v in np.arange(np.ceil(lo / step) * step, hi + 1e-9, step))


def _with_now(x, lines, dots, t_now, lo, hi) -> tuple[np.ndarray, ...]:
    """Insert (t_now, t_now) into x: lines interpolated there, dots absent; then
    the cursor series from ``lo`` to ``hi`` there."""
    k = int(np.searchsorted(x, t_now))
    xs = np.insert(x, k, [t_now, t_now])
    out = [np.insert(y, k, [plots.value_at(x, y, t_now, k)] * 2) for y in lines]
    out += [np.insert(y, k, [np.nan, np.nan]) for y in dots]
    cursor = np.full(xs.size, np.nan)
    cursor[k], cursor[k + 1] = lo, hi
    return (xs, *out, cursor)


def _points(label: str, color: str, size: float, fill: str, scale: str = "band"):
    return uplot.Series(
        label=label,
        stroke=color,
        width=0,
        scale=scale,
        points=uplot.Series_Points(show=True, size=size, fill=fill, width=2, stroke=color),
    )


def first_colors(replay: tv.Replay, colors: dict[str, RGB]) -> dict[str, RGB]:
    """The band's categories in order: 'ego' (blue), then each opponent that passes
    first at some tick (its colour)."""
    out: dict[str, RGB] = {"ego": EGO}
    for tk in replay.ticks:
        f = _first(tk.decision)
        if f is not None and f not in out:
            out[f] = colors.get(f, OPPONENTS[0])
    return out


Base = tuple  # (x, lines, dots, cursor low, cursor high): a plot's data without its cursor


def with_now(base: Base, t_now: float) -> tuple[np.ndarray, ...]:
    """A plot's data (see :data:`Base`) with the cursor at ``t_now`` (s)."""
    return _with_now(*base[:3], t_now, *base[3:])


def strip_base(replay: tv.Replay | None, colors: dict[str, RGB]) -> Base:
    """The strip's series (see :func:`decision_strip`) at the ticks' times:
    lines arrival, max Int; dots overlap (a row), one per first-passer, no
    crossing, flips (the top row)."""
    if replay is None or len(replay.ticks) < 2:
        nan = np.full(2, np.nan)
        return np.array([0.0, 1.0]), [nan, nan], [nan, nan, nan], -1e9, 1e9
    x = np.array([tk.t for tk in replay.ticks])
    ds = [tk.decision for tk in replay.ticks]
    arrival = np.array([np.nan if tk.arrival is None else tk.arrival for tk in replay.ticks])
    max_int = np.array([np.nan if d.max_int is None else d.max_int for d in ds])
    who = [_first(d) for d in ds]
    bands = [np.where([w == f for w in who], BAND, np.nan) for f in first_colors(replay, colors)]
    none = np.where([w is None for w in who], BAND, np.nan)
    rings = np.full(x.size, np.nan)
    rings[replay.flips()] = BAND
    overlap = np.where([_overlaps(d) for d in ds], OVERLAP_ROW, np.nan)
    return x, [arrival, max_int], [overlap, *bands, none, rings], -1e9, 1e9


def decision_strip(
    replay: tv.Replay | None, t_now: float, colors: dict[str, RGB], base: Base | None = None
) -> dict:
    """The decision at every tick: the plan's arrival (scenario time, s, left,
    solid), the max Int of the plan against the predictions (arcsinh, right,
    dashed), who passes first (a dot per tick along the top, in the ego's or
    the opponent's colour, hollow grey without a predicted crossing), rings at
    the flips, and below that row a red dot at each tick whose plan overlaps a
    prediction; the current time as a cursor. None: an empty strip. ``base``:
    :func:`strip_base`, if already made."""
    base = base or strip_base(replay, colors)
    x, (arrival, max_int) = base[0], base[1]
    if replay is None or len(replay.ticks) < 2:
        scale_x, firsts = plots.x_scale(x), {}
    else:
        scale_x, firsts = _x(replay)[1], first_colors(replay, colors)
    known = arrival[np.isfinite(arrival)]
    lo_t, hi_t = (float(known.min()), float(known.max())) if known.size else (0.0, 1.0)
    span = max(hi_t - lo_t, 2.0)
    seconds = (lo_t - 0.1 * span, hi_t + 0.5 * span)  # headroom: the two rows above the line
    data = with_now(base, t_now)
    int_scale, int_ticks = plots.int_scale([max_int], count=3)
    s_ticks = round_ticks(*seconds)
    plain = uplot.Series_Points(show=False)
    series = (
        uplot.Series(label="tick t (s)"),
        uplot.Series(label="arrival", stroke=hex_color(ARRIVAL), width=2, points=plain),
        uplot.Series(
            label="max Int",
            stroke=hex_color(MAX_INT),
            width=1.5,
            dash=MAX_INT_DASH,
            scale="int",
            points=plain,
        ),
        _points("overlap", plots.OVERLAP_MARK, 7, plots.OVERLAP_MARK),
        *(_points(f, hex_color(c), 7, hex_color(c)) for f, c in firsts.items()),
        _points("no crossing", hex_color(CANDIDATE), 7, "#ffffff"),
        _points("flip", plots.FLIP, 14, "rgba(0,0,0,0)"),
        uplot.Series(label="now", stroke=plots.CURSOR, width=1.5, points=plain),
    )
    scales = {
        "x": scale_x,
        "y": uplot.Scale(auto=False, range=seconds),
        "int": int_scale,
        "band": uplot.Scale(auto=False, range=(0.0, 1.0)),
    }
    axes = (
        uplot.Axis(label="tick t (s)", labelSize=18, size=36),
        plots.tick_axis("arrival (s)", s_ticks, plots.SECONDS_AXIS),  # 11 chars fit 108 px
        plots.int_axis(int_ticks),
    )
    return plots.props(data, series, scales, axes)


def strip_legend(replay: tv.Replay | None, colors: dict[str, RGB]) -> str:
    """The strip's keys: the arrival and max Int lines, who passes first, flips."""
    firsts = first_colors(replay, colors) if replay is not None else {"ego": EGO}
    dots = "".join(
        f'<span class="tv-key" style="color:{hex_color(c)}">● '
        f"{'ego' if f == 'ego' else html.escape(short_id(f))}</span>"
        for f, c in firsts.items()
    )
    return " ".join(
        (
            plots.swatch(ARRIVAL, "plan's arrival (left)"),
            plots.swatch(MAX_INT, "its max Int vs predictions (right)", dash=True),
            f'<span class="tv-key">top row, who goes first: {dots}'
            '<span style="color:#6b7280">○ no crossing</span></span>',
            f'<span class="tv-key" style="color:{plots.OVERLAP_MARK}">● below it: the plan '
            "overlaps a prediction</span>",
            '<span class="tv-key">◯ flip</span>'
            if replay is None or replay.flips()
            else '<span class="tv-key"><b>no flip</b>: the loop never changed its mind</span>',
        )
    )


def error_opponents(replay: tv.Replay, colors: dict[str, RGB]) -> list[str]:
    """The opponents the error plot shows: those a tick's decision judged (first
    seen first), then the nearest to the ego (the colours' order), at most
    ``ERROR_SERIES``, each with an error at some tick."""
    judged = [tk.decision.other for tk in replay.ticks if tk.decision.other is not None]
    has = {o for tk in replay.ticks for o, e in tk.errors.items() if e.ade is not None}
    ranked = list(dict.fromkeys(judged + list(colors)))
    return [o for o in ranked if o in has][:ERROR_SERIES]


def _errors(replay: tv.Replay, other: str) -> tuple[np.ndarray, np.ndarray]:
    """ADE and FDE (m) of ``other``'s prediction at every tick, NaN where none."""
    values = [tk.errors.get(other) for tk in replay.ticks]
    ade = np.array([np.nan if e is None or e.ade is None else e.ade for e in values])
    fde = np.array([np.nan if e is None or e.fde is None else e.fde for e in values])
    return ade, fde


def error_base(replay: tv.Replay | None, colors: dict[str, RGB]) -> Base:
    """ADE and FDE (m) of each of :func:`error_opponents` at the ticks' times."""
    if replay is None or len(replay.ticks) < 2:
        return np.array([0.0, 1.0]), [np.full(2, np.nan)], [], 0.0, 1.15
    x = np.array([tk.t for tk in replay.ticks])
    ys = [e for other in error_opponents(replay, colors) for e in _errors(replay, other)]
    ys = ys or [np.full(x.size, np.nan)]
    peak = float(np.nanmax(np.r_[np.concatenate(ys), 1.0]))
    return x, ys, [], 0.0, peak * 1.15


def error_plot(
    replay: tv.Replay | None, t_now: float, colors: dict[str, RGB], base: Base | None = None
) -> dict:
    """ADE (solid) and FDE (dashed) over the horizon of each shown opponent's
    prediction (m) at every tick, in the opponent's colour. ``base``:
    :func:`error_base`, if already made."""
    base = base or error_base(replay, colors)
    shown = error_opponents(replay, colors) if replay is not None and len(replay.ticks) > 1 else []
    series = [
        line
        for other in shown
        for line in (
            plots.line_series(f"ADE {other}", colors.get(other, OPPONENTS[0])),
            plots.line_series(f"FDE {other}", colors.get(other, OPPONENTS[0]), 1.5, (5, 3)),
        )
    ] or [plots.line_series("–", CANDIDATE)]
    scale_x = _x(replay)[1] if shown else plots.x_scale(base[0])
    top = base[4]
    peak = top / 1.15
    data = with_now(base, t_now)
    mark = float(f"{peak:.1g}")  # one round tick below the peak
    ticks = (0.0, mark) if mark <= peak else (0.0, mark / 2)
    series = (
        uplot.Series(label="tick t (s)"),
        *series,
        plots.line_series("now", plots.CURSOR, 1.5),
    )
    axes = (
        uplot.Axis(size=24),
        plots.tick_axis("error (m)", ticks),
    )
    scales = {"x": scale_x, "y": uplot.Scale(auto=False, range=(0.0, top))}
    return plots.props(data, series, scales, axes)


def error_legend(replay: tv.Replay | None, t_now: float, colors: dict[str, RGB]) -> str:
    """Each shown opponent's ADE and FDE at the tick in force."""
    if replay is None:
        return '<span class="tv-muted">ADE / FDE of every prediction over the horizon</span>'
    tick = tick_at(replay, t_now)
    parts = []
    for other in error_opponents(replay, colors):
        e = tick.errors.get(other)
        now = (
            f"{num(e.ade, 'm')} / {num(e.fde, 'm')}"
            if e is not None and e.ade is not None
            else "not predicted"
        )
        parts.append(
            plots.swatch(
                colors.get(other, OPPONENTS[0]),
                f"{html.escape(short_id(other))} <b>{now}</b>",
                title=other,
            )
        )
    if not parts:
        return '<span class="tv-muted">no opponent predicted over the ticks</span>'
    oracle = " (0 by construction: an oracle prediction)" if replay.prediction == "log" else ""
    return (
        " ".join(parts)
        + f' <span class="tv-muted">ADE / FDE (dashed) at {tick.t:.1f} s{oracle}</span>'
    )

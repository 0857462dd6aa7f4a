"""The surrogate safety measures of every evaluated pair, from one table.

``MEASURES`` is the table: each entry names a pair summary (its JSON key and
batch column), its unit, what it means, how a pair reduces it (``min`` or
``max`` of a per-step series, or ``pair``: one value of the two whole tracks),
its better direction, and the function that computes it. The evaluation's
JSON, the CLI table, the batch columns and ``top --by``, the recordings, the
named moments and the debugger's readout all read this table, so adding a
measure is one entry here plus its function. docs/metrics.md defines each one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the table is read by the command line's start-up: numpy on first use
    import numpy as np

    from .safety.headway import Path
    from .safety.steps import AgentStates

    Array = np.ndarray


@dataclass(frozen=True)
class PairSteps:
    """The egos and their opponents on every time step of every pair, flat ((m,),
    pairs one after the other, the pairs of one ego together): states of both
    (m, rad, m/s), footprints (m), the ego's arc length along its own path (m);
    ``paths`` each ego's path (:func:`~.safety.headway.agent_path`) with the
    range [start, stop) of its pair-steps."""

    ego: tuple[Array, ...]  # x, y, heading, speed, length, width
    other: tuple[Array, ...]
    s_ego: Array
    paths: tuple[tuple[Path, int, int], ...]


SeriesFn = Callable[[PairSteps, "dict[str, Array]"], "Array"]
PairFn = Callable[["list[AgentStates]", "Array", "Array"], list[tuple[float, float | None]]]


@dataclass(frozen=True)
class Measure:
    """One row of the table. key: the pair summary (JSON key, batch column); at:
    the key of the time (s) it is reached (None: not told); series: the name of
    the per-step values it reduces (``PairResult.<series>``), None for a
    whole-pair measure; reduce: ``min``, ``max`` or ``pair``; better:
    ``higher`` or ``lower``; never: its value when nothing happens (a summary
    equal to it has no time); moment: the named moment's label, if any; fn: a
    :data:`SeriesFn` (batched over all pair steps; earlier series passed in) or
    a :data:`PairFn`."""

    key: str
    label: str
    unit: str
    description: str
    reduce: str
    better: str
    never: float
    fn: Callable[..., Any]
    series: str | None = None
    at: str | None = None
    moment: str | None = None


def _ttc(s: PairSteps, _: dict[str, Array]) -> Array:
    from .safety.surrogate import ttc

    return ttc(*s.ego, *s.other)


def _drac(s: PairSteps, done: dict[str, Array]) -> Array:
    from .safety.surrogate import drac

    return drac(*s.ego, *s.other, precomputed=done["ttc"])


def _headway(s: PairSteps, _: dict[str, Array]) -> Array:
    import numpy as np

    from .safety.headway import headway

    x, y, _h, _v, length, width = s.other
    out = np.empty(x.size)
    for path, a, b in s.paths:  # each ego along its own path
        out[a:b] = headway(
            path, s.s_ego[a:b], s.ego[4][a], s.ego[5][a], x[a:b], y[a:b], length[a:b], width[a:b]
        )
    return out


def _time_headway(s: PairSteps, done: dict[str, Array]) -> Array:
    import numpy as np

    gap, speed = done["headway"], s.ego[3]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = gap / speed
    return np.where(np.isinf(gap), np.inf, np.where(gap == 0, 0.0, out))


def _pet(
    tracks: list[AgentStates], first: Array, second: Array
) -> list[tuple[float, float | None]]:
    from .safety.encroachment import pet_pairs

    return [(p.value, p.t) for p in pet_pairs(tracks, first, second)]


MEASURES: tuple[Measure, ...] = (
    Measure(
        "min_ttc",
        "min TTC",
        "s",
        "2-D time to collision: first contact of the two footprints (oriented boxes) "
        "if both kept their velocity; 0 overlapping, inf never",
        "min",
        "higher",
        math.inf,
        _ttc,
        series="ttc",
        at="t_min_ttc",
        moment="min TTC",
    ),
    Measure(
        "drac_max",
        "max DRAC",
        "m/s²",
        "deceleration rate to avoid the crash: |Δv|² / (2 · distance to collision "
        "along Δv); 0 never touching, inf overlapping",
        "max",
        "lower",
        0.0,
        _drac,
        series="drac",
        at="t_drac_max",
    ),
    Measure(
        "pet",
        "PET",
        "s",
        "post-encroachment time: least time from one footprint leaving a position to "
        "the other reaching it; negative when both held it at once, inf never shared",
        "pair",
        "higher",
        math.inf,
        _pet,
        at="t_pet",
        moment="min PET",
    ),
    Measure(
        "min_headway",
        "min HW",
        "m",
        "headway: the gap from the ego's front to the rear of the other ahead, along the "
        "ego's path; "
        "inf when not ahead on it",
        "min",
        "higher",
        math.inf,
        _headway,
        series="headway",
        at="t_min_headway",
    ),
    Measure(
        "min_time_headway",
        "min THW",
        "s",
        "time headway: the headway over the ego's speed; inf when not ahead on the path",
        "min",
        "higher",
        math.inf,
        _time_headway,
        series="time_headway",
        at="t_min_time_headway",
    ),
)

SUMMARY_KEYS: tuple[str, ...] = tuple(
    k for m in MEASURES for k in (m.key, m.at) if k is not None
)  # the pair summaries in JSON and batch columns
SERIES: tuple[str, ...] = tuple(m.series for m in MEASURES if m.series)
LOW_IS_WORSE: tuple[str, ...] = tuple(m.key for m in MEASURES if m.better == "higher")


def measure(key: str) -> Measure | None:
    """The table's entry of a summary key (or its time's key), else None."""
    for m in MEASURES:
        if key in (m.key, m.at):
            return m
    return None


def series_values(steps: PairSteps) -> dict[str, Array]:
    """Every per-step series of the table over all pair steps, (m,) each."""
    import numpy as np

    out: dict[str, Array] = {}
    for m in MEASURES:
        if m.series:
            out[m.series] = np.asarray(m.fn(steps, out), dtype=float)
    return out


def pair_values(
    tracks: list[AgentStates], first: Array, second: Array
) -> dict[str, list[tuple[float, Any]]]:
    """Every whole-pair measure of the table over the pairs k of ``tracks``
    (``tracks[first[k]]`` against ``tracks[second[k]]``; ``first``, ``second`` (p,)
    indices), all pairs in one batch: (value, time) per pair."""
    return {m.key: m.fn(tracks, first, second) for m in MEASURES if m.reduce == "pair"}


def summaries(
    series: dict[str, Array], t: Array, counts: list[int], whole: dict[str, list]
) -> list[dict[str, float | None]]:
    """Every pair's summaries: its series (flat over all pairs, ``counts`` steps each,
    on the times ``t``, s) reduced as the table says, each segment at once, and its
    whole-pair values ``whole`` (key: (value, time) per pair); all None for a pair
    that never coexists (no steps)."""
    import numpy as np

    from .safety.runs import first_extreme

    n = len(counts)
    sizes = np.asarray(counts, dtype=int)
    has = np.flatnonzero(sizes > 0)
    starts = (np.cumsum(sizes) - sizes)[has]
    out: list[dict[str, float | None]] = [{} for _ in range(n)]
    for m in MEASURES:
        values: list[float | None] = [None] * n
        times: list[float | None] = [None] * n
        if m.reduce == "pair":
            for k in has:
                values[k], times[k] = whole[m.key][k]
        elif has.size:
            ufunc = np.minimum if m.reduce == "min" else np.maximum
            ext, first = first_extreme(series[m.series], starts, ufunc)  # and its first step
            for k, e, i in zip(has.tolist(), ext.tolist(), first.tolist(), strict=True):
                values[k], times[k] = e, (None if e == m.never else float(t[i]))
        for k in range(n):
            out[k][m.key] = None if values[k] is None else float(values[k])
            if m.at:
                out[k][m.at] = times[k]
    return out


def worst_first(key: str) -> Callable[[float], float]:
    """The sort key that puts a column's worst value first: the table's measures by
    their better direction, every other column largest first."""
    m = measure(key)
    if m is not None and m.key == key and m.better == "higher":
        return lambda v: v
    return lambda v: -v

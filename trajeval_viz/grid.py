"""Every agent of a scenario on one clock, and the pair-steps of many (ego, other)
pairs in one flat batch: the alignment, zones and per-pair reductions that
:func:`~trajeval_viz.evaluation.evaluate` and the all-pairs scan share.

An agent is aligned on a clock ``t`` (s, increasing) as :func:`align` says:
linearly interpolated between its samples, a time in a gap longer than
``MAX_GAP_STEPS`` of its usual steps left out. An agent whose samples are a run
of consecutive clock times (Waymo tracks on their common timestamps, an ego on
its own clock) is a copy of its samples, without interpolating (``np.interp``
at a sample returns that sample, so the values are the same). A pair (ego e,
other o) is evaluated on e's own samples where o is aligned, as ``evaluate``
pairs them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .safety.runs import first_extreme, run_starts
from .safety.shaping import beta
from .safety.steps import MAX_GAP_STEPS, AgentStates
from .safety.zone import Array, Ellipse, safety_zone
from .scenario.model import Agent, median
from .scenario.params import Params


def footprint(agent: Agent, t: Array, p: Params) -> tuple[Array, Array]:
    """The agent's length and width (m), each (T,), at the times ``t`` (s) where it
    exists: the override of ``p`` where set, else its per-sample ``sizes``
    interpolated (a footprint that changes along the track), else its own."""
    t = np.asarray(t, dtype=np.float64)
    if agent.sizes is None:
        length, width = p.footprint(agent)
    else:
        length, width = p.footprint(
            agent,
            (np.interp(t, agent.t, agent.sizes[:, 0]), np.interp(t, agent.t, agent.sizes[:, 1])),
        )
    return np.full(t.shape, length), np.full(t.shape, width)


def _eps(agent: Agent) -> float:
    """The tolerance (s) of a time at the ends of ``agent``'s track: clocks built by
    different sums of dt differ in their last bits."""
    return 1e-9 * max(1.0, abs(float(agent.t[0])), abs(float(agent.t[-1])))


def align(agent: Agent, t: Array) -> tuple[np.ndarray, Array, Array, Array, Array]:
    """The agent's state on the times ``t`` (s, (G,)) where it exists: (steps, x, y,
    heading, speed), steps the indices into ``t``.

    Linear interpolation (heading unwrapped) between the agent's samples; a
    time falling in a gap longer than 2.5 of its usual steps does not count.
    Each time is decided on its own (the result at a time does not depend on
    the others).
    """
    t = np.asarray(t, dtype=np.float64)
    eps = _eps(agent)
    inside = (t >= agent.t[0] - eps) & (t <= agent.t[-1] + eps)
    if agent.t.size > 1:
        k = np.clip(np.searchsorted(agent.t, t, side="right"), 1, agent.t.size - 1)
        gap = agent.t[k] - agent.t[k - 1]
        usual = median(np.diff(agent.t))
        exact = _close(agent.t[np.clip(k - 1, 0, None)], t) | _close(agent.t[k], t)
        inside &= (gap <= MAX_GAP_STEPS * usual) | exact
    else:
        inside &= _close(t, agent.t[0])
    steps = np.flatnonzero(inside)
    ts = t[steps]
    return (steps,) + tuple(
        np.interp(ts, agent.t, v) for v in (agent.x, agent.y, agent.heading, agent.speed)
    )


def _close(a: Array, b: Array | float) -> np.ndarray:
    """``np.isclose(a, b)`` (rtol 1e-5, atol 1e-8) of finite arrays."""
    return np.abs(a - b) <= 1e-8 + 1e-5 * np.abs(b)


def _on_clock(agent: Agent, t: Array) -> tuple[np.ndarray, tuple[Array, ...]]:
    """:func:`align` of ``agent`` on the increasing clock ``t``, without
    interpolating when its samples are the consecutive clock times t[i0:i0+n] and
    no other clock time lies within the tolerance of its ends (then align keeps
    exactly those times, and interpolates each at a sample: the sample)."""
    n, size = agent.t.size, t.size
    i0 = int(np.searchsorted(t, agent.t[0]))
    if i0 + n <= size and np.array_equal(t[i0 : i0 + n], agent.t):
        eps = _eps(agent)
        if (i0 == 0 or t[i0 - 1] < agent.t[0] - eps) and (
            i0 + n == size or t[i0 + n] > agent.t[-1] + eps
        ):
            return np.arange(i0, i0 + n), (agent.x, agent.y, agent.heading, agent.speed)
    steps, *states = align(agent, t)
    return steps, tuple(states)


@dataclass(frozen=True)
class Grid:
    """Agents on one clock ``t`` (G,), s. Per agent and step (n, G), NaN where the
    agent is not aligned: x, y (m), heading (rad), speed (m/s), the zones'
    footprint length, width (m, :func:`footprint`) and semi-axes rx, ry (m, eq. 1);
    ``aligned`` (n, G) where it is, ``own`` (n, G) where ``t`` is one of its
    samples, ``sample`` (n, G) the index of that sample; ``fixed`` (n, 2) each
    agent's own length and width (m, ``Params.footprint``: the measures')."""

    agents: list[Agent]
    t: Array
    x: Array
    y: Array
    heading: Array
    speed: Array
    length: Array
    width: Array
    rx: Array
    ry: Array
    aligned: np.ndarray
    own: np.ndarray
    sample: np.ndarray
    fixed: Array

    @staticmethod
    def of(agents: list[Agent], t: Array, p: Params) -> Grid:
        """``agents`` aligned on the increasing clock ``t`` (s), their zones
        (:func:`~.safety.zone.safety_zone`, which checks the states) on it."""
        t = np.asarray(t, dtype=np.float64)
        n, g = len(agents), t.size
        states = np.full((6, n, g), np.nan)
        aligned = np.zeros((n, g), dtype=bool)
        own = np.zeros((n, g), dtype=bool)
        for i, a in enumerate(agents):
            steps, values = _on_clock(a, t)
            states[:4, i, steps] = values
            states[4:, i, steps] = footprint(a, t[steps], p)
            aligned[i, steps] = True
            k = np.minimum(np.searchsorted(t, a.t), g - 1)
            own[i, k[t[k] == a.t]] = True
        x, y, heading, speed, length, width = states
        zones = safety_zone(
            *(v[aligned] for v in (x, y, heading, speed, length, width)), p.ttc_th, p.d_safe
        )
        rx, ry = np.full((n, g), np.nan), np.full((n, g), np.nan)
        rx[aligned], ry[aligned] = zones.rx, zones.ry
        fixed = np.array([p.footprint(a) for a in agents], dtype=float).reshape(n, 2)
        sample = np.cumsum(own, axis=1) - 1
        return Grid(
            agents, t, x, y, heading, speed, length, width, rx, ry, aligned, own, sample, fixed
        )

    def zones(self, k: np.ndarray, g: np.ndarray) -> Ellipse:
        """The zones of agents ``k`` at steps ``g`` (flat (m,), all aligned there)."""
        return Ellipse(self.x[k, g], self.y[k, g], self.rx[k, g], self.ry[k, g], self.heading[k, g])

    def states(self, k: np.ndarray, g: np.ndarray) -> tuple[Array, ...]:
        """x, y, heading, speed of agents ``k`` at steps ``g`` (flat (m,) each)."""
        return self.x[k, g], self.y[k, g], self.heading[k, g], self.speed[k, g]


@dataclass(frozen=True)
class PairBatch:
    """The pair-steps of P (ego, other) pairs of a :class:`Grid`, flat and pair after
    pair: ``ego``, ``other`` (P,) rows of the grid; per pair-step (m,): ``pair``
    its pair, ``g`` its clock step (the ego's own samples where the other is
    aligned, ascending); ``counts`` (P,) steps per pair, ``starts`` (P,) where
    each pair's steps begin."""

    ego: np.ndarray
    other: np.ndarray
    pair: np.ndarray
    g: np.ndarray
    counts: np.ndarray
    starts: np.ndarray

    @staticmethod
    def of(grid: Grid, ego: np.ndarray, other: np.ndarray) -> PairBatch:
        ego, other = np.asarray(ego, dtype=np.int64), np.asarray(other, dtype=np.int64)
        mask = grid.own[ego] & grid.aligned[other]  # (P, G)
        pair, g = np.nonzero(mask)
        counts = mask.sum(axis=1)
        return PairBatch(ego, other, pair, g, counts, np.cumsum(counts) - counts)

    @property
    def ego_rows(self) -> np.ndarray:
        """The grid row of each pair-step's ego, (m,)."""
        return self.ego[self.pair]

    @property
    def other_rows(self) -> np.ndarray:
        """The grid row of each pair-step's other, (m,)."""
        return self.other[self.pair]


@dataclass(frozen=True)
class IntSummary:
    """Each pair's Int summaries, (P,) arrays (NaN for a pair without steps):
    max Int (m² or -m) and its first time (s), the gap at the closest (m, 0 once
    overlapping), the seconds overlapping (s) and beta(max Int)."""

    max_int: Array
    t_max_int: Array
    min_gap: Array
    overlap_s: Array
    c_safe: Array
    first: np.ndarray  # (P,) the flat index of each pair's max (-1 without steps)

    def rows(self) -> list[dict[str, float | None]]:
        """Per pair: ``max_int``, ``t_max_int``, ``min_gap``, ``c_safe`` as floats
        (None for a pair without steps) and ``overlap_s`` (0 then)."""
        out = []
        for m, t, s, c in zip(
            self.max_int.tolist(), self.t_max_int.tolist(), self.overlap_s.tolist(),
            self.c_safe.tolist(), strict=True,
        ):  # fmt: skip
            if m != m:  # NaN: no steps
                out.append(
                    dict(max_int=None, t_max_int=None, min_gap=None, overlap_s=0.0, c_safe=None)
                )
            else:
                out.append(
                    dict(max_int=m, t_max_int=t, min_gap=max(0.0, -m), overlap_s=s, c_safe=c)
                )
        return out


def int_summaries(
    grid: Grid, batch: PairBatch, value: Array, overlap: np.ndarray, p: Params
) -> IntSummary:
    """The Int summaries of every pair of ``batch`` from its Int ``value`` (m,) and
    ``overlap`` (m,) flags: the first maximum per pair, and the overlap seconds
    of :func:`overlap_seconds` on the ego's usual step. A step whose Int is not
    computed may hold any value below the pair's maximum (e.g. -inf for a step
    proven farther than a gap the pair reaches elsewhere) and must not overlap."""
    n = batch.counts.size
    out = np.full((5, n), np.nan)
    first = np.full(n, -1, dtype=np.int64)
    has = np.flatnonzero(batch.counts > 0)
    if has.size:
        ext, at = first_extreme(value, batch.starts[has], np.maximum)
        first[has] = at
        out[0, has] = ext
        out[1, has] = grid.t[batch.g[at]]
        out[2, has] = np.where(ext < 0, -ext, 0.0)
        out[3, has] = 0.0
        out[4, has] = beta(ext, p.beta.M, p.beta.p, p.beta.alpha)
    for k in np.unique(batch.pair[overlap]).tolist():  # few pairs overlap
        sl = slice(batch.starts[k], batch.starts[k] + batch.counts[k])
        own_t = grid.agents[batch.ego[k]].t
        out[3, k] = overlap_seconds(grid.t[batch.g[sl]], overlap[sl], median(np.diff(own_t)))
    return IntSummary(*out, first)


def overlap_seconds(t: Array, overlap: np.ndarray, dt: float) -> float:
    """Seconds (s) the sampled zones overlap: each sample at ``t`` (s, shape (n,))
    stands for half of each interval to its neighbours, an interval counted up to
    ``dt`` (s, the track's usual step; a longer one is a gap in the data), so the
    result never exceeds the time the pair is sampled (all n samples overlapping
    give t[-1] - t[0], not n * dt)."""
    half = np.minimum(np.diff(t), dt) / 2
    weight = np.zeros(t.size)
    weight[1:] += half
    weight[:-1] += half
    return float(weight[overlap].sum())


def track_states(agent: Agent, p: Params) -> AgentStates:
    """The agent's own samples as :class:`~.safety.steps.AgentStates`, with its
    footprint of ``Params.footprint`` (m)."""
    length, width = p.footprint(agent)
    return AgentStates(
        agent.t, agent.x, agent.y, agent.heading, agent.speed, np.float64(length), np.float64(width)
    )


def pair_measures(
    grid: Grid, batch: PairBatch, p: Params
) -> tuple[dict[str, Array], list[dict[str, float | None]]]:
    """The table's measures (:data:`~.measures.MEASURES`) of every pair of ``batch``
    (the pairs of one ego consecutive): the per-step series, flat (m,) each, all
    pairs of all egos in one batch, and each pair's summaries
    (:func:`~.measures.summaries`); the whole-pair measures (PET) of every pair in
    one batch over the tracks of the rows taking part."""
    from .measures import PairSteps, pair_values, series_values, summaries
    from .safety.headway import agent_path

    e, o, g = batch.ego_rows, batch.other_rows, batch.g
    s_ego = np.empty(g.size)
    paths = []
    ends = batch.starts + batch.counts
    for a, b in _runs(batch.ego):  # the pairs [a, b) of one ego
        row = int(batch.ego[a])
        agent = grid.agents[row]
        path = agent_path(agent.x, agent.y, agent.heading)
        lo, hi = int(batch.starts[a]), int(ends[b - 1])
        s_ego[lo:hi] = path.sample_arc[grid.sample[row, g[lo:hi]]]
        paths.append((path, lo, hi))
    rows = np.unique(np.concatenate([batch.ego, batch.other]))
    tracks = [track_states(grid.agents[k], p) for k in rows.tolist()]
    whole = pair_values(
        tracks, np.searchsorted(rows, batch.ego), np.searchsorted(rows, batch.other)
    )
    steps = PairSteps(
        ego=(*grid.states(e, g), grid.fixed[e, 0], grid.fixed[e, 1]),
        other=(*grid.states(o, g), grid.fixed[o, 0], grid.fixed[o, 1]),
        s_ego=s_ego,
        paths=tuple(paths),
    )
    series = series_values(steps) if g.size else {}
    return series, summaries(series, grid.t[g], batch.counts.tolist(), whole)


def _runs(group: np.ndarray) -> list[tuple[int, int]]:
    """The [start, stop) of each run of equal consecutive values of ``group``."""
    if group.size == 0:
        return []
    starts = run_starts(group).tolist()
    return list(zip(starts, starts[1:] + [group.size], strict=True))


def int_where_it_counts(grid: Grid, batch: PairBatch, p: Params) -> tuple[Array, np.ndarray]:
    """The method's Int (m² or -m, (m,)) and overlap flags of the pair-steps of
    ``batch`` on which the pairs' :class:`IntSummary` can depend, -inf and False
    at the others, for :func:`int_summaries`.

    Each pair's step of largest upper bound (:func:`~.safety.bounds.
    interaction_upper_bound`, which holds for every method) is computed first;
    its Int is a floor of the pair's maximum, so a step whose bound is below it
    cannot be the maximum (nor tie with it), and a step whose bound is negative
    cannot overlap: only the steps bounded at or above the floor, or at or
    above 0, are computed, in one batch."""
    from .safety.bounds import interaction_upper_bound
    from .safety.interaction import interaction

    e1, e2 = grid.zones(batch.ego_rows, batch.g), grid.zones(batch.other_rows, batch.g)
    bound = interaction_upper_bound(e1, e2)
    value, overlap = np.full(bound.size, -np.inf), np.zeros(bound.size, dtype=bool)
    has = np.flatnonzero(batch.counts > 0)
    if has.size == 0:
        return value, overlap
    top = first_extreme(bound, batch.starts[has], np.maximum)[1]
    first = interaction(e1[top], e2[top], p.samples, p.method)
    floor = np.full(batch.counts.size, np.inf)
    floor[has] = first.value
    need = (bound >= floor[batch.pair]) | (bound >= 0)
    need[top] = False
    rest = interaction(e1[need], e2[need], p.samples, p.method)
    value[top], overlap[top] = first.value, first.overlap
    value[need], overlap[need] = rest.value, rest.overlap
    return value, overlap

"""Evaluate a scenario: Int(t) of the ego against every other agent, the ego's
comfort, T_global, C_safe and Q, all pairs in one batch."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .comfort import comfort_constraints, hold_course, jerks
from .efficiency import travel_time
from .measures import SERIES, PairSteps, pair_values, series_values, summaries
from .objective import TERM_BY_KEY, Objective, objective
from .safety.continuous import ContinuousResult, continuous_pairs
from .safety.headway import agent_path
from .safety.interaction import Interaction, interaction
from .safety.shaping import beta
from .safety.steps import MAX_GAP_STEPS, AgentStates
from .safety.zone import Array, Ellipse, safety_zone
from .scenario.errors import ScenarioError
from .scenario.model import CANDIDATE, Agent, Scenario, median  # noqa: F401 (CANDIDATE: cli, batch, export and app import it from here)
from .scenario.params import Params

# a sampled (paper) Int and the exact one "disagree" beyond this ratio of their
# magnitudes, or when one says overlap and the other a gap
DISAGREE_RATIO = 2.0


@dataclass(frozen=True, kw_only=True)
class PairResult:
    """Int(t) of the ego against one other agent, on the ego's time steps where
    both exist (``t``, s). Summaries are None when the two never coexist."""

    other: str
    t: Array
    int: Array
    overlap: np.ndarray
    max_int: float | None
    t_max_int: float | None
    min_gap: float | None
    overlap_s: float
    c_safe: float | None
    ego_zone: Ellipse = field(repr=False)
    other_zone: Ellipse = field(repr=False)
    interaction: Interaction = field(repr=False)
    steps: np.ndarray = field(repr=False)  # indices into the ego's time steps
    # with ``continuous=True``: the exact Int between the samples (docs/metrics.md)
    continuous: ContinuousResult | None = field(default=None, repr=False)
    other_type: str = ""  # the other agent's type, as its file names it
    # the surrogate safety measures (:data:`~.measures.MEASURES`; empty with measures=False):
    # per-step series on ``t`` (e.g. ``ttc``) and pair summaries (e.g. ``min_ttc``)
    series: dict[str, Array] = field(default_factory=dict, repr=False)
    summary: dict[str, float | None] = field(default_factory=dict, repr=False)

    def __getattr__(self, name: str) -> Any:
        """A measure of the table by name: ``pr.ttc`` (series), ``pr.min_ttc`` (summary);
        None when the measures are off."""
        from .measures import SERIES, SUMMARY_KEYS

        if name in SERIES:
            return self.__dict__.get("series", {}).get(name)
        if name in SUMMARY_KEYS:
            return self.__dict__.get("summary", {}).get(name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def sup_int(self) -> float | None:
        """Supremum of the exact Int over the span (continuous=True; else None)."""
        return self.continuous.sup_int if self.continuous else None

    @property
    def sup_int_t(self) -> float | None:
        return self.continuous.sup_int_t if self.continuous else None

    @property
    def first_contact_t(self) -> float | None:
        """First time the zones touch under the model between samples (None: never,
        or continuous=False)."""
        return self.continuous.first_contact_t if self.continuous else None

    @property
    def missed_contact(self) -> bool | None:
        """A contact between two samples where the method's sampled Int is negative
        on both (None when continuous=False)."""
        return self.continuous.missed_contact if self.continuous else None

    @property
    def span(self) -> tuple[float, float] | None:
        return (float(self.t[0]), float(self.t[-1])) if self.t.size else None

    @cached_property
    def exact(self) -> Interaction:
        """The exact Int of the pair's zones at each of its steps, whatever the
        method: ``exact.value`` (m² or -m), ``exact.overlap``, and ``exact.n_v``,
        ``exact.n_o`` (steps, 2), the closest points of the ego's and the other's
        zone (m; NaN where they overlap), to draw beside the method's own
        ``interaction.n_v``, ``n_o``. The method's own result when it is exact."""
        if self.interaction is not None and self.interaction.method == "exact":
            return self.interaction
        return interaction(self.ego_zone, self.other_zone, method="exact")

    @property
    def exact_max(self) -> tuple[float, float] | None:
        """The exact max Int over the pair's steps and its time (s); None when
        the two never coexist."""
        if not self.t.size:
            return None
        k = int(np.argmax(self.exact.value))
        return float(self.exact.value[k]), float(self.t[k])

    @property
    def methods_disagree(self) -> bool:
        """Whether the method's max Int and the exact one disagree (by more than
        ``DISAGREE_RATIO`` or in sign: one an overlap, the other a gap); False
        for the exact method itself and for pairs that never coexist."""
        if self.max_int is None or self.interaction.method == "exact":
            return False
        k, ke = int(np.argmax(self.int)), int(np.argmax(self.exact.value))
        if bool(self.overlap[k]) != bool(self.exact.overlap[ke]):
            return True
        a, b = abs(self.max_int), abs(float(self.exact.value[ke]))
        return max(a, b) > DISAGREE_RATIO * min(a, b)

    def closeness(self) -> str:
        """The pair's closest moment in words. 'their zones overlap by 5.22 m²' or
        'the zones stay 0.33 m apart at the closest'; where the method and the
        exact values disagree (:attr:`methods_disagree`), both, each named:
        'the paper method's sampled D puts the zones 16.37 m apart at the
        closest (t = 0.00 s), the exact gap is 0.7812 m (t = 0.00 s)'."""
        if not self.methods_disagree:
            return _closeness(self.max_int, bool(self.overlap[int(np.argmax(self.int))]))
        k = int(np.argmax(self.int))
        value, t_exact = self.exact_max
        ke = int(np.argmax(self.exact.value))
        sampled = (
            f"sampled A puts their overlap at {self.max_int:.4g} m²"
            if self.overlap[k]
            else f"sampled D puts the zones {-self.max_int:.4g} m apart at the closest"
        )
        exact = (
            f"the exact overlap is {value:.4g} m²"
            if self.exact.overlap[ke]
            else f"the exact gap is {-value:.4g} m"
        )
        return (
            f"the {self.interaction.method} method's {sampled} (t = {self.t_max_int:.2f} s), "
            f"{exact} (t = {t_exact:.2f} s)"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "other": self.other,
            "type": self.other_type,
            "span": list(self.span) if self.span else None,
            "t": _floats(self.t),
            "int": _floats(self.int),
            "overlap": [bool(v) for v in self.overlap],
            "max_int": self.max_int,
            "t_max_int": self.t_max_int,
            "min_gap": self.min_gap,
            "overlap_s": self.overlap_s,
            "c_safe": self.c_safe,
            **{k: _floats(v) for k, v in self.series.items()},
            **self.summary,
        } | ({"continuous": self.continuous.to_dict()} if self.continuous else {})


C_SAFE_FROM = ("sampled", "continuous")


@dataclass(frozen=True, kw_only=True)
class Evaluation:
    """Everything the paper's criteria say about the ego's track in a scenario.

    t, speed, course: the ego's time steps (s), speed (m/s) and course (rad)
    after smoothing; j_long, j_lat (m/s^3) per step; ego_zone (T,) its safety
    zones. c_safe_from: ``"sampled"`` (the paper's definition, the default):
    C_safe = beta(the largest sampled Int of the method); ``"continuous"``
    (needs ``continuous=True``): beta(the largest continuous sup Int).
    """

    scenario: Scenario
    ego: str
    params: Params
    pairs: tuple[PairResult, ...]
    ego_zone: Ellipse
    t: Array
    speed: Array
    course: Array
    j_long: Array
    j_lat: Array
    c_longi: float
    c_lat: float
    t_global: float
    c_safe: float
    objective: Objective
    c_safe_from: str = "sampled"
    course_from: str = "heading"  # the jerks' course: "heading" field or "positions"

    @property
    def q(self) -> float:
        return float(self.objective.q)

    @property
    def worst(self) -> PairResult | None:
        """The pair with the largest max Int (the one C_safe comes from)."""
        scored = [p for p in self.pairs if p.max_int is not None]
        return max(scored, key=lambda p: p.max_int) if scored else None

    @property
    def term_shares(self) -> dict[str, float]:
        """Each of Q's four terms (``Objective.components`` keys: time, safety,
        comfort_long, comfort_lat) as a share of Q, 0..1."""
        terms = {k: float(v) for k, v in self.objective.components().items()}
        return {k: v / max(self.q, 1e-300) for k, v in terms.items()}

    @property
    def dominant_term(self) -> str:
        """The key of Q's largest term (see :attr:`term_shares`)."""
        shares = self.term_shares
        return max(shares, key=shares.__getitem__)

    def explain(self) -> str:
        """Why Q is what it is, in plain sentences: the term that dominates it, the
        worst interaction (with whom, when, how close or how deep, for how long) and
        any comfort threshold the jerks exceed (by how much, when). Values with 4
        significant digits, times to 0.01 s, as the debugger shows them."""
        top = self.dominant_term
        lines = [f"{TERM_BY_KEY[top].title} dominates Q ({self.term_shares[top]:.0%})."]
        worst = self.worst
        if worst is not None and worst.methods_disagree:  # both values, each named
            lines.append(
                f"The worst interaction is with {worst.other}: {worst.closeness()}; the sampled "
                "values approximate the exact ones (docs/metrics.md), and C_safe uses the "
                f"{self.params.method} method's."
            )
        elif worst is not None:
            lines.append(
                f"The worst interaction is with {worst.other} at t = {worst.t_max_int:.2f} s: "
                + worst.closeness()
                + (f", overlapping for {worst.overlap_s:.2f} s." if worst.overlap_s else ".")
            )
        for name, c, j in (
            ("longitudinal", self.c_longi, self.j_long),
            ("lateral", self.c_lat, self.j_lat),
        ):
            if c > 0:
                k = int(np.argmax(np.abs(j)))
                lines.append(
                    f"The {name} jerk exceeds its threshold by {c:.4g} m/s³ "
                    f"(peak at t = {self.t[k]:.2f} s)."
                )
        return " ".join(lines)

    def pair(self, other: str) -> PairResult:
        for p in self.pairs:
            if p.other == other:
                return p
        raise KeyError(other)

    def to_dict(self) -> dict[str, Any]:
        """The documented JSON of ``trajeval-viz evaluate --format json``."""
        return {
            "scenario": self.scenario.name,
            "file": self.scenario.source,
            "ego": self.ego,
            "params": self.params.to_dict(),
            "pairs": [p.to_dict() for p in self.pairs],
            "comfort": {
                "j_long_max": float(np.abs(self.j_long).max()),
                "j_lat_max": float(np.abs(self.j_lat).max()),
                "c_longi": self.c_longi,
                "c_lat": self.c_lat,
                "course_from": self.course_from,
                "smoothing": self.params.smoothing,
            },
            "t_global": self.t_global,
            "c_safe": self.c_safe,
            "q": self.q,
        }


def _closeness(max_int: float, overlap: bool) -> str:
    if overlap:
        return f"their zones overlap by {max_int:.4g} m²"
    return f"the zones stay {-max_int:.4g} m apart at the closest"


def _floats(a: Array) -> list[float]:
    return [float(v) for v in a]


def evaluate(
    scenario: Scenario,
    ego: str | None = None,
    others: list[str] | None = None,
    *,
    c_safe_from: str = "sampled",
    **params: Any,
) -> Evaluation:
    """Evaluate ``ego`` (default: the scenario's) against ``others`` (default: every
    agent but the ego and those of type ``"candidate"``).

    params: overrides of the scenario's :class:`Params` (nested ``beta``/``psi``
    as partial dicts), e.g. ``evaluate(sc, ttc_th=2.0, method="exact")``;
    ``continuous=True`` adds the exact Int between the samples to every pair.
    c_safe_from: ``"sampled"`` (default) or ``"continuous"`` (C_safe from the
    continuous sup Int; needs ``continuous=True``), see :class:`Evaluation`.
    """
    p = scenario.params.updated(**params) if params else scenario.params  # named, not the file's
    if c_safe_from not in C_SAFE_FROM:
        raise ValueError(
            f"c_safe_from must be one of {', '.join(C_SAFE_FROM)}; got {c_safe_from!r}"
        )
    if c_safe_from == "continuous" and not p.continuous:
        raise ValueError('c_safe_from="continuous" needs continuous=True')
    ego_agent = scenario.agent(ego or scenario.ego)
    if others is None:
        other_agents = scenario.opponents(ego_agent.id)
    else:
        other_agents = [scenario.agent(o, f"others[{i}]") for i, o in enumerate(others)]
        if any(a.id == ego_agent.id for a in other_agents):
            raise ScenarioError(
                scenario.source, "others", f"the ego {ego_agent.id!r} cannot be its own opponent"
            )
    t = ego_agent.t
    if t.size < 3:
        raise ScenarioError(
            scenario.source,
            f"track {ego_agent.id}",
            f"the ego needs at least 3 time steps to evaluate jerk, has {t.size}",
        )
    a = ego_agent
    ego_zone = _zones(a, a.t, a.x, a.y, a.heading, a.speed, p)
    pairs = _pairs(ego_agent, ego_zone, other_agents, p)

    speed, course = smoothed_motion(ego_agent, p, scenario.source)
    j_long, j_lat = jerks(t, speed, course)
    c_longi, c_lat = (float(v) for v in comfort_constraints(j_long, j_lat, p.tau_long, p.tau_lat))
    if c_safe_from == "continuous":
        maxima = [pr.sup_int for pr in pairs if pr.sup_int is not None]
    else:
        maxima = [pr.max_int for pr in pairs if pr.max_int is not None]
    # no opponent ever near: the gap is unbounded and beta tends to 0
    c_safe = float(beta(max(maxima), p.beta.M, p.beta.p, p.beta.alpha)) if maxima else 0.0
    t_global = float(travel_time(t))
    obj = objective(t_global, c_safe, c_longi, c_lat, p.w1, p.w2, p.psi.M, p.psi.p)
    return Evaluation(
        scenario=scenario,
        ego=ego_agent.id,
        params=p,
        pairs=pairs,
        ego_zone=ego_zone,
        t=t,
        speed=speed,
        course=course,
        j_long=j_long,
        j_lat=j_lat,
        c_longi=c_longi,
        c_lat=c_lat,
        t_global=t_global,
        c_safe=c_safe,
        objective=obj,
        c_safe_from=c_safe_from,
        course_from=comfort_course(ego_agent)[1],
    )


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


def _zones(
    agent: Agent, t: Array, x: Array, y: Array, heading: Array, speed: Array, p: Params
) -> Ellipse:
    """The agent's zones (eq. 1) in the states (x, y, heading, speed) at the times t."""
    length, width = footprint(agent, t, p)
    return safety_zone(x, y, heading, speed, length, width, p.ttc_th, p.d_safe)


def zones_at(agent: Agent, t: Array, p: Params) -> Ellipse:
    """The agent's safety zones (eq. 1, with the footprint override of ``p``) at the
    times ``t`` (s) where it exists, its state interpolated as :func:`align` does;
    a flat batch, empty where the agent is absent."""
    t = np.asarray(t, dtype=np.float64)
    steps, x, y, heading, speed = align(agent, t)
    return _zones(agent, t[steps], x, y, heading, speed, p)


def align(agent: Agent, t: Array) -> tuple[np.ndarray, Array, Array, Array, Array]:
    """The agent's state on the times ``t`` where it exists: (steps, x, y, heading, speed).

    Linear interpolation (heading unwrapped) between the agent's samples; a
    time falling in a gap longer than 2.5 of its usual steps does not count.
    """
    eps = 1e-9 * max(1.0, float(np.abs(t).max()))  # clocks built by different sums of dt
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


def _opponent_zones(
    others: list[Agent], aligned: list[tuple], t: Array, p: Params
) -> tuple[Ellipse, list[Ellipse]]:
    """Every opponent's zones (eq. 1) at its aligned steps of the ego's times ``t``
    (s), in one flat batch, and each opponent's as a slice of it."""
    sizes = [footprint(o, t[a[0]], p) for o, a in zip(others, aligned, strict=True)]
    opp = safety_zone(
        *(np.concatenate([a[j] for a in aligned] + [np.zeros(0)]) for j in (1, 2, 3, 4)),
        *(np.concatenate([s[j] for s in sizes] + [np.zeros(0)]) for j in (0, 1)),
        p.ttc_th,
        p.d_safe,
    )
    ends = np.cumsum([a[0].size for a in aligned], dtype=int).tolist()
    return opp, [opp[e - a[0].size : e] for e, a in zip(ends, aligned, strict=True)]


def _pairs(ego: Agent, ego_zone: Ellipse, others: list[Agent], p: Params) -> tuple[PairResult, ...]:
    """Int(t) of every pair, computed in one batched ``interaction`` call."""
    t = ego.t
    aligned = [align(o, t) for o in others]
    steps_all = np.concatenate([a[0] for a in aligned]) if aligned else np.zeros(0, int)
    opp, zones = _opponent_zones(others, aligned, t, p)
    facts = [ContinuousResult(None, None, None, False)] * len(others)  # pairs never coexisting
    if steps_all.size:
        ego_batch = ego_zone[steps_all]
        result = interaction(ego_batch, opp, p.samples, p.method)
        if p.continuous:
            facts = _continuous(ego, others, aligned, steps_all, result, p)
    measured = _measures(ego, others, aligned, steps_all, p) if p.measures else None
    summary = (
        summaries(measured[0], t[steps_all], [a[0].size for a in aligned], measured[1])
        if measured
        else [{}] * len(others)
    )
    dt = median(np.diff(t))
    out, start = [], 0
    for other, (steps, *_), zone in zip(others, aligned, zones, strict=True):
        n = steps.size
        sl = slice(start, start + n)
        start += n
        if n == 0:
            empty = np.zeros(0)
            out.append(
                PairResult(
                    other=other.id,
                    t=empty,
                    int=empty,
                    overlap=np.zeros(0, bool),
                    max_int=None,
                    t_max_int=None,
                    min_gap=None,
                    overlap_s=0.0,
                    c_safe=None,
                    ego_zone=ego_zone[steps],
                    other_zone=zone,
                    interaction=None,
                    steps=steps,
                    continuous=facts[len(out)] if p.continuous else None,
                    other_type=other.type,
                    series=dict.fromkeys(SERIES, empty) if measured else {},
                    summary=summary[len(out)],
                )
            )
            continue
        values = result.value[sl]
        k = int(np.argmax(values))
        series = {name: v[sl] for name, v in measured[0].items()} if measured else {}
        max_int = float(values[k])
        out.append(
            PairResult(
                other=other.id,
                t=t[steps],
                int=values,
                overlap=result.overlap[sl],
                max_int=max_int,
                t_max_int=float(t[steps[k]]),
                min_gap=max(0.0, -max_int),
                overlap_s=overlap_seconds(t[steps], result.overlap[sl], dt),
                c_safe=float(beta(max_int, p.beta.M, p.beta.p, p.beta.alpha)),
                ego_zone=ego_zone[steps],
                other_zone=zone,
                interaction=result[sl],
                steps=steps,
                continuous=facts[len(out)] if p.continuous else None,
                other_type=other.type,
                series=series,
                summary=summary[len(out)],
            )
        )
    return tuple(out)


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


def _track(agent: Agent, p: Params) -> AgentStates:
    length, width = p.footprint(agent)
    return AgentStates(
        agent.t, agent.x, agent.y, agent.heading, agent.speed, np.float64(length), np.float64(width)
    )


def _measures(
    ego: Agent, others: list[Agent], aligned: list[tuple], steps_all: np.ndarray, p: Params
) -> tuple[dict[str, Array], dict[str, list]]:
    """The table's measures of every pair: the per-step series over all pair steps
    at once (:func:`~.measures.series_values`) and the whole-pair values."""
    el, ew = p.footprint(ego)
    n = steps_all.size
    counts = [a[0].size for a in aligned]
    sizes = np.repeat(
        np.array([p.footprint(o) for o in others], dtype=float).reshape(-1, 2), counts, 0
    )
    path = agent_path(ego.x, ego.y, ego.heading)
    steps = PairSteps(
        ego=(
            ego.x[steps_all],
            ego.y[steps_all],
            ego.heading[steps_all],
            ego.speed[steps_all],
            np.full(n, el, dtype=float),
            np.full(n, ew, dtype=float),
        ),
        other=(
            *(
                np.concatenate([a[j] for a in aligned]) if aligned else np.zeros(0)
                for j in (1, 2, 3, 4)
            ),
            sizes[:, 0],
            sizes[:, 1],
        ),
        s_ego=path.sample_arc[steps_all],
        path=path,
    )
    series = series_values(steps) if n else {}
    return series, pair_values(_track(ego, p), [_track(o, p) for o in others])


def _continuous(
    ego: Agent,
    others: list[Agent],
    aligned: list[tuple],
    steps_all: np.ndarray,
    result: Interaction,
    p: Params,
) -> list[ContinuousResult]:
    """The continuous-time facts of every pair (:mod:`.safety.continuous`), in one
    batch: the model steps between consecutive ego time steps both agents exist."""
    pair = np.concatenate([np.full(a[0].size, i) for i, a in enumerate(aligned)])

    el, ew = footprint(ego, ego.t[steps_all], p)
    ego_track = AgentStates(
        ego.t[steps_all],
        ego.x[steps_all],
        ego.y[steps_all],
        ego.heading[steps_all],
        ego.speed[steps_all],
        el,
        ew,
    )
    sizes = [footprint(o, ego.t[a[0]], p) for o, a in zip(others, aligned, strict=True)]
    opp_track = AgentStates(
        ego.t[steps_all],
        *(np.concatenate([a[j] for a in aligned]) for j in range(1, 5)),
        np.concatenate([length for length, _ in sizes]),
        np.concatenate([width for _, width in sizes]),
    )
    link = (np.diff(steps_all) == 1) & (pair[1:] == pair[:-1])
    value = result.value
    return continuous_pairs(
        ego_track,
        opp_track,
        pair,
        len(others),
        value,
        p.ttc_th,
        p.d_safe,
        link,
        exact=value if p.method == "exact" else None,
    )


COARSE_HEADING = 2.0  # how much rougher than the positions' course a heading field may be


def comfort_course(agent: Agent) -> tuple[Array, str]:
    """The course (rad, held while standing, unwrapped) the ego's jerks come from,
    and its source: the heading field (``"heading"``), or the course from the
    positions (``"positions"``) where the heading field is coarser than they are:
    the RMS of its second differences (what j_lat amplifies) more than
    ``COARSE_HEADING`` times that of the positions' course. A quantized
    orientation is: DEU_Gar-1_1_T-1 steps 0, 0.039, 0.029 rad while its
    positions turn smoothly (3.7 times rougher)."""
    heading = hold_course(agent.speed, agent.heading)
    if agent.t.size < 3:
        return heading, "heading"
    course = hold_course(agent.speed, agent.course)

    def rough(c: Array) -> float:
        return float(np.sqrt(np.mean(np.diff(c, 2) ** 2)))

    if rough(heading) > COARSE_HEADING * rough(course):
        return course, "positions"
    return heading, "heading"


def smoothed_motion(agent: Agent, p: Params, file: str) -> tuple[Array, Array]:
    """Ego speed and course (:func:`comfort_course`), Savitzky-Golay filtered when
    ``p.smoothing == "savgol"``."""
    if p.savgol_window > agent.t.size and p.savgol_window != Params.savgol_window:
        raise ScenarioError(
            file,
            "params.savgol_window",
            f"{p.savgol_window} samples is longer than the ego's track {agent.id} "
            f"({agent.t.size} samples); choose an odd window of at most "
            f"{agent.t.size if agent.t.size % 2 else agent.t.size - 1}",
        )
    course, _ = comfort_course(agent)
    if p.smoothing == "none":
        return agent.speed, course
    steps = np.diff(agent.t)
    if steps.max() > 1.01 * steps.min():
        raise ScenarioError(
            file,
            f"track {agent.id}.t",
            "savgol smoothing needs uniform time steps; set smoothing=none",
        )
    # the default window shrinks to fit a track shorter than it
    window = min(p.savgol_window, agent.t.size if agent.t.size % 2 else agent.t.size - 1)
    if window <= p.savgol_order:
        return agent.speed, course
    from scipy.signal import savgol_filter  # 0.7 s to import: only when smoothing

    speed = savgol_filter(agent.speed, window, p.savgol_order, mode="interp")
    return np.maximum(speed, 0.0), savgol_filter(course, window, p.savgol_order, mode="interp")

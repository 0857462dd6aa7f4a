"""Evaluate a scenario: Int(t) of the ego against every other agent, the ego's
comfort, T_global, C_safe and Q, all pairs in one batch."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

from .comfort import STOP_SPEED, comfort_constraints, hold_course, jerks
from .efficiency import travel_time
from .grid import Grid, PairBatch, align, footprint, int_summaries, overlap_seconds, pair_measures  # noqa: F401 (align, footprint, overlap_seconds: imported from here)
from .objective import TERM_BY_KEY, Objective, objective
from .safety.continuous import ContinuousResult, continuous_pairs
from .safety.interaction import Interaction, interaction
from .safety.shaping import beta
from .safety.steps import AgentStates
from .safety.zone import Array, Ellipse, safety_zone
from .scenario.errors import ScenarioError
from .scenario.model import CANDIDATE, Agent, Scenario, median  # noqa: F401 (CANDIDATE: cli, batch, export and app import it from here)
from .scenario.params import Params

# a sampled (paper) Int and the exact one "disagree" beyond this ratio of their
# magnitudes, or when one says overlap and the other a gap
DISAGREE_RATIO = 2.0


@dataclass(frozen=True)
class PairSource:
    """What the pairs of one evaluation share, flat over their pair-steps: the
    grid and the batch (:mod:`.grid`), the ego's zones (T,), every pair-step's
    other zone, the method's :class:`~.safety.interaction.Interaction` (None
    without pair-steps), its Int values, and the measures' series (None when off).
    A :class:`PairResult` slices them when asked."""

    grid: Grid
    batch: PairBatch
    ego_zone: Ellipse
    other_zone: Ellipse | None
    result: Interaction | None
    value: Array
    series: dict[str, Array] | None


@dataclass(frozen=True, kw_only=True)
class PairResult:
    """Int(t) of the ego against one other agent, on the ego's time steps where
    both exist (``t``, s). Summaries are None when the two never coexist. The
    per-step fields (``t``, ``int``, ``overlap``, the zones, ``interaction``,
    ``steps``, ``series``) are slices of the evaluation's batch, made on first use."""

    other: str
    max_int: float | None
    t_max_int: float | None
    min_gap: float | None
    overlap_s: float
    c_safe: float | None
    source: PairSource = field(repr=False, compare=False)
    index: int = field(repr=False, compare=False)  # the pair's index in ``source.batch``
    # with ``continuous=True``: the exact Int between the samples (docs/metrics.md)
    continuous: ContinuousResult | None = field(default=None, repr=False)
    other_type: str = ""  # the other agent's type, as its file names it
    # the surrogate safety measures' pair summaries (:data:`~.measures.MEASURES`, e.g.
    # ``min_ttc``; empty with measures=False); their per-step series: ``series``
    summary: dict[str, float | None] = field(default_factory=dict, repr=False)

    @cached_property
    def _slice(self) -> slice:
        b = self.source.batch
        start = int(b.starts[self.index])
        return slice(start, start + int(b.counts[self.index]))

    @cached_property
    def steps(self) -> np.ndarray:
        """The pair's indices into the ego's time steps, (n,)."""
        b = self.source.batch
        return self.source.grid.sample[b.ego[self.index], b.g[self._slice]]

    @cached_property
    def t(self) -> Array:
        """The pair's times (s), (n,)."""
        return self.source.grid.t[self.source.batch.g[self._slice]]

    @cached_property
    def int(self) -> Array:
        """Int(t) (m² or -m), (n,)."""
        return self.source.value[self._slice]

    @cached_property
    def overlap(self) -> np.ndarray:
        """Whether the method finds the zones overlapping, (n,)."""
        r = self.source.result
        return r.overlap[self._slice] if r is not None else np.zeros(0, bool)

    @cached_property
    def ego_zone(self) -> Ellipse:
        """The ego's zones at the pair's steps, (n,)."""
        return self.source.ego_zone[self.steps]

    @cached_property
    def other_zone(self) -> Ellipse:
        """The other's zones at the pair's steps, (n,)."""
        z = self.source.other_zone
        return z[self._slice] if z is not None else self.source.ego_zone[self.steps]

    @cached_property
    def interaction(self) -> Interaction | None:
        """The method's result at the pair's steps (None when they never coexist)."""
        r = self.source.result
        return r[self._slice] if r is not None and self._slice.stop > self._slice.start else None

    @cached_property
    def series(self) -> dict[str, Array]:
        """The measures' per-step series on ``t`` (e.g. ``ttc``); empty when off."""
        from .measures import SERIES

        s = self.source.series
        if s is None:
            return {}
        return {name: s[name][self._slice] if name in s else np.zeros(0) for name in SERIES}

    def __getattr__(self, name: str) -> Any:
        """A measure of the table by name: ``pr.ttc`` (series), ``pr.min_ttc`` (summary);
        None when the measures are off."""
        from .measures import SERIES, SUMMARY_KEYS

        if name in SERIES:
            return self.series.get(name)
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
            overlap = bool(self.overlap[int(np.argmax(self.int))])
            return _closeness(self.max_int, overlap, self.interaction.method)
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
        if top == "time" and bool(np.all(self.speed < STOP_SPEED)):  # no travel to time
            lines.append(
                f"The ego stands the whole track: T_global = {self.t_global:.2f} s is the "
                "length of its record, not a journey."
            )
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
        jerks = self._jerk_words()
        if jerks:
            lines.append(jerks)
        return " ".join(lines)

    def _jerk_words(self) -> str:
        """The jerks beyond their thresholds τ in one short sentence ('|j_lat| exceeds
        τ by 1.953 m/s³ (peak at t = 0.00 s, an edge value, less certain)'): by
        how much, when, whether a peak is an edge value (:func:`edge_words`); ''
        when none is."""
        over = [  # symbol, margin, peak sample
            (name, c, int(np.argmax(np.abs(j))))
            for name, c, j in (
                ("j_long", self.c_longi, self.j_long),
                ("j_lat", self.c_lat, self.j_lat),
            )
            if c > 0
        ]
        if not over:
            return ""
        names, margins, peaks = zip(*over, strict=True)
        edges = [edge_words(k, self.t.size, self.params) for k in peaks]
        times = [f"{self.t[k]:.2f} s" for k in peaks]
        if len(set(edges)) == 1:  # the same words for every peak: said once
            when = " and ".join(times) + (f", {edges[0]}" if edges[0] else "")
        else:
            when = " and ".join(f"{t} ({e})" if e else t for t, e in zip(times, edges, strict=True))
        plural = len(over) > 1
        return (
            f"{' and '.join(f'|{n}|' for n in names)} exceed{'' if plural else 's'} τ by "
            f"{' and '.join(f'{c:.4g}' for c in margins)} m/s³ "
            f"(peak{'s' if plural else ''} at t = {when})."
        )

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


def edge_words(k: int, n: int, p: Params) -> str:
    """The words beside a jerk peak's time when sample ``k`` of ``n`` is near an end
    of the record ('an edge value, less certain'): there the differences are
    one-sided (the end samples repeat their neighbours') and, smoothed, the
    Savitzky-Golay fit is extrapolated over half a window. '' inside, where the
    stencils and the fit are centred."""
    half = min(p.savgol_window, n) // 2 if p.smoothing == "savgol" else 1
    if half <= k < n - half:
        return ""
    return "an edge value, less certain"


def _closeness(max_int: float, overlap: bool, method: str) -> str:
    """The closest moment in words, by ``method``: a sampled method's value is
    said to be that method's (it approximates the exact one, docs/metrics.md)."""
    by = "" if method == "exact" else f" ({method} method)"
    if overlap:
        return f"their zones overlap by {max_int:.4g} m²{by}"
    return f"the zones stay {-max_int:.4g} m apart at the closest{by}"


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
    check_ego(ego_agent, scenario.source)
    pairs, ego_zone = _pairs(ego_agent, other_agents, p)
    terms = ego_terms(ego_agent, p, scenario.source)
    if c_safe_from == "continuous":
        maxima = [pr.sup_int for pr in pairs if pr.sup_int is not None]
    else:
        maxima = [pr.max_int for pr in pairs if pr.max_int is not None]
    # no opponent ever near: the gap is unbounded and beta tends to 0
    c_safe = float(beta(max(maxima), p.beta.M, p.beta.p, p.beta.alpha)) if maxima else 0.0
    return Evaluation(
        scenario=scenario,
        ego=ego_agent.id,
        params=p,
        pairs=pairs,
        ego_zone=ego_zone,
        t=terms.t,
        speed=terms.speed,
        course=terms.course,
        j_long=terms.j_long,
        j_lat=terms.j_lat,
        c_longi=terms.c_longi,
        c_lat=terms.c_lat,
        t_global=terms.t_global,
        c_safe=c_safe,
        objective=terms.objective(c_safe, p),
        c_safe_from=c_safe_from,
        course_from=terms.course_from,
    )


def check_ego(agent: Agent, source: str) -> None:
    """Raise the ScenarioError of an ego track too short for its jerks (< 3 samples)."""
    if agent.t.size < 3:
        raise ScenarioError(
            source,
            f"track {agent.id}",
            f"the ego needs at least 3 time steps to evaluate jerk, has {agent.t.size}",
        )


@dataclass(frozen=True)
class EgoTerms:
    """The criteria of the ego's own track: its times ``t`` (s, (T,)), speed (m/s)
    and course (rad) after smoothing, jerks ``j_long``, ``j_lat`` (m/s³, (T,)),
    C_longi and C_lat (m/s³), T_global (s), and the course's source."""

    t: Array
    speed: Array
    course: Array
    j_long: Array
    j_lat: Array
    c_longi: float
    c_lat: float
    t_global: float
    course_from: str

    def objective(self, c_safe: float, p: Params) -> Objective:
        """Q of these terms with ``c_safe`` (dimensionless)."""
        return objective(
            self.t_global, c_safe, self.c_longi, self.c_lat, p.w1, p.w2, p.psi.M, p.psi.p
        )


def ego_terms(agent: Agent, p: Params, source: str) -> EgoTerms:
    """The :class:`EgoTerms` of ``agent`` as the ego (ScenarioError naming ``source``
    for a track that cannot be one: :func:`check_ego`, :func:`smoothed_motion`)."""
    check_ego(agent, source)
    course, course_from = comfort_course(agent)
    speed, course = _smoothed(agent, p, source, course)
    j_long, j_lat = jerks(agent.t, speed, course)
    c_longi, c_lat = (float(v) for v in comfort_constraints(j_long, j_lat, p.tau_long, p.tau_lat))
    t_global = float(travel_time(agent.t))
    return EgoTerms(agent.t, speed, course, j_long, j_lat, c_longi, c_lat, t_global, course_from)


def _pairs(ego: Agent, others: list[Agent], p: Params) -> tuple[tuple[PairResult, ...], Ellipse]:
    """Every pair's :class:`PairResult` (Int(t) of all pairs in one batched
    ``interaction`` call, the measures in one batch) and the ego's zones (T,)."""
    n = len(others)
    grid = Grid.of([ego, *others], ego.t, p)
    batch = PairBatch.of(grid, np.zeros(n, dtype=np.int64), np.arange(1, n + 1))
    e, o, g = batch.ego_rows, batch.other_rows, batch.g
    ego_zone = grid.zones(np.zeros(ego.t.size, dtype=np.int64), np.arange(ego.t.size))
    result = opp = None
    value, overlap = np.zeros(0), np.zeros(0, dtype=bool)
    facts = [ContinuousResult(None, None, None, False)] * n  # pairs never coexisting
    if g.size:
        opp = grid.zones(o, g)
        result = interaction(grid.zones(e, g), opp, p.samples, p.method)
        value, overlap = result.value, result.overlap
        if p.continuous:
            facts = _continuous(grid, batch, result, p)
    series, summary = pair_measures(grid, batch, p) if p.measures else (None, [{}] * n)
    ints = int_summaries(grid, batch, value, overlap, p)
    source = PairSource(grid, batch, ego_zone, opp, result, value, series)
    rows = ints.rows()
    return tuple(
        PairResult(
            other=other.id,
            **rows[k],
            source=source,
            index=k,
            continuous=facts[k] if p.continuous else None,
            other_type=other.type,
            summary=summary[k],
        )
        for k, other in enumerate(others)
    ), ego_zone


def _continuous(
    grid: Grid, batch: PairBatch, result: Interaction, p: Params
) -> list[ContinuousResult]:
    """The continuous-time facts of every pair (:mod:`.safety.continuous`), in one
    batch: the model steps between consecutive ego time steps both agents exist."""
    e, o, g = batch.ego_rows, batch.other_rows, batch.g
    t = grid.t[g]
    ego_track = AgentStates(t, *grid.states(e, g), grid.length[e, g], grid.width[e, g])
    opp_track = AgentStates(t, *grid.states(o, g), grid.length[o, g], grid.width[o, g])
    link = (np.diff(g) == 1) & (batch.pair[1:] == batch.pair[:-1])
    value = result.value
    return continuous_pairs(
        ego_track,
        opp_track,
        batch.pair,
        batch.counts.size,
        value,
        p.ttc_th,
        p.d_safe,
        link,
        exact=value if p.method == "exact" else None,
    )


def zones_at(agent: Agent, t: Array, p: Params) -> Ellipse:
    """The agent's safety zones (eq. 1, with the footprint override of ``p``) at the
    times ``t`` (s) where it exists, its state interpolated as :func:`align` does;
    a flat batch, empty where the agent is absent."""
    t = np.asarray(t, dtype=np.float64)
    steps, x, y, heading, speed = align(agent, t)
    length, width = footprint(agent, t[steps], p)
    return safety_zone(x, y, heading, speed, length, width, p.ttc_th, p.d_safe)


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
    return _smoothed(agent, p, file, comfort_course(agent)[0])


def _smoothed(agent: Agent, p: Params, file: str, course: Array) -> tuple[Array, Array]:
    """:func:`smoothed_motion` with the course (rad, (T,)) already known."""
    if p.savgol_window > agent.t.size and p.savgol_window != Params.savgol_window:
        raise ScenarioError(
            file,
            "params.savgol_window",
            f"{p.savgol_window} samples is longer than the ego's track {agent.id} "
            f"({agent.t.size} samples); choose an odd window of at most "
            f"{agent.t.size if agent.t.size % 2 else agent.t.size - 1}",
        )
    if p.smoothing == "none":
        return agent.speed, course
    runs = uniform_runs(agent.t)
    if runs is None:
        raise ScenarioError(
            file,
            f"track {agent.id}.t",
            "savgol smoothing needs uniform time steps; set smoothing=none",
        )
    speed, smooth = agent.speed.copy(), course.copy()
    for a, b in runs:  # a track with gaps: each run of equal steps filtered alone
        speed[a:b], smooth[a:b] = _savgol(agent.speed[a:b], course[a:b], p)
    return speed, smooth


GAP_STEP = 1.5  # a step longer than this many times a track's least is a gap (a sample missing)


def uniform_runs(t: Array) -> list[tuple[int, int]] | None:
    """The runs [a, b) of the sample times t (s, (T,), increasing) between the gaps
    (steps over ``GAP_STEP`` times the least), each of steps within 1% of the
    least: one run for a track without gaps. None where a step between the gaps
    is not (irregular steps: no run of equal steps to filter)."""
    steps = np.diff(t)
    if steps.size == 0:
        return [(0, t.size)]
    least = steps.min()
    gap = steps > GAP_STEP * least
    if np.any(~gap & (steps > 1.01 * least)):
        return None
    bounds = [0, *(np.flatnonzero(gap) + 1).tolist(), t.size]
    return list(zip(bounds[:-1], bounds[1:], strict=True))


def _savgol(speed: Array, course: Array, p: Params) -> tuple[Array, Array]:
    """Speed (m/s, >= 0) and course (rad) of one run of equal time steps, Savitzky-
    Golay filtered; the default window shrinks to fit a run shorter than it, and
    a run too short for the order is left as it is."""
    n = speed.size
    window = min(p.savgol_window, n if n % 2 else n - 1)
    if window <= p.savgol_order:
        return speed, course
    if n > SAVGOL_OPERATOR_MAX:  # its matrix would be large: scipy's filter
        from scipy.signal import savgol_filter

        smooth = savgol_filter(speed, window, p.savgol_order, mode="interp")
        return np.maximum(smooth, 0.0), savgol_filter(course, window, p.savgol_order, mode="interp")
    op = savgol_operator(n, window, p.savgol_order)
    return np.maximum((op * speed).sum(axis=1), 0.0), (op * course).sum(axis=1)


SAVGOL_OPERATOR_MAX = 512  # samples: tracks up to this long are filtered by a matrix (2 MiB)


@lru_cache(maxsize=32)
def savgol_operator(n: int, window: int, order: int) -> Array:
    """The Savitzky-Golay filter of ``n`` samples (scipy's ``savgol_filter``, mode
    "interp": the window's polynomial fit, the first and last windows' fits at
    the ends) as its (n, n) matrix, row i the weights of output i: the filter is
    linear, so applying it is one product, the same arithmetic for every track of
    that length (it differs from ``savgol_filter``'s by rounding only)."""
    from scipy.signal import savgol_filter  # 0.7 s to import: only when smoothing

    op = savgol_filter(np.eye(n), window, order, axis=0, mode="interp")
    op.flags.writeable = False
    return op

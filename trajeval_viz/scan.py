"""All-pairs near scan: every unordered pair of agents whose zones come within
``near`` m (or overlap), found from bounds first.

Each unordered pair is evaluated once, the first agent by id (:func:`id_order`)
as the ego, on the ego's own time steps where the other exists, exactly as
:func:`~trajeval_viz.evaluation.evaluate` pairs them. Bounds prune the rest:

1. every agent's zone on one clock (the union of the agents' times, each agent
   interpolated there as ``evaluate`` aligns opponents); a k-d tree over the
   zone centres of all steps at once (steps kept apart along a third axis)
   lists the pair-steps whose circumscribed circles come within ``near`` m,
   so the cost grows with the near pair-steps, not with n²;
2. the three-axis separating bound (:func:`~.safety.bounds.gap_lower_bound`)
   drops the listed pair-steps it proves more than ``near`` m apart;
3. the method's Int on what is left, in one batch, each pair in its first
   agent's orientation (the row's): a pair is near when it reaches ``-near``
   at some step (every method's Int is ``<= -gap``, so a pair-step proven far
   cannot, and it is never a near pair's maximum nor an overlap);
4. for the egos of rows, the other orientation too, but only at the pair-steps
   whose upper bound on Int (:func:`~.safety.bounds.interaction_upper_bound`)
   beats the largest Int of that ego's own pairs: C_safe takes the largest of
   all its pairs, and no other step can change it;
5. the rows (:func:`near_pairs`) from those values, with the measures of every
   row pair in one batch and each ego's own terms, equal ``evaluate`` with that
   agent as ego: its C_safe and Q take the worst opponent, always a near one.

A pair proven far at every step never gets its zones built as
:class:`~.safety.zone.Ellipse` batches; a pair-step proven far never gets the
method's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .evaluation import EgoTerms, check_ego, ego_terms, uniform_runs
from .grid import Grid, PairBatch, int_summaries, int_where_it_counts, pair_measures
from .safety.bounds import gap_lower_bound, interaction_upper_bound
from .safety.interaction import interaction
from .safety.shaping import beta
from .scenario.errors import ScenarioError
from .scenario.model import Agent, Scenario
from .scenario.params import Params

MIN_EGO_STEPS = 3  # evaluate's least ego track (its jerks need 3 samples)


def id_order(agent_id: str) -> tuple[int, int | str]:
    """The sort key of "first by id": integer ids by value (``"9"`` before
    ``"10"``), then the others as text."""
    return (0, int(agent_id)) if agent_id.isdigit() else (1, agent_id)


def can_be_ego(agent: Agent, p: Params) -> bool:
    """Whether ``evaluate`` takes ``agent`` as the ego: 3 samples for its jerks and,
    with savgol smoothing, equal time steps between its gaps (:func:`uniform_runs`)."""
    if agent.t.size < MIN_EGO_STEPS:
        return False
    return p.smoothing == "none" or uniform_runs(agent.t) is not None


@dataclass(frozen=True)
class NearScan:
    """The outcome of :func:`scan`: ``near`` the unordered pairs (ego id, other
    id) that get a row, ``partners`` each row ego's opponents in either order
    whose computed Int reaches ``-near`` (all its near ones where it is the
    first agent; where it is the second, those that can hold its largest Int),
    and the counts: ``pair_steps`` over every pair considered, ``listed`` the
    pair-steps the tree lists, ``exact`` those given the method's geometry."""

    near: list[tuple[str, str]]
    partners: dict[str, list[str]]
    pair_steps: int
    listed: int
    exact: int
    grid: Grid | None = None  # every scanned agent on one clock (the union of their times)
    # the pair-steps given the method's geometry: ego, other (grid rows), clock
    # step, Int (m² or -m) and overlap flag, (k,) each
    computed: tuple[np.ndarray, ...] = ()


def scan(sc: Scenario, near: float, p: Params | None = None) -> NearScan:
    """The pairs of ``sc`` whose zones come within ``near`` m (m, > 0) or overlap
    under the method of ``p`` (default the scenario's), see the module's steps."""
    p = p or sc.params
    agents = sorted(sc.actors, key=lambda a: id_order(a.id))
    if len(agents) < 2:
        return NearScan([], {}, 0, 0, 0)
    clock = Grid.of(agents, np.unique(np.concatenate([a.t for a in agents])), p)
    able = np.array([can_be_ego(a, p) for a in agents])
    i, j, g = _listed(clock, near)
    # the first agent's orientation (the rows'): i if it can be an ego, else j if it
    # can, else i (its row is then the error evaluate gives), on that ego's own steps
    first = np.where(able[i] | ~able[j], i, j)
    second = i + j - first
    at = clock.own[first, g]
    one = _geometry(clock, first[at], second[at], g[at], p, lambda e1, e2, _: (
        gap_lower_bound(e1, e2) <= near
    ))  # fmt: skip
    reach = one[3] >= -near
    mine = np.unique(np.stack((one[0][reach], one[1][reach]), axis=1), axis=0).reshape(-1, 2)
    # the other orientation, only for the egos of rows (their C_safe: the largest Int
    # of all their pairs) and only where Int can beat the largest of their own pairs
    best = np.full(len(agents), -np.inf)
    np.maximum.at(best, one[0], one[3])
    rows = np.zeros(len(agents), dtype=bool)
    rows[mine[:, 0]] = True
    at = clock.own[second, g] & rows[second] & able[second]
    two = _geometry(clock, second[at], first[at], g[at], p, lambda e1, e2, ego: (
        interaction_upper_bound(e1, e2) > best[ego]
    ))  # fmt: skip
    ego, other, g, value, overlap = (np.concatenate(v) for v in zip(one, two, strict=True))
    reach = value >= -near
    hit = np.unique(np.stack((ego[reach], other[reach]), axis=1), axis=0).reshape(-1, 2)
    partners: dict[str, list[str]] = {}
    for a, b in hit:
        partners.setdefault(agents[a].id, []).append(agents[b].id)
    return NearScan(
        [(agents[a].id, agents[b].id) for a, b in mine],
        partners,
        _pair_steps(clock, able),
        int(i.size),
        int(value.size),
        clock,
        (ego, other, g, value, overlap),
    )


def _geometry(
    clock: Grid, ego: np.ndarray, other: np.ndarray, g: np.ndarray, p: Params, test
) -> tuple[np.ndarray, ...]:
    """The method's Int of the pair-steps (ego, other, clock step g), (k,) each, that
    ``test(ego zones, other zones, ego)`` keeps, in one batch: (ego, other, g, Int in
    m² or -m, overlap) of those."""
    e1, e2 = (clock.zones(k, g) for k in (ego, other))
    keep = np.asarray(test(e1, e2, ego), dtype=bool)
    result = interaction(e1[keep], e2[keep], p.samples, p.method)
    return ego[keep], other[keep], g[keep], result.value, result.overlap


def _listed(clock: Grid, near: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pair-steps (agent i < agent j, clock step g) whose circumscribed circles
    come within ``near`` m, from one k-d tree over the centres of every agent at
    every step (step g at height g * sep, so steps never pair up). Zones of radius
    above the 90th percentile are queried one by one with their own radius; the
    rest pair up in one fixed-radius query."""
    from scipy.spatial import cKDTree

    agent, step = np.nonzero(np.isfinite(clock.x))
    radius = np.maximum(clock.rx, clock.ry)[agent, step]
    if agent.size < 2:
        return (np.zeros(0, int),) * 3
    big_r = float(radius.max())
    sep = 2 * (near + 2 * big_r) + 1.0
    xyz = np.stack((clock.x[agent, step], clock.y[agent, step], step * sep), axis=1)
    split = float(np.quantile(radius, 0.9))
    small = radius <= split
    pairs = [np.zeros((0, 2), int)]
    if small.sum() > 1:
        idx = np.flatnonzero(small)
        found = cKDTree(xyz[idx]).query_pairs(near + 2 * split, output_type="ndarray")
        pairs.append(idx[found])
    big = np.flatnonzero(~small)
    if big.size:
        hits = cKDTree(xyz).query_ball_point(xyz[big], radius[big] + big_r + near)
        counts = np.fromiter((len(h) for h in hits), int, big.size)
        a = np.repeat(big, counts)
        b = np.concatenate(hits).astype(int) if counts.sum() else np.zeros(0, int)
        # each big-small pair once; a big-big pair once (from its lower point)
        once = small[b] | (b > a)
        pairs.append(np.stack((a[once], b[once]), axis=1))
    pts = np.concatenate(pairs)
    pa, pb = pts[:, 0], pts[:, 1]
    gap = np.hypot(*(xyz[pa, :2] - xyz[pb, :2]).T) - radius[pa] - radius[pb]
    pa, pb = pa[gap <= near], pb[gap <= near]
    i, j = np.minimum(agent[pa], agent[pb]), np.maximum(agent[pa], agent[pb])
    return i, j, step[pa]


def _pair_steps(clock: Grid, able: np.ndarray) -> int:
    """The pair-steps of every unordered pair considered: the first agent that can
    be an ego's own steps where the other is aligned."""
    aligned = np.isfinite(clock.x).astype(np.int64)
    own = (clock.own & able[:, None]).astype(np.int64)
    both = own @ aligned.T  # [a, b]: a's own steps where b is aligned
    n = len(clock.agents)
    lo, hi = np.triu_indices(n, 1)
    return int(np.where(able[lo], both[lo, hi], both[hi, lo]).sum())


@dataclass(frozen=True)
class EgoPairs:
    """The rows of one ego of near pairs, as ``evaluate`` with that ego gives them:
    ``terms`` its own criteria, ``q`` its Q (C_safe from its worst opponent, always
    a near one), and per row pair (other agent, its steps, the pair columns:
    ``max_int``, ``t_max_int``, ``min_gap``, ``overlap_s``, ``c_safe`` and the
    measures' summaries); or ``error``, the ScenarioError ``evaluate`` raises for
    an agent it does not take as the ego."""

    ego: str
    terms: EgoTerms | None
    q: float | None
    pairs: list[tuple[Agent, int, dict[str, float | None]]]
    error: ScenarioError | None = None


def near_pairs(sc: Scenario, near: float) -> tuple[NearScan, list[EgoPairs]]:
    """The :class:`NearScan` of ``sc`` and the rows of its near pairs, ego by ego in
    id order, all in a few batches over the scan's clock: Int from the scan's
    geometry (a pair-step it did not compute is proven farther than ``near``, so
    it is neither a near pair's maximum nor an overlap), the measures of every
    row pair at once, each ego's own terms."""
    p = sc.params
    found = scan(sc, near, p)
    if not found.near:
        return found, []
    grid = found.grid
    row_of = {a.id: k for k, a in enumerate(grid.agents)}
    out: dict[str, EgoPairs | EgoTerms] = {}
    for e in sorted({a for a, _ in found.near}, key=id_order):
        try:
            out[e] = ego_terms(grid.agents[row_of[e]], p, sc.source)
        except ScenarioError as err:  # an ego evaluate does not take: its pairs' error
            out[e] = EgoPairs(e, None, None, [], err)
    egos = [e for e, v in out.items() if isinstance(v, EgoTerms)]
    plan = [(e, o) for e in egos for o in sorted(found.partners[e], key=row_of.__getitem__)]
    ego = np.array([row_of[e] for e, _ in plan], dtype=np.int64)
    other = np.array([row_of[o] for _, o in plan], dtype=np.int64)
    batch = PairBatch.of(grid, ego, other)
    ints = int_summaries(grid, batch, *_known(found, batch), p).rows()
    rows = set(found.near)
    mine = np.array([pair in rows for pair in plan], dtype=bool)
    sub = PairBatch.of(grid, ego[mine], other[mine])
    summary = pair_measures(grid, sub, p)[1] if p.measures else [{}] * int(mine.sum())
    columns = iter(
        (grid.agents[k], int(n), {**ints[j], **summary[i]})
        for i, (j, k, n) in enumerate(
            zip(np.flatnonzero(mine).tolist(), sub.other.tolist(), sub.counts, strict=True)
        )
    )
    worst: dict[str, float] = {}
    for (e, _), r in zip(plan, ints, strict=True):
        worst[e] = max(worst.get(e, -np.inf), r["max_int"])
    for e in egos:
        terms = out[e]
        c_safe = float(beta(worst[e], p.beta.M, p.beta.p, p.beta.alpha))
        n_rows = sum(1 for a, _ in found.near if a == e)
        pairs = [next(columns) for _ in range(n_rows)]
        out[e] = EgoPairs(e, terms, float(terms.objective(c_safe, p).q), pairs)
    return found, list(out.values())


def _known(found: NearScan, batch: PairBatch) -> tuple[np.ndarray, np.ndarray]:
    """Int (m² or -m) and overlap of every pair-step of ``batch`` from the scan's
    geometry: -inf and no overlap where it computed none (proven farther than its
    ``near``)."""
    n, size = len(found.grid.agents), found.grid.t.size
    ce, co, cg, cv, cov = found.computed
    key = (ce * n + co) * size + cg
    order = np.argsort(key)
    key = key[order]
    want = (batch.ego_rows * n + batch.other_rows) * size + batch.g
    at = np.minimum(np.searchsorted(key, want), max(key.size - 1, 0))
    hit = key[at] == want if key.size else np.zeros(want.size, dtype=bool)
    value = np.full(want.size, -np.inf)
    overlap = np.zeros(want.size, dtype=bool)
    value[hit] = cv[order][at[hit]]
    overlap[hit] = cov[order][at[hit]]
    return value, overlap


def ego_pairs(sc: Scenario, ego: str) -> EgoPairs:
    """The rows of ``ego`` against every other agent (``Scenario.opponents``), as
    ``evaluate(sc, ego=ego)`` gives them, with the method's geometry only where
    the pair's Int summaries can depend on it (:func:`~.grid.int_where_it_counts`);
    raises what ``evaluate`` raises for an ego it does not take."""
    p = sc.params
    agent = sc.agent(ego)
    others = sc.opponents(agent.id)
    check_ego(agent, sc.source)
    n = len(others)
    grid = Grid.of([agent, *others], agent.t, p)
    batch = PairBatch.of(grid, np.zeros(n, dtype=np.int64), np.arange(1, n + 1))
    ints = int_summaries(grid, batch, *int_where_it_counts(grid, batch, p), p).rows()
    summary = pair_measures(grid, batch, p)[1] if p.measures else [{}] * n
    terms = ego_terms(agent, p, sc.source)
    maxima = [r["max_int"] for r in ints if r["max_int"] is not None]
    # no opponent ever near: the gap is unbounded and beta tends to 0
    c_safe = float(beta(max(maxima), p.beta.M, p.beta.p, p.beta.alpha)) if maxima else 0.0
    pairs = [
        (o, int(steps), {**ints[k], **summary[k]})
        for k, (o, steps) in enumerate(zip(others, batch.counts.tolist(), strict=True))
    ]
    return EgoPairs(agent.id, terms, float(terms.objective(c_safe, p).q), pairs)

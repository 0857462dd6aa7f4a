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
3. the method's Int on what is left, in one batch: a pair is near when it
   reaches ``-near`` at some step (every method's Int is ``<= -gap``, so a
   pair-step proven far cannot);
4. the near pairs' rows are ``evaluate`` with that ego against its near
   partners (either order), so they equal ``evaluate`` with that agent as ego:
   its C_safe and Q take the worst opponent, always a near one.

A pair proven far at every step never gets its zones built as
:class:`~.safety.zone.Ellipse` batches; a pair-step proven far never gets the
method's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .evaluation import align, evaluate, footprint
from .safety.bounds import gap_lower_bound
from .safety.interaction import interaction
from .safety.zone import Ellipse, semi_axes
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
    with savgol smoothing, uniform time steps (a track with gaps cannot be one)."""
    if agent.t.size < MIN_EGO_STEPS:
        return False
    steps = np.diff(agent.t)
    return p.smoothing == "none" or bool(steps.max() <= 1.01 * steps.min())


@dataclass(frozen=True)
class Clock:
    """Every scanned agent on one clock ``t`` (G,): states (n, G), NaN where it is
    not aligned; ``own`` (n, G) where ``t`` is one of its own samples."""

    agents: list[Agent]
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    rx: np.ndarray
    ry: np.ndarray
    own: np.ndarray

    @staticmethod
    def of(agents: list[Agent], p: Params) -> Clock:
        t = np.unique(np.concatenate([a.t for a in agents]))
        n, g = len(agents), t.size
        x, y, heading, rx, ry = (np.full((n, g), np.nan) for _ in range(5))
        own = np.zeros((n, g), dtype=bool)
        for i, a in enumerate(agents):
            steps, ax, ay, ah, av = align(a, t)
            length, width = footprint(a, t[steps], p)
            x[i, steps], y[i, steps], heading[i, steps] = ax, ay, ah
            rx[i, steps], ry[i, steps] = semi_axes(length, width, av, p.ttc_th, p.d_safe)
            own[i, np.searchsorted(t, a.t)] = True
        return Clock(agents, t, x, y, heading, rx, ry, own)


@dataclass(frozen=True)
class NearScan:
    """The outcome of :func:`scan`: ``near`` the unordered pairs (ego id, other
    id) that get a row, ``partners`` each ego's near opponents in either order,
    and the counts: ``pair_steps`` over every pair considered, ``listed`` the
    pair-steps the tree lists, ``exact`` those given the method's geometry."""

    near: list[tuple[str, str]]
    partners: dict[str, list[str]]
    pair_steps: int
    listed: int
    exact: int


def scan(sc: Scenario, near: float, p: Params | None = None) -> NearScan:
    """The pairs of ``sc`` whose zones come within ``near`` m (m, > 0) or overlap
    under the method of ``p`` (default the scenario's), see the module's steps."""
    p = p or sc.params
    agents = sorted(sc.actors, key=lambda a: id_order(a.id))
    if len(agents) < 2:
        return NearScan([], {}, 0, 0, 0)
    clock = Clock.of(agents, p)
    able = np.array([can_be_ego(a, p) for a in agents])
    i, j, g = _listed(clock, near)
    # both orientations: (i ego, j other) on i's own steps, and the reverse
    ego = np.concatenate((i, j))
    other = np.concatenate((j, i))
    g = np.concatenate((g, g))
    # an ego that evaluate takes; a pair of two it does not, as its first by id
    # (its row is then the error evaluate gives)
    keep = clock.own[ego, g] & (able[ego] | (~able[other] & (ego < other)))
    ego, other, g = ego[keep], other[keep], g[keep]
    e1, e2 = (_zones(clock, k, g) for k in (ego, other))
    close = gap_lower_bound(e1, e2) <= near
    ego, other, g = ego[close], other[close], g[close]
    value = interaction(e1[close], e2[close], p.samples, p.method).value
    reach = value >= -near
    hit = np.unique(np.stack((ego[reach], other[reach]), axis=1), axis=0).reshape(-1, 2)
    partners: dict[str, list[str]] = {}
    for a, b in hit:
        partners.setdefault(agents[a].id, []).append(agents[b].id)
    # the pair's ego: the first by id (agents are in id order) if it can be one
    lo = np.minimum(hit[:, 0], hit[:, 1])
    hi = np.maximum(hit[:, 0], hit[:, 1])
    first = np.where(able[lo] | ~able[hi], lo, hi)
    mine = hit[hit[:, 0] == first]
    return NearScan(
        [(agents[a].id, agents[b].id) for a, b in mine],
        partners,
        _pair_steps(clock, able),
        int(i.size),
        int(value.size),
    )


def _zones(clock: Clock, k: np.ndarray, g: np.ndarray) -> Ellipse:
    """The zones of agents ``k`` at clock steps ``g`` (flat, all aligned there)."""
    return Ellipse(
        clock.x[k, g], clock.y[k, g], clock.rx[k, g], clock.ry[k, g], clock.heading[k, g]
    )


def _listed(clock: Clock, near: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def _pair_steps(clock: Clock, able: np.ndarray) -> int:
    """The pair-steps of every unordered pair considered: the first agent that can
    be an ego's own steps where the other is aligned."""
    aligned = np.isfinite(clock.x).astype(np.int64)
    own = (clock.own & able[:, None]).astype(np.int64)
    both = own @ aligned.T  # [a, b]: a's own steps where b is aligned
    n = len(clock.agents)
    lo, hi = np.triu_indices(n, 1)
    return int(np.where(able[lo], both[lo, hi], both[hi, lo]).sum())


def near_evaluations(sc: Scenario, near: float) -> tuple[NearScan, list]:
    """The :class:`NearScan` of ``sc``, and for each ego of a near pair (in id
    order) the pair (its id, ``evaluate`` of that ego against its near partners (either order), or
    the :class:`ScenarioError` it raised (a pair of two agents neither of which
    can be an ego, :func:`can_be_ego`))."""
    found = scan(sc, near)
    egos = sorted({a for a, _ in found.near}, key=id_order)
    evaluations = []
    for e in egos:
        try:
            ev = evaluate(sc, ego=e, others=sorted(found.partners[e], key=id_order))
        except ScenarioError as err:  # an ego evaluate does not take: its pairs' error
            ev = err
        evaluations.append((e, ev))
    return found, evaluations

"""The decision an ego track takes, in facts a planner engineer names: how long
it waits and stands, when it arrives, and how it deals with the opponent that
matters most (the worst pair's): follows it, leads it, yields to it or goes
before it at the crossing of their paths.

Follow or cross. At the worst step (the time of the worst pair's max Int,
the moment the sentence's overlap or gap refers to) each agent is seen on the
other's path, as the evaluation's headway measure sees a vehicle ahead
(:mod:`trajeval_viz.safety.headway`: the polyline of its whole track,
continued straight 100 m past its end along its heading). The pair drive one
path, one behind the other, when one of the two is ahead on the other's path
(the ego's path first, then the other's; then each path continued 100 m before
its start as well, for a follower behind where the leader's record begins):

- its centre projects onto that path beyond the follower's position, at most
  half their widths summed from it (their footprints overlap sideways:
  neither can pass the other without changing lane), and
- its heading is within ``FOLLOW_ANGLE`` of the path's direction there (same
  direction; opposite lanes and crossings fail it).

Then it leads; the headway is the bumper-to-bumper gap along the follower's
path (:func:`~trajeval_viz.safety.headway.headway`: the figure of the
pair's headway measure at that step when the ego follows), and the time gap
is the headway over the follower's speed (none while the follower stands).
Otherwise the paths cross where they come closest (each ego point's nearest
opponent point, by a k-d tree) if they come within half their widths plus
``CROSS_MARGIN``; whoever passes that point first goes before. Paths that do
not cross but run side by side at the worst step (headings parallel or opposite
within ``FOLLOW_ANGLE``, centres within half their widths plus ``LANE_WIDTH``
sideways) are said to, with that offset: a small gap between the zones is then
to a neighbour in the next lane, not at a crossing.

Computed from an :class:`~trajeval_viz.evaluation.Evaluation`, so the same
words describe a recorded track, an optimized one and every point of a
parameter sweep; :attr:`Decision.key` is what a sweep compares to find where
the decision flips.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .comfort import STOP_SPEED
from .evaluation import Evaluation, align
from .ids import short_id
from .safety.headway import EXTEND, agent_path, headway, project
from .scenario.model import Agent
from .scenario.params import Params

WAIT_SPEED = 1.0  # m/s; slower than this the ego is waiting (crawling or standing)
CROSS_MARGIN = 1.0  # m beyond half the two widths within which the paths cross
LANE_WIDTH = 3.5  # m beyond half the two widths within which parallel paths run side by side
FOLLOW_ANGLE = np.radians(30.0)  # rad: heading vs the path's direction, same-direction pair


@dataclass(frozen=True)
class Following:
    """A lead–follow pair at scenario time ``t`` (s): ``leader`` is ``"ego"`` or
    the other's id; headway_m: bumper-to-bumper gap along the path (m);
    time_gap_s: headway over the follower's speed (s), None while it stands."""

    leader: str
    t: float
    headway_m: float
    time_gap_s: float | None


@dataclass(frozen=True)
class Decision:
    """wait_s: seconds below ``WAIT_SPEED``; stop_s: seconds below ``STOP_SPEED``;
    arrival_s: T_global (s); other: the opponent judged (the worst pair's);
    first: ``"ego"`` or ``other``, whoever passes the crossing first (for a
    lead–follow pair: the leader), None when their paths never cross;
    t_ego, t_other: scenario times (s) each passes the crossing (None for a
    lead–follow pair and without a crossing); max_int: the worst pair's max
    Int (m² if > 0: the zones overlap; None without opponents); following:
    the lead–follow facts when the pair drive one path (see the module);
    stands: the ego is below ``STOP_SPEED`` at every step (it never moves, so
    it never arrives); method: the Int method of max_int; exact_max_int: the
    exact max Int of the pair where it and max_int disagree
    (:attr:`~trajeval_viz.evaluation.PairResult.methods_disagree`), else None;
    arrives: True for a track that reaches its goal (a plan that reached it, a
    log that ends at its path's end), False for a plan that stops short of it,
    None for a record that simply ends (it has no goal to reach); t_end: the
    scenario time (s) of the track's last sample; beside_m: for paths that do not
    cross, the other's sideways offset from the ego (centre to centre, m) at the
    worst step when the two run side by side (parallel or opposite headings
    within ``FOLLOW_ANGLE``, within half their widths plus ``LANE_WIDTH``), else
    None; opposite: they run side by side in opposite directions; beside_t: that
    step's scenario time (s)."""

    wait_s: float
    stop_s: float
    arrival_s: float
    other: str | None
    first: str | None
    t_ego: float | None
    t_other: float | None
    max_int: float | None = None
    following: Following | None = None
    stands: bool = False
    method: str = "paper"
    exact_max_int: float | None = None
    arrives: bool | None = None
    t_end: float = 0.0
    beside_m: float | None = None
    opposite: bool = False
    beside_t: float = 0.0

    @property
    def relation(self) -> str | None:
        """``"follows"``, ``"leads"``, ``"yields"``, ``"goes before"``, or None
        when the paths never cross."""
        if self.first is None:
            return None
        if self.following is not None:
            return "leads" if self.first == "ego" else "follows"
        return "goes before" if self.first == "ego" else "yields"

    @property
    def key(self) -> str | None:
        """What changes when the decision flips: the relation to the opponent and
        which opponent, e.g. ``"yields 7"`` (how long the ego waits varies
        smoothly; a flip is another order)."""
        return None if self.relation is None else f"{self.relation} {self.other}"

    @property
    def overlaps(self) -> bool:
        """Whether the zones overlap at some step (max Int > 0)."""
        return self.max_int is not None and self.max_int > 0

    def sentence(self, name: Callable[[str], str] = short_id) -> str:
        """'Yields to 7: below 1 m/s for 3.1 s (standing 1.2 s), arrives after 17.60 s.',
        'Follows 202 (time gap 0.65 s, headway 10.46 m at t = 2.00 s): ...' and, when
        they do, '; the zones overlap by 0.19 m²'. A record that simply ends does not
        arrive: '..., its record ends at t = 2.00 s'; a plan short of its goal 'does
        not reach its goal within 9.00 s'; a track that starts after t = 0 (the plan
        of a closed-loop tick) adds its clock time, 'arrives after 17.60 s, at t =
        18.10 s'. A standing ego 'stands the whole 9.00 s
        of its record' (a record has no goal), a standing plan 'stands the whole
        9.00 s and does not reach its goal'. ``name`` writes an agent id (default:
        :func:`~trajeval_viz.ids.short_id`)."""
        other = name(self.other) if self.other is not None else None
        f = self.following
        if self.first is None:
            # a tick's plan, from its start on; a record that starts late (INTERACTION's
            # at t = 0.10 s) is no plan: plain
            ahead = " ahead" if self._clock("at") and self.arrives is not None else ""
            lead = f"No crossing path{ahead}" + (f" with {other}" if other else "")
            lead += self._beside()
        elif f is not None:
            lead = _follow_text(f, other)
        elif self.first == "ego":
            lead = f"Goes before {other}"
        else:
            lead = f"Yields to {other}"
        if self.stands:
            motion = f"stands the whole {self.arrival_s:.2f} s" + (
                " of its record" if self.arrives is None else " and does not reach its goal"
            )
        else:
            motion = (
                f"below {WAIT_SPEED:g} m/s for {self.wait_s:.1f} s"
                if self.wait_s > 0
                else f"never below {WAIT_SPEED:g} m/s"
            )
            if self.stop_s > 0:
                motion += f" (standing {self.stop_s:.1f} s)"
            if self.arrives is None:
                motion += f", its record ends at t = {self.t_end:.2f} s"
            elif self.arrives:
                motion += f", arrives after {self.arrival_s:.2f} s{self._clock('at')}"
            else:
                motion += (
                    f", does not reach its goal within {self.arrival_s:.2f} s{self._clock('by')}"
                )
        return f"{lead}: {motion}{self._overlap()}."

    def _beside(self) -> str:
        """' (side by side, centres 3.17 m apart at t = 9.80 s)', '(side by side,
        opposite ways, ...)' where the paths run side by side (the zones' gap is then
        to a neighbour, not at a crossing), else ''. Short: it must not cost the
        readout a line at 1400x900 (AV2)."""
        if self.beside_m is None:
            return ""
        way = "opposite ways, " if self.opposite else ""
        at = f"at t = {self.beside_t:.2f} s"
        return f" (side by side, {way}centres {self.beside_m:.2f} m apart {at})"

    def _clock(self, word: str) -> str:
        """', at t = 18.10 s' for a track that starts after t = 0 (a plan of a
        closed-loop tick), so its duration is not read as a scenario time; else ''."""
        started = self.t_end - self.arrival_s
        return f", {word} t = {self.t_end:.2f} s" if abs(started) >= 0.005 else ""

    def _overlap(self) -> str:
        """'; the zones overlap by 0.19 m²' when they do; where the method and the
        exact values disagree, the exact figure with the method's beside it, named."""
        x = self.exact_max_int
        if x is None:
            return f"; the zones overlap by {self.max_int:.3g} m²" if self.overlaps else ""
        sampled = (
            f"the {self.method} method's sampled A: {self.max_int:.3g} m²"
            if self.overlaps
            else f"the {self.method} method's sampled D: {-self.max_int:.3g} m apart"
        )
        if x > 0:
            return f"; the zones overlap by {x:.3g} m² exactly ({sampled})"
        return f"; exactly the zones stay {-x:.3g} m apart ({sampled})" if self.overlaps else ""


def _follow_text(f: Following, other: str) -> str:
    """'Follows 202 (time gap 0.65 s, headway 10.46 m at t = 2.00 s)', 'Leads 7 (7
    follows: ...)'; where the headway is 0 (floored: the boxes meet or overlap along
    the path) no headway is stated, the overlap of the boxes is."""
    if f.headway_m <= 0.0:
        behind = "the ego" if f.leader != "ego" else other
        ahead = other if f.leader != "ego" else "the ego"
        return (
            f"Boxes overlap with {other} at t = {f.t:.2f} s ({behind} behind {ahead} on one "
            "path, so no following headway)"
        )
    gap = (
        f"time gap {f.time_gap_s:.2f} s, headway {f.headway_m:.2f} m"
        if f.time_gap_s is not None
        else f"standing, headway {f.headway_m:.2f} m"
    )
    at = f"{gap} at t = {f.t:.2f} s"
    return (
        f"Leads {other} ({other} follows: {at})" if f.leader == "ego" else f"Follows {other} ({at})"
    )


def decision(ev: Evaluation, arrives: bool | None = None) -> Decision:
    """The decision of the evaluated ego track (see :class:`Decision`). ``arrives``:
    whether the track reaches its goal, None (the default) for a record that
    simply ends, which an evaluation alone cannot tell from an arrival."""
    t, v = ev.t, ev.speed
    dt = np.diff(t, append=t[-1])
    wait, stop = float(np.sum(dt[v < WAIT_SPEED])), float(np.sum(dt[v < STOP_SPEED]))
    stands = bool(np.all(v < STOP_SPEED))
    worst = ev.worst
    facts = dict(
        wait_s=wait,
        stop_s=stop,
        arrival_s=ev.t_global,
        stands=stands,
        method=ev.params.method,
        arrives=arrives,
        t_end=float(t[-1]),
    )
    if worst is None:
        return Decision(other=None, first=None, t_ego=None, t_other=None, **facts)
    ego, other = ev.scenario.agent(ev.ego), ev.scenario.agent(worst.other)
    exact = worst.exact_max[0] if worst.methods_disagree else None
    facts |= dict(other=other.id, max_int=worst.max_int, exact_max_int=exact)
    following = _following(ego, other, worst.t_max_int, ev.params)
    if following is not None:
        return Decision(
            first=following.leader, t_ego=None, t_other=None, following=following, **facts
        )
    crossing = _crossing(ego, other)
    if crossing is None:
        beside = _beside(ego, other, worst.t_max_int, ev.params)
        if beside is not None:
            facts |= dict(beside_m=beside[0], opposite=beside[1], beside_t=worst.t_max_int)
        return Decision(first=None, t_ego=None, t_other=None, **facts)
    t_ego, t_other = crossing
    first = "ego" if t_ego < t_other else other.id
    return Decision(first=first, t_ego=t_ego, t_other=t_other, **facts)


def _following(ego: Agent, other: Agent, t: float, p: Params | None = None) -> Following | None:
    """The lead–follow facts of the pair at time ``t`` (s), or None when they do not
    drive one path one behind the other then (the test of the module's docstring);
    the footprints with the override of ``p``, as the evaluation's measures."""
    at = np.array([t])
    states = []
    for agent in (ego, other):
        steps, x, y, heading, speed = align(agent, at)
        if steps.size == 0:
            return None
        size = p.footprint(agent) if p is not None else (agent.length, agent.width)
        states.append(_State(agent, x, y, float(heading[0]), float(speed[0]), *size))
    for behind in (False, True):  # ahead on the ego's path, on the other's, then behind
        for owner, seen in (states, states[::-1]):
            path = agent_path(owner.agent.x, owner.agent.y, owner.agent.heading, behind * EXTEND)
            s_seen, _, direction = project(path, seen.x, seen.y, (owner.width + seen.width) / 2)
            turn = np.angle(np.exp(1j * (seen.heading - direction[0])))
            if not np.isfinite(s_seen[0]) or abs(turn) > FOLLOW_ANGLE:
                continue
            s_owner = np.interp(at, owner.agent.t, path.sample_arc)
            # ahead: the headway measure's view from the owner; behind: the seen one's
            leader, follower, s_own = (owner, seen, s_seen) if behind else (seen, owner, s_owner)
            gap = float(headway(path, s_own, *follower.size, leader.x, leader.y, *leader.size)[0])
            if np.isfinite(gap):
                return Following(
                    "ego" if leader.agent is ego else other.id,
                    float(t),
                    gap,
                    gap / follower.speed if follower.speed >= STOP_SPEED else None,
                )
    return None


def _beside(ego: Agent, other: Agent, t: float, p: Params) -> tuple[float, bool] | None:
    """(the other's sideways offset from the ego, centre to centre in m; whether
    they head opposite ways) at time ``t`` (s) when they run side by side: headings
    parallel or opposite within ``FOLLOW_ANGLE``, the offset within half their
    widths plus ``LANE_WIDTH``; else None (also when either is absent then)."""
    at = np.array([t])
    e, o = align(ego, at), align(other, at)
    if e[0].size == 0 or o[0].size == 0:
        return None
    h = float(e[3][0])
    turn = abs(float(np.angle(np.exp(1j * (float(o[3][0]) - h)))))
    if FOLLOW_ANGLE < turn < np.pi - FOLLOW_ANGLE:
        return None
    dx, dy = float(o[1][0] - e[1][0]), float(o[2][0] - e[2][0])
    offset = abs(-np.sin(h) * dx + np.cos(h) * dy)
    widths = (p.footprint(ego)[1] + p.footprint(other)[1]) / 2
    return (offset, turn > np.pi / 2) if offset <= widths + LANE_WIDTH else None


@dataclass(frozen=True)
class _State:
    """An agent's state at one time: position (m, (1,)), heading (rad), speed (m/s),
    footprint (m)."""

    agent: Agent
    x: np.ndarray
    y: np.ndarray
    heading: float
    speed: float
    length: float
    width: float

    @property
    def size(self) -> tuple[float, float]:
        return self.length, self.width


def _crossing(ego: Agent, other: Agent) -> tuple[float, float] | None:
    """The times (s) the two agents pass the closest point of their paths, or
    None when the paths stay more than half their widths plus ``CROSS_MARGIN``
    apart. Each ego point's nearest opponent point, by a k-d tree."""
    from scipy.spatial import cKDTree

    d, nearest = cKDTree(np.stack((other.x, other.y), -1)).query(np.stack((ego.x, ego.y), -1))
    i = int(np.argmin(d))
    if d[i] > (ego.width + other.width) / 2 + CROSS_MARGIN:
        return None
    return float(ego.t[i]), float(other.t[nearest[i]])

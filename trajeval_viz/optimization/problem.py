"""The planning problem: Q of a whole swarm of speed profiles in one batch.

A candidate is the free control points of a :class:`SpeedProfile`. Its speed
v(t) is integrated into the progress s(t) along the ego's reference path;
pose, heading and curvature follow from the path's C2 interpolation, so the
course stays defined when the ego stands still. Then, for all particles at
once (particles x time steps, and x samples inside the geometry):

    Q = w1 * T_global + w2 * C_safe + psi(C_longi) + psi(C_lat) [+ psi(C_acc)]

C_safe is beta of the largest Int over every opponent and time step before
the goal; C_longi, C_lat come from the jerks up to the goal; T_global is the
time the goal (the path's end) is reached, or ``horizon + remaining /
v_max`` if it is not. ``psi(C_acc)``, with ``C_acc = max(a - a_max, a_min - a)``,
enforces the acceleration box; it is 0 for every track that respects it, so
for those Q is exactly the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..comfort import STOP_SPEED, GridJerks, comfort_constraints
from ..efficiency import travel_time
from ..evaluation import align, footprint
from ..objective import Objective, objective, psi
from ..path import ReferencePath
from ..safety.bounds import centre_line_gap
from ..safety.interaction import bounded_max, may_beat, pair_values
from ..safety.shaping import beta
from ..safety.zone import Array, Ellipse, safety_zone, semi_axes
from ..scenario.errors import ScenarioError
from ..scenario.model import Agent, Scenario
from ..scenario.params import Params
from .profile import SpeedProfile, progress

KNOT_DT = 1.5  # s between control points
# The swarm aims this far inside the comfort thresholds (m/s^3): exterior
# penalties let the best particle sit on the boundary, and the exported track,
# re-evaluated on its own samples, must stay within tau.
COMFORT_MARGIN = 0.02


@dataclass(frozen=True)
class Breakdown:
    """Q, its criteria and its terms for a batch of candidates, arrays of shape (P,).

    ``terms`` holds the paper's four terms of Q (w1*T_global, w2*C_safe,
    psi(C_longi), psi(C_lat)); ``acc_penalty`` is psi(C_acc), 0 within the box.
    """

    q: Array
    t_global: Array
    c_safe: Array
    max_int: Array
    c_longi: Array
    c_lat: Array
    c_acc: Array
    v_min: Array
    terms: Objective
    acc_penalty: Array


@dataclass(frozen=True)
class Start:
    """Where a plan begins when not at the ego track's first sample (a closed
    loop's executed state, :mod:`trajeval_viz.closed_loop`): the reference
    ``path``, the arc length ``s`` (m) along it, speed ``v`` (m/s) and
    acceleration ``a`` (m/s²). The plan's clock starts at the ego track's first
    time."""

    path: ReferencePath
    s: float
    v: float
    a: float


@dataclass(frozen=True)
class PlanStates:
    """One candidate on the planning grid: t, s, v, a, x, y, heading (T,)."""

    t: Array
    s: Array
    v: Array
    a: Array
    x: Array
    y: Array
    heading: Array


def _metres(d: float) -> str:
    """A distance in m, or in mm below 1 m."""
    return f"{d:.3g} m" if d >= 1 else f"{d * 1000:.3g} mm"


def reference_path(scenario: Scenario) -> ReferencePath:
    """The path the ego plans along: the scenario's, else the ego's own track
    (a ScenarioError naming ``path`` when neither can serve, and naming the
    ego's track when it is shorter than the ego itself: a standing ego)."""
    ego = scenario.agent(scenario.ego)
    if scenario.path is None:
        moved = float(np.hypot(np.diff(ego.x), np.diff(ego.y)).sum())
        if moved < ego.length:  # its own track, shorter than itself, is no path
            raise ScenarioError(
                scenario.source,
                f"track {ego.id}",
                f"the ego moves {_metres(moved)}; nothing to optimize (its track is "
                f"shorter than its length, {ego.length:.3g} m, and the scenario gives "
                "no reference path to plan along)",
            )
    points = scenario.path if scenario.path is not None else np.stack((ego.x, ego.y), -1)
    try:
        return ReferencePath(points)
    except ValueError as err:
        why = (
            str(err)
            if scenario.path is not None
            else (
                f"none given, and the ego's own track cannot serve as one: {err} "
                "(a standing ego needs a path to plan along)"
            )
        )
        raise ScenarioError(scenario.source, "path", why) from None


def data_horizon(scenario: Scenario, params: Params) -> float:
    """The planning horizon (s) a plan may have: ``params.horizon``, cut to the
    last grid step at which any opponent it is judged against (one with data on
    the grid) still has data, and at least ``2 dt`` (three steps, for the jerk).
    A plan beyond that time would be judged against nobody: its safety there
    would be unknown, not good. Without such opponents: ``params.horizon``."""
    ego = scenario.agent(scenario.ego)
    grid = np.arange(0.0, params.horizon + 1e-9, params.dt)
    last = -1
    for other in scenario.opponents(ego.id):
        steps = align(other, grid + ego.t[0])[0]
        last = max(last, int(steps[-1]) if steps.size else -1)
    if last < 0 or last == grid.size - 1:
        return params.horizon
    return float(max(grid[last], 2 * params.dt))


class PlanningProblem:
    """Everything fixed while the swarm searches: grid, path, opponents, parameters.

    The plan starts at the ego track's first sample (projected on the path), or
    at ``start`` when given; its clock starts at the ego track's first time. It
    spans ``horizon`` (s): ``params.horizon``, cut by :func:`data_horizon` to
    the opponents' data (``clipped`` says whether it was); ``clip=False`` keeps
    ``params.horizon`` (a caller whose opponents are predictions it makes for
    the whole grid)."""

    def __init__(
        self,
        scenario: Scenario,
        params: Params | None = None,
        knot_dt: float = KNOT_DT,
        start: Start | None = None,
        clip: bool = True,
    ):
        self.scenario = scenario
        self.params = p = params or scenario.params
        self.horizon = data_horizon(scenario, p) if clip else p.horizon
        self.clipped = self.horizon < p.horizon
        ego = scenario.agent(scenario.ego)
        self.ego = ego
        if start is None:
            self.path = reference_path(scenario)
            s0 = float(self.path.project([[ego.x[0], ego.y[0]]])[0])
            v0 = float(ego.speed[0])
            a0 = float(np.gradient(ego.speed, ego.t)[0]) if ego.t.size > 1 else 0.0
        else:
            self.path, s0, v0, a0 = start.path, start.s, start.v, start.a
        self.goal = self.path.length - s0
        self.s0 = s0
        self.profile = SpeedProfile.build(
            self.horizon, p.dt, knot_dt, v0, np.clip(a0, p.a_min, p.a_max)
        )
        self.t = self.profile.t
        self._jerks = GridJerks(self.t)
        self.lower = np.zeros(self.profile.size)
        self.upper = np.full(self.profile.size, p.v_max)
        self.length, self.width = p.footprint(ego)
        self.opponents = scenario.opponents(ego.id)
        # all opponents' zones on the grid as one flat batch, with their grid steps
        aligned = [self._aligned(o) for o in self.opponents]
        self._opp_step = np.concatenate([st for st, _ in aligned] + [np.zeros(0, np.int64)])
        self._opp = Ellipse.concatenate([z for _, z in aligned])
        self._opp.trig()  # once per problem; indexing carries it to every pair batch
        self._opp_reach = np.maximum(self._opp.rx, self._opp.ry)

    def _aligned(self, other: Agent) -> tuple[np.ndarray, Ellipse]:
        """Opponent zones on the planning grid (times relative to the ego's start)."""
        p = self.params
        times = self.t + self.ego.t[0]
        steps, x, y, h, v = align(other, times)
        length, width = footprint(other, times[steps], p)
        return steps, safety_zone(x, y, h, v, length, width, p.ttc_th, p.d_safe)

    def track(self, free: Array) -> PlanStates:
        """The candidate's states on the whole grid; free (..., D)."""
        v, a, s = self._motion(free)
        return self._track(v, a, s, self.t.size)

    def _motion(self, free: Array) -> tuple[Array, Array, Array]:
        """Speed v (m/s), acceleration a (m/s^2) and progress s (m), each (..., T)."""
        v, a = self.profile.speed(free)
        v = np.maximum(v, 0.0)
        return v, a, progress(self.t, v)

    def _track(self, v: Array, a: Array, s: Array, n: int) -> PlanStates:
        """The first n grid steps of a motion, with its pose along the path."""
        v, a, s = v[..., :n], a[..., :n], s[..., :n]
        x, y, heading = self.path.pose(self.s0 + np.minimum(s, self.goal))
        return PlanStates(self.t[:n], s, v, a, x, y, heading)

    def _max_interaction(self, tr: PlanStates, before_goal: np.ndarray) -> Array:
        """The largest Int (P,) of each candidate over every opponent and grid step
        before its goal (-inf if none).

        At one step all candidates' zones lie in one circle; its gap to an
        opponent zone's circumscribed circle bounds Int for every candidate at
        once. The opponent steps nearest that circle come first, as a dense
        (candidates x steps) block: each candidate's pair of nearest circles
        gives a first maximum. Then every other pair whose bound could still
        beat it, near or far, goes through the separating-axis bounds of
        :func:`~..safety.interaction.bounded_max` in one batch.
        """
        p = self.params
        best = np.full(tr.x.shape[0], -np.inf)
        rows = np.flatnonzero(self._opp_step < tr.t.size)
        if rows.size == 0:
            return best
        k = self._opp_step[rows]
        # the ego zones' semi-axes, as safety_zone computes them
        rx, ry = semi_axes(self.length, self.width, tr.v, p.ttc_th, p.d_safe)
        reach = np.maximum(rx, ry)  # circumscribed radius (P, n)
        cx, cy = tr.x.mean(axis=0), tr.y.mean(axis=0)
        spread = np.max(np.hypot(tr.x - cx, tr.y - cy) + reach, axis=0)  # (n,)
        o = self._opp
        ocx, ocy, orad = o.cx[rows], o.cy[rows], self._opp_reach[rows]
        gap = np.hypot(ocx - cx[k], ocy - cy[k]) - orad - spread[k]
        near = gap <= max(np.min(gap), 0.0)  # touching, or the nearest
        rn, kn = rows[near], k[near]
        use = before_goal[:, kn]
        circles = np.hypot(ocx[near] - tr.x[:, kn], ocy[near] - tr.y[:, kn])
        circles -= reach[:, kn]
        circles -= orad[near]  # bounds.circle_gap of every pair of the block
        circles[~use] = np.inf
        # each candidate's pair of nearest circles, and of least centre-line gap (an
        # estimate of the published D; ties all count). The centre-line gap is at
        # least the circle gap, so only pairs whose circles are nearer than the
        # nearest-circle pair's centre-line gap can have the least: only those get
        # it. (Which pairs come first decides how many the bounds rule out later,
        # never the result.)
        nearest = circles.min(axis=1, keepdims=True)
        first = (circles == nearest) & use
        some = np.flatnonzero(np.isfinite(nearest[:, 0]))
        if some.size:
            j0 = np.argmin(circles[some], axis=1)
            bar = np.full(len(best), -np.inf)
            bar[some] = centre_line_gap(*self._pair_zones(tr, rx, ry, some, kn[j0], rn[j0]))
            pi, j = np.nonzero(use & (circles <= bar[:, None]))
            est = centre_line_gap(*self._pair_zones(tr, rx, ry, pi, kn[j], rn[j]))
            least = np.full(len(best), np.inf)
            np.minimum.at(least, pi, est)
            pick = est == least[pi]
            first[pi[pick], j[pick]] = True
        pi, j = np.nonzero(first)
        values = pair_values(*self._pair_zones(tr, rx, ry, pi, kn[j], rn[j]), p.samples, p.method)
        np.maximum.at(best, pi, values)

        coarse = np.where(circles > 0, -circles, np.inf)  # Int <= coarse
        pi, j = np.nonzero(use & ~first & may_beat(coarse, best[:, None]))
        row, col = rn[j], kn[j]
        far = ~near
        if far.any():
            fp, fj = np.nonzero(before_goal[:, k[far]] & may_beat(-gap[far], best[:, None]))
            if fp.size:
                frow, fcol = rows[far][fj], k[far][fj]
                c = np.hypot(o.cx[frow] - tr.x[fp, fcol], o.cy[frow] - tr.y[fp, fcol])
                c -= reach[fp, fcol]
                c -= self._opp_reach[frow]
                keep = may_beat(np.where(c > 0, -c, np.inf), best[fp])
                pi = np.concatenate((pi, fp[keep]))
                row = np.concatenate((row, frow[keep]))
                col = np.concatenate((col, fcol[keep]))
        if pi.size:
            ego = self._ego_zones(tr, rx, ry, pi, col)
            bounded_max(best, pi, ego, o[row], p.samples, p.method, first=False)
        return best

    def _pair_zones(
        self,
        tr: PlanStates,
        rx: Array,
        ry: float,
        pi: np.ndarray,
        cols: np.ndarray,
        rows: np.ndarray,
    ) -> tuple[Ellipse, Ellipse]:
        """The zones of the pairs (candidate pi at step cols, opponent row rows), flat (B,)."""
        return self._ego_zones(tr, rx, ry, pi, cols), self._opp[rows]

    def _ego_zones(self, tr: PlanStates, rx: Array, ry: float, pi: np.ndarray, cols: np.ndarray):
        """The ego zones of candidates ``pi`` at grid steps ``cols``, flat (B,)."""
        return Ellipse.derived(
            (
                tr.x[pi, cols],
                tr.y[pi, cols],
                rx[pi, cols],
                np.full(pi.size, ry),
                tr.heading[pi, cols],
            )
        )

    def _columns(self, v: Array, s: Array) -> int:
        """How many grid steps the candidates (P, T) need: up to the step after
        each one's last step before the goal (the jerk stencil reaches one on),
        and at least its first moving step (where its course is taken from)."""
        t = self.t.size
        last = t - 1 - np.argmax(s[:, ::-1] < self.goal, axis=1)  # the last step before it
        last = np.where(s[:, 0] < self.goal, last, 0)
        first_moving = np.argmax(v >= STOP_SPEED, axis=1)
        return int(min(t, max(np.max(last) + 3, np.max(first_moving) + 1, 3)))

    def evaluate(self, free: Array) -> Breakdown:
        """Q with every term for candidates (P, D), all in one batch."""
        p = self.params
        v, a, s = self._motion(np.atleast_2d(free))
        t_global = travel_time(self.t, s, self.goal, p.v_max)
        tr = self._track(v, a, s, self._columns(v, s))  # later steps never count
        before_goal = tr.s < self.goal  # (P, n): the steps that count

        # comfort up to the goal (after it the ego has arrived)
        j_long, j_lat = self._jerks(tr.v, tr.heading)
        mask = np.concatenate((before_goal[:, :1], before_goal[:, :-1]), axis=1)
        c_longi, c_lat = comfort_constraints(
            np.where(mask, j_long, 0.0),
            np.where(mask, j_lat, 0.0),
            max(p.tau_long - COMFORT_MARGIN, 0.0),
            max(p.tau_lat - COMFORT_MARGIN, 0.0),
        )
        c_acc = np.max(np.where(mask, np.maximum(tr.a - p.a_max, p.a_min - tr.a), -np.inf), axis=1)
        c_acc = np.where(np.isfinite(c_acc), c_acc, -1.0)

        max_int = self._max_interaction(tr, before_goal)
        finite = np.isfinite(max_int)
        c_safe = np.where(
            finite, beta(np.where(finite, max_int, 0.0), p.beta.M, p.beta.p, p.beta.alpha), 0.0
        )
        terms = objective(t_global, c_safe, c_longi, c_lat, p.w1, p.w2, p.psi.M, p.psi.p)
        acc_penalty = psi(c_acc, p.psi.M, p.psi.p)
        v_min = np.min(np.where(mask, tr.v, np.inf), axis=1)
        return Breakdown(
            terms.q + acc_penalty,
            t_global,
            c_safe,
            max_int,
            c_longi,
            c_lat,
            c_acc,
            v_min,
            terms,
            acc_penalty,
        )

"""Certify the optimizer's plan between the planning steps (``optimize(..., continuous=True)``).

The swarm minimises Q with Int sampled on the planning grid (every ``dt``). A
fast opponent can cross the ego's zone between two grid steps that both show a
gap, and the swarm then returns a plan that looks safe and is not. With
``continuous=True`` the plan is checked, after the swarm, with the
continuous-time machinery of :mod:`trajeval_viz.safety.continuous` and
:mod:`trajeval_viz.safety.steps` (exact geometry between the samples, the
model of ``docs/metrics.md``, "Between the samples": each agent's position,
speed and heading linear in time between two grid steps, the zone
``safety_zone`` of the interpolated state):

1. The swarm's best plan, exported as ``optimize()`` exports it (up to the first
   grid step at or past the goal), is evaluated with ``continuous=True``; that
   evaluation is the result's ``after``. If its continuous sup Int is < 0 (no
   contact at any instant), or if its *sampled* max Int is already >= 0 (the
   plan claims no safety: Q's weights accepted an overlap, there is nothing
   to certify), the plan is returned unchanged (status ``"certified"``,
   ``"overlapping"``).
2. Otherwise a contact slipped between the planning steps. Every plan the swarm
   evaluated (its whole history, ranked by Q) is checked for a contact at any
   instant, in batches (:class:`ContactCheck`: a bounding-circle bound over
   each candidate-opponent step decides most; the rest get a lower bound on the
   gap at the ends and, where the Lipschitz bound does not prove the step free,
   the piece search :func:`~trajeval_viz.safety.steps.refine` cutting it into
   ``SPLIT`` parts per level until every part is proved free or a point
   overlaps), until the contact-free plan of lowest Q is found.
3. The swarm runs again (same settings, the same seeds with that plan first),
   with every candidate that touches at any instant, samples included, given
   ``Q + CONTACT_PENALTY`` (1e6): a contact-free plan beats every touching one,
   so the re-run searches among contact-free plans (death-penalty constraint
   handling: the penalty is far above the Q of any plan the swarm would
   otherwise keep, so no saving in Q can pay for a contact). A candidate is
   checked only if its Q is below its particle's best so far (otherwise it
   cannot become a personal or the global best, so whether it touches changes
   nothing). The re-run is not reported to
   ``callback`` (its iterations would read as the first swarm's), so it cannot
   be cancelled; it is skipped when the first swarm was cancelled.
4. Of the contact-free plans found (the history's and the re-run's), the one of
   lowest Q (the swarm's own objective, without the penalty) is verified with
   ``evaluate(..., continuous=True)`` (the next ones, up to ``VERIFY``, should
   that find a graze the batch check did not) and returned (status
   ``"replaced"``, source ``"history"`` or ``"rerun"``). If there is none, the
   swarm's best is returned and the certificate says so (``certified=False``,
   status ``"failed"``).

Guarantee: a plan is returned as certified only after ``evaluate(...,
continuous=True)`` of its exported track found no contact (every pair's
``sup_int < 0``), so when ``certified`` the returned plan's continuous
``sup_int`` is < 0; and its sampled max Int then is too (the exact zones are
apart at every instant, the samples included). What is certified is the model
between the grid steps (linear states, not the path's arc) and the exact
geometry (``exact.py``), as documented in ``docs/metrics.md``.

The returned plan can have a higher Q than the swarm's best: ``Certificate.q``
against ``swarm_q`` is the price of certification.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..evaluation import Evaluation, align, evaluate, footprint
from ..safety.steps import AgentStates, AnyContact, Steps, refine
from ..safety.zone import Array, semi_axes
from .problem import PlanningProblem
from .pso import PSOResult, PSOSettings, pso

STATUSES = ("certified", "replaced", "overlapping", "failed")
CHUNK = 64  # plans of the history checked per batch (doubling)
VERIFY = 3  # at most this many contact-free plans are verified with evaluate()
MAX_PAIRS = 200_000  # candidate x opponent-sample pairs per batch of the contact check
SPLIT = 4  # parts a piece is cut into per level of the contact search
CONTACT_PENALTY = 1e6  # added to Q in the re-run for a plan that touches (samples included)


@dataclass(frozen=True, kw_only=True)
class Certificate:
    """What the check between the planning steps found (``optimize(..., continuous=True)``).

    status: ``"certified"`` (the swarm's best has no contact at any instant),
    ``"replaced"`` (it had one between the steps; the contact-free plan of lowest
    Q found replaced it), ``"overlapping"`` (its sampled max Int is already >= 0:
    no safety claimed), ``"failed"`` (it had a contact between the steps and no
    contact-free plan was found: the swarm's best is returned, uncertified).
    sup_int, sup_int_t, other: the returned plan's continuous supremum of the
    exact Int (m² or -m, None without opponents), its time (s), with whom.
    swarm_*: for the swarm's own best plan, its continuous sup Int, its first
    contact (s, None if none) and the opponent of that contact (else of the sup).
    q, swarm_q: Q (as the swarm minimises it) of the returned plan and of the
    swarm's best. source: where the returned plan comes from (``"swarm"``,
    ``"history"``, ``"rerun"``). checked: plans checked between the steps;
    rerun_evaluations: evaluations of the re-run swarm (0 if none);
    wall_time_s: the time certification took, the continuous evaluation of
    the returned plan included.
    """

    status: str
    sup_int: float | None
    sup_int_t: float | None
    other: str | None
    swarm_sup_int: float | None
    swarm_first_contact_t: float | None
    swarm_other: str | None
    q: float
    swarm_q: float
    source: str
    checked: int
    rerun_evaluations: int
    wall_time_s: float

    @property
    def certified(self) -> bool:
        """The returned plan's zones are apart at every instant (sup Int < 0)."""
        return self.status in ("certified", "replaced")

    def sentence(self) -> str:
        """The certificate in one or two plain sentences."""

        def swarm() -> str:
            return (
                "the swarm's best plan, apart at the planning steps, touches "
                f"{self.swarm_other}'s zone at t = {self.swarm_first_contact_t:.2f} s under "
                f"the exact check between them (continuous sup Int {self.swarm_sup_int:.3g})"
            )

        if self.status == "certified":
            if self.sup_int is None:
                return "Certified between the planning steps: no opponent."
            return (
                "Certified between the planning steps: the zones stay apart at every "
                f"instant (continuous sup Int {self.sup_int:.3g} with {self.other} at "
                f"t = {self.sup_int_t:.2f} s)."
            )
        if self.status == "replaced":
            where = "its history" if self.source == "history" else "a penalised re-run"
            return (
                f"Certified between the planning steps after a replacement: {swarm()}; the "
                f"contact-free plan of lowest Q found ({where}, {self.checked} plans checked) "
                f"is returned instead, its Q in the swarm {self.q:.4g} against {self.swarm_q:.4g}, "
                f"continuous sup Int {self.sup_int:.3g}."
            )
        if self.status == "overlapping":
            return (
                "Not certified: the plan's zones overlap at the planning steps already "
                f"(continuous sup Int {self.sup_int:.3g} with {self.other} at "
                f"t = {self.sup_int_t:.2f} s); Q's weights accepted the overlap."
            )
        which = (
            "the swarm's and a re-run with contacts penalised"
            if self.rerun_evaluations
            else "the swarm's; no re-run after a cancel"
        )
        return (
            f"NOT certified between the planning steps: {swarm()}, and none of the "
            f"{self.checked} plans checked ({which}) is contact-free; the swarm's best "
            "is returned."
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "certified": self.certified,
            "sup_int": self.sup_int,
            "sup_int_t": self.sup_int_t,
            "other": self.other,
            "swarm_sup_int": self.swarm_sup_int,
            "swarm_first_contact_t": self.swarm_first_contact_t,
            "swarm_other": self.swarm_other,
            "q": self.q,
            "swarm_q": self.swarm_q,
            "source": self.source,
            "checked": self.checked,
            "rerun_evaluations": self.rerun_evaluations,
            "wall_time_s": self.wall_time_s,
        }


def _worst(ev: Evaluation) -> tuple[float | None, float | None, str | None, float | None]:
    """The continuous sup Int over every pair, its time, the pair (that of the
    first contact, if any), and the first contact of any pair (None where absent)."""
    pairs = [p for p in ev.pairs if p.sup_int is not None]
    if not pairs:
        return None, None, None, None
    w = max(pairs, key=lambda p: p.sup_int)
    contacts = [p for p in ev.pairs if p.first_contact_t is not None]
    if not contacts:
        return w.sup_int, w.sup_int_t, w.other, None
    first = min(contacts, key=lambda p: p.first_contact_t)
    return w.sup_int, w.sup_int_t, first.other, first.first_contact_t


def _sampled_max(ev: Evaluation) -> float | None:
    return ev.worst.max_int if ev.worst is not None else None


class ContactCheck:
    """Whether candidate plans (K, D) touch any opponent at any instant of their
    exported track (grid steps up to the first at or past the goal), under the
    model between samples, in one batch.

    Every opponent sample on the planning grid is a row; a row is joined to the
    next grid step if the opponent exists there too (a model step), else it
    stands alone. A candidate-row step is decided free when the distance from
    the origin to the segment of relative centre positions exceeds both zones'
    largest semi-axes over the step (circumscribed circles); the others get a
    lower bound on the gap at both ends (separating axes, else the exact Int) and,
    where the Lipschitz bound of :mod:`trajeval_viz.safety.steps` does not
    prove them free, its piece search (:func:`~trajeval_viz.safety.steps.refine`,
    ``SPLIT`` parts per level, stopped at each candidate's first contact).
    """

    def __init__(self, problem: PlanningProblem):
        self.problem = problem
        p = problem.params
        self.ttc, self.d_safe = p.ttc_th, p.d_safe
        t = problem.t + problem.ego.t[0]
        rows, base = [], 0
        for o in problem.opponents:
            steps, x, y, h, v = align(o, t)
            n = steps.size
            joined = np.append(np.diff(steps) == 1, False)  # the next grid step is there too
            length, width = footprint(o, t[steps], p)  # per sample, as evaluate sizes it
            rows.append((steps, base + np.arange(n) + joined, x, y, h, v, length, width))
            base += n
        cols = [np.concatenate(c) for c in zip(*rows, strict=True)] if rows else [np.zeros(0)] * 8
        self.step, self.next = cols[0].astype(np.int64), cols[1].astype(np.int64)
        self.x, self.y, self.h, self.v = cols[2:6]
        self.size = np.stack(cols[6:8], axis=1)
        self.reach = np.maximum(
            *semi_axes(self.size[:, 0], self.size[:, 1], self.v, self.ttc, self.d_safe)
        )
        self.checked = 0

    def ends(self, s: Array) -> np.ndarray:
        """The exported track's length (grid steps) for progress s (K, T), as
        :func:`~.optimize.track_agent` cuts it."""
        reached = s >= self.problem.goal
        end = np.where(reached.any(axis=1), np.argmax(reached, axis=1) + 1, s.shape[1])
        return np.maximum(end, 3)

    def free(self, positions: Array) -> np.ndarray:
        """(K,) True where the candidate's zones stay apart from every opponent's
        at every instant of its exported track."""
        positions = np.atleast_2d(positions)
        self.checked += len(positions)
        if not self.step.size or not len(positions):
            return np.ones(len(positions), bool)
        per = max(1, MAX_PAIRS // self.step.size)  # candidates per batch (memory)
        return np.concatenate(
            [self._free(positions[i : i + per]) for i in range(0, len(positions), per)]
        )

    def _free(self, positions: Array) -> np.ndarray:
        pb = self.problem
        k_count = len(positions)
        ok = np.ones(k_count, bool)
        tr = pb.track(positions)
        end = self.ends(tr.s)
        ego_len, ego_wid = pb.length, pb.width
        ego_reach = np.maximum(*semi_axes(ego_len, ego_wid, tr.v, self.ttc, self.d_safe))
        c, r = np.nonzero(self.step[None, :] < end[:, None])  # rows within each track
        lo = self.step[r]
        r2 = np.where(self.step[self.next[r]] < end[c], self.next[r], r)  # the step's far end
        hi = self.step[r2]
        # bounding circles over the step: distance from the origin to the segment of
        # relative centres, minus both zones' largest semi-axes over it
        px, py = self.x[r] - tr.x[c, lo], self.y[r] - tr.y[c, lo]
        qx, qy = self.x[r2] - tr.x[c, hi], self.y[r2] - tr.y[c, hi]
        dx, dy = qx - px, qy - py
        u = np.clip(-(px * dx + py * dy) / np.maximum(dx * dx + dy * dy, 1e-300), 0.0, 1.0)
        dist = np.hypot(px + u * dx, py + u * dy)
        reach = np.maximum(ego_reach[c, lo], ego_reach[c, hi])
        reach += np.maximum(self.reach[r], self.reach[r2])
        open_ = np.flatnonzero(dist - reach <= 0)
        if not open_.size:
            return ok
        c, r, r2, lo, hi = c[open_], r[open_], r2[open_], lo[open_], hi[open_]
        n = c.size

        def flat(a: Array, b: Array) -> Array:
            return np.stack((a, b), axis=1).ravel()

        t = pb.t
        ego = AgentStates(
            flat(t[lo], t[hi]),
            flat(tr.x[c, lo], tr.x[c, hi]),
            flat(tr.y[c, lo], tr.y[c, hi]),
            flat(tr.heading[c, lo], tr.heading[c, hi]),
            flat(tr.v[c, lo], tr.v[c, hi]),
            np.full(2 * n, ego_len, dtype=float),
            np.full(2 * n, ego_wid, dtype=float),
        )
        opp = AgentStates(
            ego.t,
            flat(self.x[r], self.x[r2]),
            flat(self.y[r], self.y[r2]),
            flat(self.h[r], self.h[r2]),
            flat(self.v[r], self.v[r2]),
            flat(self.size[r, 0], self.size[r2, 0]),
            flat(self.size[r, 1], self.size[r2, 1]),
        )
        st = Steps(ego, opp, np.arange(0, 2 * n, 2), self.ttc, self.d_safe)
        both = np.arange(n)
        va, vb = st.gap_value(both, np.zeros(n)), st.gap_value(both, np.ones(n))
        touch = np.zeros(k_count, bool)
        touch[c[(va >= 0) | (vb >= 0)]] = True
        refine(st, both, va, vb, st.gap_value, SPLIT, AnyContact(c, touch))
        ok &= ~touch
        return ok


def certify(
    problem: PlanningProblem,
    result: PSOResult,
    settings: PSOSettings,
    seeds: Array,
    export: Callable[[Array], Any],
) -> tuple[PSOResult, Evaluation, Certificate]:
    """Certify the swarm's ``result`` between the planning steps (see the module).

    export(position) -> the scenario with that plan as the ego track. Returns the
    swarm's result with the returned plan as its best (``best_position``,
    ``best_value``; the history is the swarm's own), the continuous evaluation of
    that plan (``after``) and the :class:`Certificate`.
    """
    start = time.perf_counter()
    after = evaluate(export(result.best_position))
    sup, sup_t, other, contact_t = _worst(after)
    sampled = _sampled_max(after)

    def done(status, res, ev, q, source, check, rerun) -> tuple[PSOResult, Evaluation, Certificate]:
        s, st, o, _ = _worst(ev)
        cert = Certificate(
            status=status,
            sup_int=s,
            sup_int_t=st,
            other=o,
            swarm_sup_int=sup,
            swarm_first_contact_t=contact_t,
            swarm_other=other,
            q=float(q),
            swarm_q=float(result.best_value),
            source=source,
            checked=check,
            rerun_evaluations=rerun,
            wall_time_s=time.perf_counter() - start,
        )
        return res, ev, cert

    if sup is None or sup < 0:
        return done("certified", result, after, result.best_value, "swarm", 1, 0)
    if sampled is not None and sampled >= 0:
        return done("overlapping", result, after, result.best_value, "swarm", 1, 0)

    check = ContactCheck(problem)
    check.checked = 1
    found = _history_best(check, result)
    rerun_evaluations = 0
    xs, qs = np.zeros((0, problem.lower.size)), np.zeros(0)
    if result.stop_reason != "cancelled":  # the user stopped the swarm: no re-run
        start_at = seeds if found is None else np.concatenate((found[1][None], seeds))
        xs, qs, rerun_evaluations = _rerun(problem, settings, start_at, check)

    # the contact-free plans of lowest Q, verified by evaluate(continuous=True)
    sources = ["rerun"] * qs.size
    if found is not None:
        xs, qs = np.concatenate((found[1][None], xs)), np.concatenate(([found[0]], qs))
        sources = ["history"] + sources
    for k in np.argsort(qs, kind="stable")[:VERIFY]:
        ev = evaluate(export(xs[k]))
        if _worst(ev)[0] is None or _worst(ev)[0] < 0:
            best = replace(result, best_position=xs[k].copy(), best_value=float(qs[k]))
            return done("replaced", best, ev, qs[k], sources[k], check.checked, rerun_evaluations)
    return done(
        "failed", result, after, result.best_value, "swarm", check.checked, rerun_evaluations
    )


def _history_best(check: ContactCheck, result: PSOResult) -> tuple[float, Array] | None:
    """Step 2: the contact-free plan of lowest Q in the swarm's history (its Q and
    position), checked in batches of doubling size from the lowest Q; None if none."""
    positions = np.concatenate([it.positions for it in result.history])
    values = np.concatenate([it.values for it in result.history])
    order = np.argsort(values, kind="stable")
    order = order[np.isfinite(values[order])]
    positions, values = positions[order], values[order]
    begin, size = 0, CHUNK
    while begin < len(positions):
        free = np.flatnonzero(check.free(positions[begin : begin + size]))
        if free.size:
            return float(values[begin + free[0]]), positions[begin + free[0]]
        begin, size = begin + size, 2 * size
    return None


def _rerun(
    problem: PlanningProblem, settings: PSOSettings, seeds: Array, check: ContactCheck
) -> tuple[Array, Array, int]:
    """Step 3: the swarm again from ``seeds``, with contacts between the steps
    penalised (not reported to a callback: its iterations would read as the first
    swarm's). Returns the contact-free plans it evaluated (positions, Q) and its
    evaluations."""
    seen: list[tuple[Array, Array]] = []
    # each particle's best penalised value so far, as pso() keeps it: a candidate
    # whose Q is not below it cannot become a personal (or the global) best, so
    # whether it touches changes nothing and it is not checked
    own_best = np.full(settings.particles, np.inf)

    def penalised(x: Array) -> Array:
        b = problem.evaluate(x)
        free = np.zeros(len(x), bool)
        maybe = np.flatnonzero((b.max_int < 0) & (b.q < own_best))
        free[maybe] = check.free(x[maybe])  # the others touch at a sample anyway
        seen.append((x[free], b.q[free]))
        f = b.q + np.where(free, 0.0, CONTACT_PENALTY)
        np.minimum(own_best, f, out=own_best)
        return f

    evaluations = pso(penalised, problem.lower, problem.upper, settings, seeds=seeds).evaluations
    return (
        np.concatenate([x for x, _ in seen]),
        np.concatenate([q for _, q in seen]),
        evaluations,
    )

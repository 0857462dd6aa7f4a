"""``optimize()``: the ego's speed profile that minimizes Q, found by the swarm."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ..comfort import STOP_SPEED
from ..evaluation import Evaluation, evaluate
from ..limits import MAX_EVALUATIONS, MAX_ITERATIONS, MAX_PARTICLE_STEPS, MAX_PARTICLES
from ..objective import TERM_BY_KEY
from ..safety.zone import Array
from ..scenario.model import Agent, Scenario
from .certify import Certificate, certify
from .problem import Breakdown, PlanningProblem
from .pso import Iteration, PSOResult, PSOSettings, pso
from .seeds import start_positions


def budget_problem(particles: int, iterations: int, steps: int = 0) -> str | None:
    """Why a swarm of ``particles`` x ``iterations`` on a planning grid of ``steps``
    is refused, or None when it is within the bounds of :mod:`trajeval_viz.limits`."""
    if not 2 <= particles <= MAX_PARTICLES:
        return f"particles must be in 2..{MAX_PARTICLES}, got {particles}"
    if not 1 <= iterations <= MAX_ITERATIONS:
        return f"iterations must be in 1..{MAX_ITERATIONS}, got {iterations}"
    if particles * (iterations + 1) > MAX_EVALUATIONS:
        return (
            f"particles x (iterations + 1) = {particles * (iterations + 1):,} evaluations is "
            f"above the bound of {MAX_EVALUATIONS:,} (minutes of work); use fewer of either"
        )
    if particles * steps > MAX_PARTICLE_STEPS:
        return (
            f"particles x planning steps = {particles} x {steps:,} is above the bound of "
            f"{MAX_PARTICLE_STEPS:,} (memory); use fewer particles or a shorter horizon"
        )
    return None


@dataclass(kw_only=True)
class OptimizationResult:
    """The optimized ego track with the metrics before and after, and the swarm's
    history. ``before`` (the scenario's own ego track) is evaluated when first
    asked for, unless given: a sweep of many runs never needs it."""

    scenario: Scenario  # with the optimized ego track
    track: Agent
    after: Evaluation
    pso: PSOResult
    problem: PlanningProblem
    wall_time_s: float
    seed: int
    particles: int
    iterations: int
    # with continuous=True: the check of the plan between the planning steps (certify.py)
    certificate: Certificate | None = None
    given_before: Evaluation | None = field(default=None, repr=False)

    @cached_property
    def before(self) -> Evaluation:
        """The metrics of the scenario's own ego track, under the run's parameters."""
        return (
            self.given_before if self.given_before is not None else evaluate(self.problem.scenario)
        )

    @property
    def certified(self) -> bool | None:
        """Whether the plan is certified contact-free at every instant (None: continuous off)."""
        return self.certificate.certified if self.certificate else None

    @property
    def history(self) -> list[Iteration]:
        return self.pso.history

    @property
    def evaluations(self) -> int:
        return self.pso.evaluations

    @property
    def iterations_run(self) -> int:
        """Iterations the swarm actually ran (``iterations`` is the budget)."""
        return self.pso.iterations

    @property
    def stop_reason(self) -> str:
        """Why the swarm stopped: ``"budget"``, ``"patience"`` or ``"cancelled"``."""
        return self.pso.stop_reason

    def stopped(self) -> str:
        """One sentence: where the swarm stopped and why."""
        run = f"{self.iterations_run} of {self.iterations} iterations"
        if self.stop_reason == "budget":
            return f"ran all {self.iterations} iterations (the budget)"
        if self.stop_reason == "cancelled":
            return f"cancelled after {run}"
        patience, tol = PSOSettings.patience, PSOSettings.tol
        return (
            f"stopped after {run} (patience): Q improved by no more than {tol:g} (relative) "
            f"in the {patience} iterations since iteration {self.iterations_run - patience}"
        )

    @property
    def stop_duration(self) -> float:
        """Seconds of the optimized track with ego speed < 0.1 m/s."""
        v, t = self.track.speed, self.track.t
        dt = np.diff(t, append=t[-1])
        return float(np.sum(dt[v < STOP_SPEED]))

    @cached_property
    def best_terms(self) -> Breakdown:
        """Q, its criteria and its terms for the best-so-far particle after every
        iteration: a Breakdown of (K,) arrays, K = len(history), in one batch."""
        return self.problem.evaluate(np.stack([it.best_position for it in self.history]))

    @cached_property
    def shortfall(self) -> float:
        """Path length (m) the optimized profile still has ahead of it at the end
        of the horizon; 0 when it reaches the goal."""
        s = self.problem.track(self.pso.best_position).s
        return float(max(self.problem.goal - s[-1], 0.0))

    @property
    def reached_goal(self) -> bool:
        return self.shortfall == 0.0

    @property
    def improved(self) -> bool:
        """Whether the plan's Q is at most the original track's: only then is it
        an optimization (a swarm on a planning grid can do worse than a recording)."""
        return self.after.q <= self.before.q

    def worse_warning(self) -> str | None:
        """A sentence when the plan is worse than the original track (higher Q)."""
        if self.improved:
            return None
        return (
            f"no better plan found: the swarm's best has Q {self.after.q:.4g}, the original "
            f"track {self.before.q:.4g}; the plan is not an optimization of it"
        )

    # --- what the plan achieves: the facts a status line states ------------------

    @property
    def best_overlap(self) -> float | None:
        """The plan's largest zone overlap (m²: the max Int of its worst pair, under
        the run's method) when its zones overlap an opponent's at some step; None
        when they stay apart (or there are no opponents)."""
        worst = self.after.worst
        return worst.max_int if worst is not None and worst.max_int > 0 else None

    @property
    def comfort_exceeded(self) -> bool:
        """Whether the plan's jerks exceed a comfort threshold (C_longi or C_lat > 0)."""
        return self.after.c_longi > 0 or self.after.c_lat > 0

    @property
    def feasible(self) -> bool:
        """Whether the plan meets every constraint of the paper: zones apart from
        every opponent's at every step and jerks within the comfort thresholds.
        False: the swarm found no such plan under these parameters."""
        return self.best_overlap is None and not self.comfort_exceeded

    @property
    def penalty_share(self) -> float:
        """The share (0..1) of the plan's Q made by the comfort penalties
        psi(C_longi) + psi(C_lat)."""
        shares = self.after.term_shares
        return shares["comfort_long"] + shares["comfort_lat"]

    @property
    def penalties_dominate(self) -> bool:
        """Whether the comfort penalties make more than half of the plan's Q."""
        return self.penalty_share > 0.5

    def horizon_note(self) -> str | None:
        """A sentence when the plan's horizon was cut to the opponents' data
        (:func:`~.problem.data_horizon`), else None."""
        pb = self.problem
        if not pb.clipped:
            return None
        return (
            f"The plan ends at t = {pb.ego.t[0] + pb.horizon:.2f} s, where the opponents' data "
            f"end: params.horizon {pb.params.horizon:g} s was cut to {pb.horizon:g} s (beyond "
            "it nothing would judge the plan's safety)."
        )

    def rank_note(self) -> str | None:
        """A sentence when one of Q's terms is so large that the others change Q by
        less than its float precision (the exponential β of a deep overlap): Q
        then ranks plans by that term alone, and where the plan's safety term is
        its floor (its worst overlap is at the first sample, which no plan moves)
        it cannot rank the plans that reach it: the plan shown is one of many of
        equal Q.
        None when every term counts. The objective is the paper's as written;
        this says what its sum can tell apart in float64."""
        a = self.after
        terms = {k: float(v) for k, v in a.objective.components().items()}
        big = max(terms, key=terms.__getitem__)
        rest = sum(v for k, v in terms.items() if k != big)
        if rest == 0.0 or terms[big] + rest != terms[big]:
            return None
        title = TERM_BY_KEY[big].symbol
        words = (
            f"Q ranks plans by {title} = {terms[big]:.4g} alone: the other terms "
            f"({rest:.3g} together) change it by less than its float precision "
            f"({np.spacing(terms[big]):.2g})"
        )
        w = a.worst
        if big == "safety" and w is not None and w.max_int > 0 and w.t_max_int == a.t[0]:
            words += (
                f", and this plan's {title} is its floor, the overlap with {w.other} at "
                f"t = {w.t_max_int:.2f} s (the first sample, which no plan moves): Q cannot rank "
                "the plans that reach it, so this one is the swarm's pick among plans of equal "
                "Q, not a choice"
            )
        return words + "."

    def goal_warning(self) -> str | None:
        """A sentence for the user when the goal is not reached within the horizon."""
        if self.reached_goal:
            return None
        pb = self.problem
        advice = (
            f"The horizon was cut from params.horizon {pb.params.horizon:g} s to the opponents' "
            "data, so a longer one cannot be judged."
            if pb.clipped
            else "Raise params.horizon."
        )
        return (
            f"the optimized track does not reach the goal within the {pb.horizon:g} s horizon: "
            f"{self.shortfall:.1f} m of the {pb.goal:.1f} m path remain. The swarm "
            f"counted T_global = horizon + remaining / v_max; 'after' shows the track's own "
            f"{self.after.t_global:g} s. {advice}"
        )

    def describe(self) -> str:
        """The decision the swarm took, in one paragraph of plain facts: how the
        ego's speed changed, when it arrives, how close the zones come, comfort."""
        b, a = self.before, self.after
        t, v = a.t, a.speed  # scenario time, as in explain() and the app
        k = int(np.argmin(v))
        if self.stop_duration > 0:
            first = t[np.argmax(v < STOP_SPEED)]
            motion = f"stands still for {self.stop_duration:.1f} s from t = {first:.1f} s"
        elif v[k] < b.speed.min() - 0.05:
            motion = f"slows to {v[k]:.2f} m/s at t = {t[k]:.1f} s"
        else:
            motion = f"keeps at least {v[k]:.2f} m/s"
        dt = a.t_global - b.t_global
        timing = (
            f"reaches the goal after {a.t_global:.2f} s, {abs(dt):.2f} s "
            f"{'later' if dt > 0 else 'earlier'} than the original ({b.t_global:.2f} s)"
            if self.reached_goal
            else f"does not reach the goal within the horizon ({self.shortfall:.1f} m short)"
        )
        if self.improved:
            lines = [f"The optimized ego {motion} and {timing}."]
        else:
            lines = [
                f"No better plan found: the swarm's best (Q {a.q:.4g}) is worse than the "
                f"original track (Q {b.q:.4g}). That plan {motion} and {timing}."
            ]
        if a.worst is not None and b.worst is not None:
            lines.append(
                f"At worst its zone {_closeness(a.worst.max_int, a.worst.other)} "
                f"(the original's {_closeness(b.worst.max_int, b.worst.other)})"
                + ("." if a.params.method == "exact" else f", by the {a.params.method} method.")
            )
        p = a.params
        jl, jt = float(np.abs(a.j_long).max()), float(np.abs(a.j_lat).max())
        within = "within" if a.c_longi <= 0 and a.c_lat <= 0 else "beyond"
        lines.append(
            f"Jerks {within} the comfort limits: max |j_long| {jl:.2f} (tau {p.tau_long:g}), "
            f"max |j_lat| {jt:.2f} m/s³ (tau {p.tau_lat:g})."
        )
        rank = self.rank_note()
        if rank:
            lines.append(rank[0].upper() + rank[1:])
        if self.certificate:
            lines.append(self.certificate.sentence())
        if self.problem.clipped:
            lines.append(self.horizon_note())
        return " ".join(lines)

    def best_track(self, iteration: int) -> Agent:
        """The best-so-far ego track after ``iteration`` (for scrubbing the history)."""
        return self.problem_track(self.history[iteration].best_position)

    def problem_track(self, position: Array) -> Agent:
        return track_agent(self.problem, position)

    def to_dict(self) -> dict[str, Any]:
        """The documented JSON of ``trajeval-viz optimize --format json``."""
        return {
            "before": summary(self.before),
            "after": summary(self.after),
            "stop_duration": self.stop_duration,
            "reached_goal": self.reached_goal,
            "horizon": self.problem.horizon,
            "horizon_clipped": self.problem.clipped,
            "improved": self.improved,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
            "seed": self.seed,
            "particles": self.particles,
            "iterations": self.iterations,
            "iterations_run": self.iterations_run,
            "stop_reason": self.stop_reason,
        } | (
            {"certified": self.certified, "certificate": self.certificate.to_dict()}
            if self.certificate
            else {}
        )


def _closeness(max_int: float, other: str) -> str:
    """'overlaps X's by 0.24 m²' or 'stays 0.42 m from X's', for Int = A or -D."""
    if max_int > 0:
        return f"overlaps {other}'s by {max_int:.2f} m²"
    return f"stays {-max_int:.2f} m from {other}'s"


def summary(ev: Evaluation) -> dict[str, float | None]:
    worst = ev.worst
    return {
        "max_int": worst.max_int if worst else None,
        "c_safe": ev.c_safe,
        "t_global": ev.t_global,
        "c_longi": ev.c_longi,
        "c_lat": ev.c_lat,
        "q": ev.q,
        "v_min": float(ev.speed.min()),
    }


def track_agent(problem: PlanningProblem, position: Array) -> Agent:
    """The ego agent driving the profile ``position`` (D,), cut where it reaches the goal."""
    tr = problem.track(position[None, :])
    s, t = tr.s[0], problem.t
    reached = np.flatnonzero(s >= problem.goal)
    end = int(reached[0]) + 1 if reached.size else t.size
    end = max(end, 3)
    ego = problem.ego
    return Agent(
        ego.id,
        ego.type,
        ego.length,
        ego.width,
        t[:end] + ego.t[0],
        tr.x[0, :end],
        tr.y[0, :end],
        np.unwrap(tr.heading[0, :end]),
        tr.v[0, :end],
    )


def optimize(
    scenario: Scenario,
    *,
    particles: int = 40,
    iterations: int = 60,
    seed: int = 0,
    inertia: tuple[float, float] = (0.9, 0.4),
    cognitive: float = 1.5,
    social: float = 1.5,
    callback: Callable[[Iteration], None] | None = None,
    warm: Array | None = None,
    problem: PlanningProblem | None = None,
    **params: Any,
) -> OptimizationResult:
    """Minimize Q over the ego's speed profile along its path.

    params: overrides of the scenario's parameters (as for ``evaluate``).
    callback: called with each :class:`Iteration`; raise
    :class:`~trajeval_viz.optimization.pso.Cancelled` in it to stop early.
    warm: earlier plans (W, D) as free control points, the previous best first,
    to start from instead of the cold seeds (:mod:`.warm`, :func:`.seeds.start_positions`).
    problem: the :class:`PlanningProblem` of ``scenario`` under ``params``, if
    already built (a ValueError if it is another scenario's or parameters').
    Refuses (ValueError) a swarm beyond ``MAX_PARTICLES``, ``MAX_ITERATIONS``
    or ``MAX_EVALUATIONS``.
    """
    start = time.perf_counter()
    settings = PSOSettings(
        particles=particles,
        iterations=iterations,
        inertia=inertia,
        cognitive=cognitive,
        social=social,
        seed=seed,
    )
    sc = scenario.with_params(**params) if params else scenario
    refused = budget_problem(particles, iterations, sc.params.planning_steps)
    if refused:  # checked after the settings, which check the types
        raise ValueError(refused)
    if problem is None:
        problem = PlanningProblem(sc)
    elif problem.params != sc.params or problem.scenario.agents is not sc.agents:
        raise ValueError("problem: built for another scenario or other parameters")
    seeds, seed_values = start_positions(problem, warm, particles)
    result = pso(
        lambda x: problem.evaluate(x).q,
        problem.lower,
        problem.upper,
        settings,
        seeds=seeds,
        callback=callback,
        seed_values=seed_values,
    )
    certificate, after = None, None
    if sc.params.continuous:  # certify the plan between the planning steps (certify.py)
        export = lambda x: sc.with_ego_track(track_agent(problem, x))  # noqa: E731
        result, after, certificate = certify(problem, result, settings, seeds, export)
    return finish(problem, result, settings, start, after=after, certificate=certificate)


def finish(
    problem: PlanningProblem,
    result: PSOResult,
    settings: PSOSettings,
    started: float,
    before: Evaluation | None = None,
    after: Evaluation | None = None,
    certificate: Certificate | None = None,
) -> OptimizationResult:
    """The :class:`OptimizationResult` of a swarm's ``result`` on ``problem``
    (also of a swarm still running: its best so far), evaluated after unless
    given (before: when asked for, unless given); ``started``: its
    ``time.perf_counter()`` at the start."""
    sc = problem.scenario
    track = track_agent(problem, result.best_position)
    optimized = sc.with_ego_track(track)
    return OptimizationResult(
        scenario=optimized,
        track=track,
        after=after if after is not None else evaluate(optimized),
        pso=result,
        problem=problem,
        wall_time_s=time.perf_counter() - started,
        seed=settings.seed,
        particles=settings.particles,
        iterations=settings.iterations,
        certificate=certificate,
        given_before=before,
    )

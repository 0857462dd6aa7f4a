"""A live re-optimization round: after a change of the parameters, a warm run
from the archive's plans (shown at once), a cold run from the seeds (the
warm run may have settled in a worse basin), then a sweep of one parameter
around its value for the decision-vs-parameter strip. :func:`live_round`
yields each stage's result as it is ready; the caller shows them (the app's
Params tab does, on its background worker) and may stop the round between
or inside its stages."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from ..scenario import Scenario
from .optimize import OptimizationResult, finish, optimize
from .problem import PlanningProblem
from .pso import Cancelled, Iteration, PSOResult, PSOSettings
from .sweep import Sweep, sweep, sweep_values
from .warm import WARM_INERTIA, WARM_ITERATIONS, Archive, reoptimize


@dataclass(frozen=True, kw_only=True)
class Stage:
    """One stage of a round: ``name`` "warm", "cold" or "sweep"; ``result`` its
    run (an :class:`OptimizationResult`, a :class:`Sweep` for the sweep);
    ``elapsed`` (s) since the round started."""

    name: str
    result: OptimizationResult | Sweep
    elapsed: float


def warm_so_far(
    problem: PlanningProblem, it: Iteration, history: list[Iteration], started: float
) -> OptimizationResult:
    """The warm run's best so far at iteration ``it`` (``history``: its
    iterations up to ``it``), as a result to show while the run goes on."""
    settings = PSOSettings(iterations=WARM_ITERATIONS, inertia=WARM_INERTIA)
    so_far = PSOResult(it.best_position, it.best_value, it.evaluations, it.index, list(history))
    return finish(problem, so_far, settings, started)


def live_round(
    scenario: Scenario,
    archive: Archive,
    changes: dict[str, Any],
    swept: str,
    settings: dict[str, Any],
    *,
    live: Callable[[], bool] = lambda: True,
    on_warm: Callable[[PlanningProblem, Iteration], None] | None = None,
) -> Iterator[Stage]:
    """The stages of a round for ``scenario`` (its ego the one to plan for) under
    the parameter overrides ``changes``: the warm run from ``archive``, the cold
    run with the swarm ``settings`` (``optimize()`` keywords; it joins the
    archive), the sweep of ``swept`` around its value. ``live()`` is asked after
    every swarm iteration and between stages: once false, the round stops
    (raises :class:`Cancelled`). ``on_warm(problem, it)`` sees each of the warm
    run's iterations (to show its best so far, see :func:`warm_so_far`)."""
    start = time.perf_counter()

    def current(_it: Iteration | None = None) -> None:
        if not live():
            raise Cancelled

    def warm_callback(it: Iteration) -> None:
        current()
        if on_warm is not None:
            on_warm(problem, it)

    problem = PlanningProblem(scenario.with_params(**changes))
    warm = reoptimize(scenario, archive, callback=warm_callback, problem=problem, **changes)
    current()
    yield Stage(name="warm", result=warm, elapsed=time.perf_counter() - start)
    cold = optimize(scenario, callback=current, **settings, **changes)
    current()
    archive.add(cold)
    yield Stage(name="cold", result=cold, elapsed=time.perf_counter() - start)
    values = sweep_values(swept, float(getattr(problem.params, swept)))
    result = sweep(scenario, swept, values, archive, cancelled=lambda: not live(), **changes)
    if result is None:
        raise Cancelled
    current()
    yield Stage(name="sweep", result=result, elapsed=time.perf_counter() - start)

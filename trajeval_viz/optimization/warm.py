"""Warm starts: re-optimize after a parameter change from what earlier runs found.

A cold run (:func:`~.optimize.optimize`) starts from the physically meaningful
seed profiles and random particles. After a parameter change the earlier
runs' plans are usually near the new optimum, or in its basin, so a warm run
starts from the best of the :class:`Archive` of earlier plans (each run's
best-so-far after every iteration: the path its search took, from broad to
converged), the previous best with its wait stretched or shortened, the seed
profiles and comfortable speed changes, all ranked under the new parameters
in one batch (:func:`.seeds.start_positions`); ``WARM_RANDOM`` random
particles keep it exploring. It runs ``WARM_ITERATIONS`` iterations with less
inertia (``WARM_INERTIA``): starting near good plans, the swarm needs to
refine more than to roam. 30 iterations of 40 particles are half the cold
budget: 20 left the warm Q up to 6% above the cold run's on the bundled
scenario, 30 up to 2.3% (benchmarks/warm.py; docs/optimization.md).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..safety.zone import Array
from ..scenario.model import Scenario
from .optimize import OptimizationResult, optimize
from .problem import PlanningProblem
from .pso import Iteration
from .seeds import fitted

WARM_ITERATIONS = 30
WARM_INERTIA = (0.7, 0.4)
ARCHIVE_RUNS = 48  # runs kept


class Archive:
    """Speed profiles v(t) (m/s) of earlier runs' plans, on the planning grid
    they were found on, refitted to any later problem's control points (a
    changed horizon or step still warms). A warm start takes the newest run's
    whole path (its best-so-far after every iteration) and every older run's
    final best: ~20 + ``ARCHIVE_RUNS`` plans, one batch to rank."""

    def __init__(self, runs: int = ARCHIVE_RUNS) -> None:
        self.runs = runs
        self._runs: list[tuple[Array, Array]] = []  # (t (T,), v (K, T)), newest first

    def __len__(self) -> int:
        return len(self._runs)

    def add(self, result: OptimizationResult) -> None:
        """Keep the run's best-so-far plan after every iteration, its final best first."""
        best = np.stack([it.best_position for it in reversed(result.history)])
        _, first = np.unique(best, axis=0, return_index=True)
        v, _ = result.problem.profile.speed(best[np.sort(first)])
        self._runs.insert(0, (result.problem.t, np.maximum(v, 0.0)))
        del self._runs[self.runs :]

    def advance(self, seconds: float) -> None:
        """The clock moves on by ``seconds`` (a closed loop's next tick): the
        problems to come start that much later, so every kept plan is shifted
        back by as much (its speed at its time t is the next problem's at
        t - seconds; beyond its end the last speed is held)."""
        self._runs = [(t - seconds, v) for t, v in self._runs]

    def positions(self, problem: PlanningProblem) -> Array:
        """The newest run's plans, then the older runs' final bests, as
        ``problem``'s free control points (S, D)."""
        if not self._runs:
            return np.zeros((0, problem.profile.size))
        (t, newest), older = self._runs[0], self._runs[1:]
        v = [_resampled(t, newest, problem.t)] + [_resampled(t, v[:1], problem.t) for t, v in older]
        return fitted(problem, np.concatenate(v))


def _resampled(t: Array, v: Array, grid: Array) -> Array:
    """Speeds v (K, T) at times t on another grid (the last speed held beyond t)."""
    if t.shape == grid.shape and np.allclose(t, grid):
        return v
    return np.stack([np.interp(grid, t, row) for row in v])


def reoptimize(
    scenario: Scenario,
    archive: Archive,
    *,
    particles: int = 40,
    iterations: int = WARM_ITERATIONS,
    seed: int = 0,
    callback: Callable[[Iteration], None] | None = None,
    problem: PlanningProblem | None = None,
    **params: Any,
) -> OptimizationResult:
    """A warm run (see the module's docstring) of ``scenario`` under the
    parameter overrides ``params``, from the archive's plans; its result joins
    the archive. With an empty archive it is a cold run's seeds with a warm
    run's budget. ``problem``: as for :func:`~.optimize.optimize`."""
    sc = scenario.with_params(**params) if params else scenario
    problem = problem if problem is not None else PlanningProblem(sc)
    result = optimize(
        sc,
        particles=particles,
        iterations=iterations,
        seed=seed,
        inertia=WARM_INERTIA,
        callback=callback,
        warm=archive.positions(problem),
        problem=problem,
    )
    archive.add(result)
    return result

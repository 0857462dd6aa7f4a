"""A vectorized, seeded, inspectable particle swarm optimizer with box constraints."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..limits import PATIENCE
from ..safety.zone import Array


@dataclass(frozen=True)
class PSOSettings:
    """Inertia decreases linearly from ``inertia[0]`` to ``inertia[1]``; cognitive
    and social coefficients; particle velocities are clamped to
    ``velocity_clamp`` x the box width. Stops after ``iterations``, or after
    ``patience`` iterations without a relative improvement of ``tol``."""

    particles: int = 40
    iterations: int = 60
    inertia: tuple[float, float] = (0.9, 0.4)
    cognitive: float = 1.5
    social: float = 1.5
    velocity_clamp: float = 0.25
    patience: int = PATIENCE
    tol: float = 1e-6
    seed: int = 0

    def __post_init__(self) -> None:
        for name, least in (("particles", 2), ("iterations", 1), ("patience", 1), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
                raise ValueError(f"PSOSettings.{name} must be an integer >= {least}, got {value!r}")
        if not isinstance(self.inertia, tuple | list) or len(self.inertia) != 2:
            raise ValueError(f"PSOSettings.inertia must be (start, end), got {self.inertia!r}")
        numbers = {"inertia[0]": self.inertia[0], "inertia[1]": self.inertia[1]}
        numbers |= {"cognitive": self.cognitive, "social": self.social, "tol": self.tol}
        for name, value in numbers.items():
            number = isinstance(value, int | float | np.number) and not isinstance(value, bool)
            if not (number and math.isfinite(value) and value >= 0):
                raise ValueError(f"PSOSettings.{name} must be a finite number >= 0, got {value!r}")
        if not 0 < self.velocity_clamp <= 1:
            raise ValueError(
                f"PSOSettings.velocity_clamp must be in (0, 1], got {self.velocity_clamp!r}"
            )


@dataclass
class Iteration:
    """What the swarm looked like after one iteration."""

    index: int
    best_value: float
    best_position: Array  # (D,)
    positions: Array  # (P, D)
    values: Array  # (P,)
    evaluations: int


@dataclass
class PSOResult:
    best_position: Array
    best_value: float
    evaluations: int
    iterations: int
    history: list[Iteration] = field(default_factory=list)
    cancelled: bool = False
    stop_reason: str = "budget"  # one of STOP_REASONS


STOP_REASONS = ("budget", "patience", "cancelled")


class Cancelled(Exception):
    """Raised by a progress callback to stop the swarm (the best so far is kept)."""


def pso(
    fn: Callable[[Array], Array],
    lower: Array,
    upper: Array,
    settings: PSOSettings,
    seeds: Array | None = None,
    callback: Callable[[Iteration], None] | None = None,
    seed_values: Array | None = None,
) -> PSOResult:
    """Minimise ``fn`` (a batch function (P, D) -> (P,)) over the box [lower, upper].

    ``seeds`` (S, D) replace the first S random particles; ``seed_values`` (S,),
    if given, are their values of ``fn`` (already computed: not evaluated
    again, but counted as evaluations). Positions that leave
    the box are clipped to it and their velocity component is zeroed.
    ``callback`` gets every :class:`Iteration`; raising :class:`Cancelled` in it
    stops the run early. ``PSOResult.stop_reason`` says why it stopped: the
    iteration budget, the patience, or a cancel.
    """
    rng = np.random.default_rng(settings.seed)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    width = upper - lower
    n = settings.particles
    x = lower + rng.random((n, lower.size)) * width
    if seeds is not None and len(seeds):
        k = min(len(seeds), n)
        x[:k] = np.clip(seeds[:k], lower, upper)
    vmax = settings.velocity_clamp * width
    vel = (rng.random(x.shape) * 2 - 1) * vmax * 0.5
    known = 0 if seeds is None or seed_values is None else min(len(seeds), n, len(seed_values))
    f = np.empty(n)
    f[:known] = np.asarray(seed_values, float)[:known] if known else 0.0
    if known < n:
        f[known:] = np.asarray(fn(x[known:]), float)
    evaluations = n
    pbest, pbest_f = x.copy(), f.copy()
    g = int(np.argmin(f))
    gbest, gbest_f = x[g].copy(), float(f[g])
    history = [Iteration(0, gbest_f, gbest.copy(), x.copy(), f.copy(), evaluations)]
    stall, reason = 0, "budget"
    try:
        if callback:
            callback(history[-1])
        for it in range(1, settings.iterations + 1):
            w0, w1 = settings.inertia
            w = w0 + (w1 - w0) * (it - 1) / max(1, settings.iterations - 1)
            r1, r2 = rng.random(x.shape), rng.random(x.shape)
            vel = (
                w * vel + settings.cognitive * r1 * (pbest - x) + settings.social * r2 * (gbest - x)
            )
            vel = np.clip(vel, -vmax, vmax)
            x = x + vel
            out = (x < lower) | (x > upper)
            x = np.clip(x, lower, upper)
            vel[out] = 0.0
            f = np.asarray(fn(x), float)
            evaluations += n
            better = f < pbest_f
            pbest[better], pbest_f[better] = x[better], f[better]
            g = int(np.argmin(pbest_f))
            improved = pbest_f[g] < gbest_f - settings.tol * max(1.0, abs(gbest_f))
            if pbest_f[g] < gbest_f:
                gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
            stall = 0 if improved else stall + 1
            history.append(Iteration(it, gbest_f, gbest.copy(), x.copy(), f.copy(), evaluations))
            if callback:
                callback(history[-1])
            if stall >= settings.patience:
                reason = "patience"
                break
    except Cancelled:
        reason = "cancelled"
    return PSOResult(
        gbest, gbest_f, evaluations, history[-1].index, history, reason == "cancelled", reason
    )

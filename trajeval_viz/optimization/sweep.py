"""Decision vs parameter: warm re-optimizations over a range of one parameter,
and the values where the decision flips.

The runs are chained in the order of the values, each warm-started from the
archive the previous ones filled (:mod:`.warm`), so a sweep of 12 values
costs about 12 warm runs, not 12 cold ones.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..decision import Decision, decision
from ..safety.zone import Array
from ..scenario.model import Scenario
from .optimize import OptimizationResult
from .pso import Cancelled, Iteration
from .warm import Archive, reoptimize

SWEEP_POINTS = 12
# iterations of each warm run of a sweep: the chained runs start near each
# other's plans, and the strip needs the decision, not the last 1% of Q
SWEEP_ITERATIONS = 15
# the range swept for a parameter: (low, high, log spaced); others span
# a tenth to ten times their current value, log spaced
SWEEP_RANGES: dict[str, tuple[float, float, bool]] = {
    "w1": (0.1, 100.0, True),
    "w2": (0.1, 100.0, True),
    "ttc_th": (0.5, 3.0, False),
    "d_safe": (0.0, 2.0, False),
    "tau_long": (0.3, 3.0, True),
    "tau_lat": (0.3, 3.0, True),
}


def sweep_values(name: str, current: float, points: int = SWEEP_POINTS) -> Array:
    """The values (points,) a sweep of ``name`` visits: its ``SWEEP_RANGES`` range
    widened to take in ``current``, the value in use (so the strip shows it). A log
    range and ``current`` <= 0: 0, then ``points - 1`` log-spaced values."""
    if name in SWEEP_RANGES:
        low, high, log = SWEEP_RANGES[name]
    else:
        if not current > 0:
            raise ValueError(f"cannot sweep {name} around {current!r}: give it a positive value")
        low, high, log = current / 10, current * 10, True
    if log and not current > 0:
        return np.r_[0.0, np.geomspace(low, high, points - 1)]
    low, high = min(low, current), max(high, current)
    return np.geomspace(low, high, points) if log else np.linspace(low, high, points)


@dataclass(frozen=True)
class Sweep:
    """One warm run per value of ``name``: the decision and its figures, each (n,)."""

    name: str
    values: Array
    results: tuple[OptimizationResult, ...]
    decisions: tuple[Decision, ...]

    @property
    def t_global(self) -> Array:
        return np.array([r.after.t_global for r in self.results])

    @property
    def max_int(self) -> Array:
        """The optimized track's max Int (m² or -m), NaN without opponents."""
        w = [r.after.worst for r in self.results]
        return np.array([p.max_int if p is not None else np.nan for p in w])

    @property
    def stop_s(self) -> Array:
        return np.array([d.stop_s for d in self.decisions])

    @property
    def flips(self) -> list[int]:
        """Indices i where the decision at values[i] differs from values[i - 1]'s."""
        keys = [d.key for d in self.decisions]
        return [i for i in range(1, len(keys)) if keys[i] != keys[i - 1]]

    def flip_text(self) -> str:
        """'flips between w1 4.33 and 8.11 (yields → goes first)', one clause a flip
        (the words: no crossing, goes first, yields, follows, leads)."""
        if not self.flips:
            low, high = self.values[0], self.values[-1]
            return f"the decision does not change over {self.name} in [{low:.3g}, {high:.3g}]"
        parts = [
            f"between {self.name} {self.values[i - 1]:.3g} and {self.values[i]:.3g} "
            f"({_short(self.decisions[i - 1])} → {_short(self.decisions[i])})"
            for i in self.flips
        ]
        return "flips " + "; ".join(parts)


_SHORT = {None: "no crossing", "goes before": "goes first"}  # else the relation's own word


def _short(d: Decision) -> str:
    return _SHORT.get(d.relation, d.relation)


def sweep(
    scenario: Scenario,
    name: str,
    values: Sequence[float],
    archive: Archive | None = None,
    *,
    particles: int = 40,
    iterations: int = SWEEP_ITERATIONS,
    cancelled: Callable[[], bool] | None = None,
    **params: Any,
) -> Sweep | None:
    """Warm runs of ``scenario`` at ``name = value`` for every value (with the
    other overrides ``params``), chained through ``archive`` (a copy is not
    made: the sweep's plans warm later runs too). Returns None as soon as
    ``cancelled()`` turns true (it is asked after every swarm iteration)."""
    archive = archive if archive is not None else Archive()

    def check(_iteration: Iteration) -> None:
        if cancelled is not None and cancelled():
            raise Cancelled

    results = []
    for value in values:
        if cancelled is not None and cancelled():
            return None
        at = params | {name: value}
        result = reoptimize(
            scenario, archive, particles=particles, iterations=iterations, callback=check, **at
        )
        if result.stop_reason == "cancelled":
            return None
        results.append(result)
    return Sweep(
        name,
        np.asarray(values, float),
        tuple(results),
        tuple(decision(r.after, arrives=r.reached_goal) for r in results),
    )

"""Optimization: the penalized objective Q minimized by a particle swarm over the
ego's speed profile along its path."""

from .optimize import OptimizationResult, optimize, summary
from .problem import Breakdown, PlanningProblem
from .pso import Cancelled, Iteration, PSOSettings, pso

__all__ = [
    "Breakdown",
    "Cancelled",
    "Iteration",
    "OptimizationResult",
    "PSOSettings",
    "PlanningProblem",
    "optimize",
    "pso",
    "summary",
]

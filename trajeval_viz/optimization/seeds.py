"""The swarm's starting particles: physically meaningful speed profiles, and for
a warm start (:mod:`.warm`) earlier plans ranked under the new parameters."""

from __future__ import annotations

import numpy as np

from ..safety.zone import Array
from .problem import PlanningProblem

WARM_RANDOM = 8  # particles that start at random in a warm run
STRETCH = (-2.0, -1.0, -0.5, 0.5, 1.0, 2.0)  # s added to (or cut from) the slowest moment


def _ramp(t: Array, start: float, duration: float, a: float, b: float) -> Array:
    """Smooth (raised-cosine) change from a to b over [start, start + duration]."""
    u = np.clip((t - start) / duration, 0.0, 1.0)
    return a + (b - a) * 0.5 * (1 - np.cos(np.pi * u))


def fitted(problem: PlanningProblem, v: Array) -> Array:
    """Free control points (S, D) whose spline best matches speeds v (S, T) (m/s)."""
    v = np.clip(v, 0.0, problem.params.v_max)
    return np.clip(problem.profile.fit(v), problem.lower, problem.upper)


def seed_profiles(problem: PlanningProblem) -> Array:
    """Physically meaningful starting particles, as speed profiles fitted to the spline:
    keep the speed; go first (speed up); brake to a stop (or a crawl) at several
    times, wait, and go again."""
    t, p = problem.t, problem.params
    v0 = problem.profile.v0
    cruise = min(max(v0, 1.0), p.v_max)
    profiles = [np.full(t.size, v0), _ramp(t, 0.0, 4.0, v0, p.v_max)]
    for brake_at in (0.0, 1.5, 3.0, 4.5):
        for wait in (0.0, 2.0, 4.0, 6.0):
            for floor in (0.0, 0.3):
                down = _ramp(t, brake_at, 4.0, v0, floor)
                go = brake_at + 4.0 + wait
                profiles.append(np.where(t < go, down, _ramp(t, go, 4.0, floor, cruise)))
    return fitted(problem, np.array(profiles))


def speed_changes(problem: PlanningProblem) -> Array:
    """Comfortable speed changes (21, D): from v0 to v0 + dv, starting at 0, 3
    or 6 s, over the shortest raised-cosine ramp whose jerk stays within 80% of
    tau_long. They give the swarm a "go first" (or "ease off") plan within
    comfort, which the abrupt ramp of :func:`seed_profiles` is not."""
    t, p = problem.t, problem.params
    v0 = problem.profile.v0
    out = []
    for dv in (-2.0, -1.0, 0.5, 1.0, 2.0, 3.0, 4.0):
        target = float(np.clip(v0 + dv, 0.3, p.v_max))
        # a raised cosine over T has peak jerk |dv| pi^2 / (2 T^2)
        duration = max(np.sqrt(abs(target - v0) * np.pi**2 / (1.6 * max(p.tau_long, 0.1))), 1.0)
        out += [_ramp(t, start, duration, v0, target) for start in (0.0, 3.0, 6.0)]
    return fitted(problem, np.array(out))


def stretched(problem: PlanningProblem, best: Array) -> Array:
    """The plan ``best`` (D,) with ``STRETCH`` seconds added at (or cut from)
    its slowest moment: the longer or shorter wait a changed TTC or weight
    asks for, as free control points (len(STRETCH), D)."""
    v = np.maximum(problem.profile.speed(best)[0], 0.0)
    t = problem.t
    slowest = t[int(np.argmin(v))]
    out = [np.interp(np.where(t < slowest, t, np.maximum(t - d, slowest)), t, v) for d in STRETCH]
    return fitted(problem, np.array(out))


def start_positions(
    problem: PlanningProblem, warm: Array | None, particles: int
) -> tuple[Array, Array | None]:
    """The swarm's seeds (S, D) and their Q (S,) if it was computed. Cold
    (``warm`` None): :func:`seed_profiles`, Q not computed. Warm (``warm``
    (W, D), the previous best first): the best ``particles - WARM_RANDOM`` of
    the warm plans, the previous best stretched, the seed profiles and the
    speed changes, ranked by Q in one batch."""
    seeds = seed_profiles(problem)
    if warm is None:
        return seeds, None
    warm = np.asarray(warm, float).reshape(-1, problem.profile.size)
    pool = [warm, seeds, speed_changes(problem)]
    if len(warm):
        pool.append(stretched(problem, warm[0]))
    pool = np.concatenate(pool)
    q = problem.evaluate(pool).q
    best = np.argsort(q, kind="stable")[: max(particles - WARM_RANDOM, 1)]
    return pool[best], q[best]

"""The fast swarm evaluation (issue 16) equals a straightforward reference.

``PlanningProblem.evaluate`` prunes pairs, evaluates them in stages, reads the
path pose from a piece table and the jerks from precomputed stencils. The
reference below does none of that: scipy's spline for the pose, ``jerks()``
for the comfort terms and ``interaction()`` of *every* (particle, step,
opponent) pair before the goal for C_safe. Every field of the Breakdown must
agree to 1e-9, on the bundled scenario, a crowded variant and Argoverse 2, for
seeded, random and optimized swarms.
"""

from dataclasses import replace

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import AV2_SCENARIO, needs_av2

import trajeval_viz as tv
from trajeval_viz.comfort import STOP_SPEED, comfort_constraints, jerks
from trajeval_viz.efficiency import travel_time
from trajeval_viz.objective import objective, psi
from trajeval_viz.optimization import PlanningProblem, PSOSettings, pso
from trajeval_viz.optimization.problem import COMFORT_MARGIN
from trajeval_viz.optimization.profile import progress
from trajeval_viz.optimization.seeds import seed_profiles
from trajeval_viz.path import ReferencePath
from trajeval_viz.safety.interaction import interaction
from trajeval_viz.safety.shaping import beta
from trajeval_viz.safety.zone import Ellipse, safety_zone

FIELDS = ("q", "t_global", "c_safe", "max_int", "c_longi", "c_lat", "c_acc", "v_min")


def reference(prob: PlanningProblem, free: np.ndarray) -> dict[str, np.ndarray]:
    """The Breakdown fields by the plain formulas, particle by particle, every pair."""
    p = prob.params
    v, a = prob.profile.speed(np.atleast_2d(free))
    v = np.maximum(v, 0.0)
    s = progress(prob.t, v)
    t_global = travel_time(prob.t, s, prob.goal, p.v_max)
    out = {k: [] for k in FIELDS}
    for i in range(len(v)):
        # the steps the problem needs: up to 2 past the last step before the goal,
        # and at least the first moving one (jerk stencils, held course)
        before = np.flatnonzero(s[i] < prob.goal)
        last = before[-1] if before.size else 0
        moving = np.flatnonzero(v[i] >= STOP_SPEED)
        n = min(prob.t.size, max(last + 3, (moving[0] if moving.size else 0) + 1, 3))
        # the whole swarm is cut at its longest need: the comfort terms only see
        # steps before the goal (and one after), so any longer cut gives the same
        spline = prob.path._spline
        arc = np.clip(prob.s0 + np.minimum(s[i, :n], prob.goal), 0.0, prob.path.length)
        pos, der = spline(arc), spline(arc, 1)
        x, y, heading = pos[:, 0], pos[:, 1], np.arctan2(der[:, 1], der[:, 0])
        goal_mask = s[i, :n] < prob.goal
        mask = np.r_[goal_mask[:1], goal_mask[:-1]]
        j_long, j_lat = jerks(prob.t[:n], v[i, :n], heading)
        c_longi, c_lat = comfort_constraints(
            np.where(mask, j_long, 0.0),
            np.where(mask, j_lat, 0.0),
            max(p.tau_long - COMFORT_MARGIN, 0.0),
            max(p.tau_lat - COMFORT_MARGIN, 0.0),
        )
        acc = np.maximum(a[i, :n] - p.a_max, p.a_min - a[i, :n])[mask]
        c_acc = float(acc.max()) if acc.size else -1.0
        ego = safety_zone(x, y, heading, v[i, :n], prob.length, prob.width, p.ttc_th, p.d_safe)
        steps = prob._opp_step
        pick = np.flatnonzero((steps < n) & goal_mask[np.minimum(steps, n - 1)])
        if pick.size:
            fields = (
                np.asarray(getattr(prob._opp, f))[pick] for f in ("cx", "cy", "rx", "ry", "theta")
            )
            opp = Ellipse(*fields)  # a fresh batch, nothing cached
            value = interaction(ego[steps[pick]], opp, p.samples, p.method).value
            max_int = float(np.max(value))
            c_safe = float(beta(max_int, p.beta.M, p.beta.p, p.beta.alpha))
        else:
            max_int, c_safe = -np.inf, 0.0
        terms = objective(t_global[i], c_safe, c_longi, c_lat, p.w1, p.w2, p.psi.M, p.psi.p)
        for key, value in (
            ("q", terms.q + psi(c_acc, p.psi.M, p.psi.p)),
            ("t_global", t_global[i]),
            ("c_safe", c_safe),
            ("max_int", max_int),
            ("c_longi", c_longi),
            ("c_lat", c_lat),
            ("c_acc", c_acc),
            ("v_min", np.min(v[i, :n][mask], initial=np.inf)),
        ):
            out[key].append(float(value))
    return {k: np.array(v) for k, v in out.items()}


def swarms(prob: PlanningProblem, seed: int) -> list[np.ndarray]:
    """Seeded profiles, random ones, and swarms of a short optimization."""
    rng = np.random.default_rng(seed)
    seeds = seed_profiles(prob)
    random = rng.uniform(prob.lower, prob.upper, (24, prob.profile.size))
    run = pso(
        lambda x: prob.evaluate(x).q,
        prob.lower,
        prob.upper,
        PSOSettings(particles=20, iterations=12, seed=seed),
        seeds=seeds,
    )
    return [seeds, random] + [it.positions for it in run.history[4::4]]


def assert_matches(prob: PlanningProblem, x: np.ndarray) -> None:
    got, want = prob.evaluate(x), reference(prob, x)
    for key in FIELDS:
        np.testing.assert_allclose(getattr(got, key), want[key], rtol=1e-9, atol=1e-9, err_msg=key)


def crowded(sc: tv.Scenario) -> tv.Scenario:
    """The bundled scenario with five more opponents: copies of the opponent moved
    beside, behind and across its lane (some a few metres off, so that many pairs
    compete for the maximum, some a time step later)."""
    opp = sc.agent("opponent")
    shifts = [(4, 0, 0.0), (-4, 0, 0.1), (0, 6, 0.2), (8, -3, -0.1), (-6, 5, 0.3)]
    more = [
        replace(opp, id=f"copy{i}", x=opp.x + dx, y=opp.y + dy, t=opp.t + dt)
        for i, (dx, dy, dt) in enumerate(shifts)
    ]
    return replace(sc, agents=sc.agents + tuple(more))


@pytest.fixture(scope="module")
def bundled():
    return tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)


@pytest.mark.parametrize("method", ["paper", "paper-literal", "exact"])
def test_fast_evaluate_equals_the_reference_on_the_bundled_scenario(bundled, method):
    prob = PlanningProblem(bundled.with_params(method=method))
    for x in swarms(prob, 1)[:: 1 if method == "paper" else 3]:
        assert_matches(prob, x)


def test_fast_evaluate_equals_the_reference_with_many_opponents(bundled):
    prob = PlanningProblem(crowded(bundled))
    for x in swarms(prob, 2):
        assert_matches(prob, x)


@needs_av2
def test_fast_evaluate_equals_the_reference_on_argoverse_2():
    prob = PlanningProblem(tv.load_scenario(AV2_SCENARIO))
    for x in swarms(prob, 3)[::2]:
        assert_matches(prob, x)


def test_the_path_table_is_scipy_spline_to_the_last_bit():
    rng = np.random.default_rng(4)
    for points in (np.cumsum(rng.normal(size=(40, 2)), axis=0), [[0, 0], [3, 1]]):
        path = ReferencePath(points)
        s = np.concatenate((rng.uniform(0, path.length, 5000), path._breaks))
        p, d = path._evaluate(s)
        assert np.array_equal(p.T, path._spline(s)) and np.array_equal(d.T, path._spline(s, 1))


def test_the_fit_in_chunks_equals_one_least_squares_call(bundled):
    """SpeedProfile.fit solves at most 16 profiles per lstsq call (more run on
    threads that stall on a busy machine); every column equals one call's."""
    prof = PlanningProblem(bundled).profile
    p, q = prof._pinning
    design = prof.basis @ p
    rng = np.random.default_rng(6)
    for n in (1, 3, 16, 17, 19, 34, 35, 50, 64):
        v = rng.uniform(0, 10, (n, prof.t.size))
        one = np.linalg.lstsq(design, (v - prof.basis @ q).T, rcond=None)[0].T
        assert np.array_equal(prof.fit(v), one), n


def test_the_sparse_unwrap_is_numpys():
    from trajeval_viz.comfort import _unwrap

    rng = np.random.default_rng(7)
    for trial in range(200):
        p = np.cumsum(rng.normal(size=(rng.integers(1, 6), rng.integers(2, 40))), axis=1)
        p = np.angle(np.exp(3j * p)) if trial % 2 else p
        if trial % 5 == 0:
            p[0, 1:] = p[0, 0] + np.pi * np.sign(rng.normal(size=p.shape[1] - 1))
        assert np.array_equal(_unwrap(p), np.unwrap(p, axis=-1)), trial

"""Warm re-optimization (optimization/warm.py, seeds.py), the decision an ego
track takes (decision.py) and the decision-vs-parameter sweep (sweep.py)."""

import numpy as np
import pytest
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.decision import STOP_SPEED, WAIT_SPEED, decision
from trajeval_viz.optimization import PlanningProblem
from trajeval_viz.optimization.seeds import WARM_RANDOM, seed_profiles, start_positions
from trajeval_viz.optimization.sweep import Sweep, sweep, sweep_values
from trajeval_viz.optimization.warm import Archive, reoptimize
from trajeval_viz.scenario.model import Agent


@pytest.fixture(scope="module")
def bundled():
    return tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)


@pytest.fixture(scope="module")
def cold(bundled):
    return tv.optimize(bundled, seed=0)


def test_cold_start_is_the_seed_profiles(bundled):
    prob = PlanningProblem(bundled)
    seeds, values = start_positions(prob, None, 40)
    assert np.array_equal(seeds, seed_profiles(prob)) and values is None


def test_warm_start_ranks_the_pool_and_keeps_random_particles(bundled, cold):
    prob = PlanningProblem(bundled.with_params(w1=5.0))
    archive = Archive()
    archive.add(cold)
    start, values = start_positions(prob, archive.positions(prob), 40)
    assert start.shape == (40 - WARM_RANDOM, prob.profile.size)
    q = prob.evaluate(start).q
    np.testing.assert_allclose(values, q, rtol=1e-12)  # their Q, given to the swarm
    assert np.all(np.diff(q) >= 0)  # best first
    # nothing in the pool beats the worst kept one... except what was cut
    pool_best = prob.evaluate(archive.positions(prob)).q.min()
    assert q[0] <= pool_best


def test_archive_keeps_the_final_best_first_and_refits_other_grids(bundled, cold):
    archive = Archive()
    archive.add(cold)
    prob = PlanningProblem(bundled)
    x = archive.positions(prob)
    assert 1 <= len(x) <= len(cold.history)
    assert np.allclose(x[0], cold.pso.best_position, atol=1e-9)
    # another horizon: another decision dimension, the same speeds where both exist
    other = PlanningProblem(bundled.with_params(horizon=20.0))
    y = archive.positions(other)
    assert y.shape[1] == other.profile.size != prob.profile.size
    v_old = prob.profile.speed(x[:1])[0][0]
    v_new = other.profile.speed(y[:1])[0][0]
    n = 150  # the first 15 s, away from the cut horizon
    assert np.max(np.abs(v_new[:n] - v_old[:n])) < 0.3


def test_archive_keeps_the_newest_runs_path_and_older_final_bests(bundled, cold):
    prob = PlanningProblem(bundled)
    archive = Archive(runs=3)
    warm = []
    for w1 in (2.0, 3.0, 4.0, 5.0):
        warm.append(reoptimize(bundled, archive, w1=w1))
    assert len(archive) == 3  # the oldest run dropped
    x = archive.positions(prob)
    newest = warm[-1]
    distinct = np.unique(np.stack([it.best_position for it in newest.history]), axis=0)
    assert len(x) == len(distinct) + 2
    assert np.allclose(x[0], newest.pso.best_position, atol=1e-9)
    assert np.allclose(x[-2], warm[-2].pso.best_position, atol=1e-9)
    assert np.allclose(x[-1], warm[-3].pso.best_position, atol=1e-9)


def test_warm_run_is_never_worse_than_the_previous_plan_rescored(bundled, cold):
    for change in ({"w1": 5.0}, {"ttc_th": 2.5}, {"w1": 0.3, "ttc_th": 1.0}):
        archive = Archive()
        archive.add(cold)
        warm = reoptimize(bundled, archive, **change)
        rescored = PlanningProblem(bundled.with_params(**change)).evaluate(cold.pso.best_position)
        assert warm.pso.best_value <= rescored.q[0] + 1e-12
        assert warm.iterations == 30 and warm.evaluations <= 40 * 31
        assert len(archive) == 2  # it joined the archive


def test_warm_run_finds_the_go_first_decision_a_big_weight_on_time_asks_for(bundled, cold):
    """At w1 = 100 and TTC 1 s going first is cheapest; the comfortable
    speed-change seeds let a warm run from the default run find it."""
    archive = Archive()
    archive.add(cold)
    assert decision(cold.after).first == "opponent"
    warm = reoptimize(bundled, archive, w1=100.0, ttc_th=1.0)
    assert decision(warm.after).first == "ego"
    assert warm.after.t_global < cold.after.t_global - 3


def _straight(agent_id, t, x, y, heading):
    x, y = np.asarray(x, float), np.asarray(y, float)
    speed = np.hypot(np.gradient(x, t), np.gradient(y, t))
    return Agent(agent_id, "car", 4.0, 2.0, t, x, y, np.full(t.size, heading), speed)


def _crossing(ego_delay: float, other_y: float = -20.0):
    """The ego drives east through (0, 0); the other north through it, reaching
    it at t = 4 s. The ego waits (stands) ego_delay seconds at x = -10 first."""
    t = np.round(np.arange(0, 12.0001, 0.1), 10)
    ego_x = np.where(t < 2, -20 + 5 * t, -10.0)
    ego_x = np.where(t >= 2 + ego_delay, -10 + 5 * (t - 2 - ego_delay), ego_x)
    ego = _straight("ego", t, ego_x, 0 * t, 0.0)
    other = _straight("o", t, 0 * t, other_y + 5 * t, np.pi / 2)
    return tv.Scenario("x", "ego", (ego, other), tv.Params(method="exact"), source="hand")


def test_decision_says_who_passes_the_crossing_first_and_how_long_the_ego_waits():
    early = decision(tv.evaluate(_crossing(0.0)))  # ego at (0, 0) at t = 4 s; the other too
    late = decision(tv.evaluate(_crossing(3.0)))  # ego at t = 7 s
    assert late.first == "o" and late.other == "o"
    assert late.t_ego == pytest.approx(7.0) and late.t_other == pytest.approx(4.0)
    assert late.stop_s == pytest.approx(3.0, abs=0.25) and late.wait_s >= late.stop_s
    assert "Yields to o" in late.sentence()
    assert f"(standing {late.stop_s:.1f} s)" in late.sentence()
    assert f"below 1 m/s for {late.wait_s:.1f} s" in late.sentence()
    assert early.stop_s == 0 and early.wait_s == 0 and "never below 1 m/s" in early.sentence()
    # both at the crossing at t = 4 s: their zones overlap, and the sentence says so
    assert early.overlaps and f"the zones overlap by {early.max_int:.3g} m²" in early.sentence()
    assert ("overlap" in late.sentence()) == late.overlaps
    # the other 10 m later to the crossing: the ego is first
    first = decision(tv.evaluate(_crossing(0.0, other_y=-30.0)))
    assert first.first == "ego" and first.sentence().startswith("Goes before o")
    assert WAIT_SPEED > STOP_SPEED


def test_decision_without_a_crossing_path():
    t = np.round(np.arange(0, 5.0001, 0.1), 10)
    ego = _straight("ego", t, 5 * t, 0 * t, 0.0)
    far = _straight("o", t, 5 * t, 0 * t + 30, 0.0)
    d = decision(tv.evaluate(tv.Scenario("p", "ego", (ego, far), source="hand")))
    assert d.first is None and d.other == "o" and "No crossing path with o" in d.sentence()


def test_sweep_values_and_ranges():
    w = sweep_values("w1", 1.0)
    assert len(w) == 12 and w[0] == pytest.approx(0.1) and w[-1] == pytest.approx(100)
    assert np.allclose(np.diff(np.log(w)), np.log(1000) / 11)
    ttc = sweep_values("ttc_th", 1.5, points=6)
    assert np.allclose(ttc, np.linspace(0.5, 3.0, 6))
    assert np.allclose(sweep_values("tau_long", 0.9, 3), [0.3, 0.3 * 10**0.5, 3.0])
    assert np.allclose(sweep_values("v_max", 8.0, 3), [0.8, 8.0, 80.0])  # around its value
    with pytest.raises(ValueError, match="positive"):
        sweep_values("v_max", 0.0)


def test_sweep_flips_where_the_order_changes(bundled, cold):
    archive = Archive()
    archive.add(cold)
    sw = sweep(bundled, "ttc_th", [0.5, 1.0, 2.0, 3.0], archive, w1=100.0)
    assert isinstance(sw, Sweep) and len(sw.results) == 4
    firsts = [d.first for d in sw.decisions]
    assert firsts[0] == "ego" and firsts[-1] == "opponent"
    expected = [i for i in range(1, 4) if firsts[i] != firsts[i - 1]]
    assert sw.flips == expected and sw.flips
    i = sw.flips[0]
    between = f"flips between ttc_th {sw.values[i - 1]:.3g} and {sw.values[i]:.3g}"
    assert sw.flip_text().startswith(between) and "(goes first → yields)" in sw.flip_text()
    assert sw.t_global.shape == sw.max_int.shape == sw.stop_s.shape == (4,)
    assert np.all(np.isfinite(sw.max_int))
    # each run is one value's: its params carry it
    assert [r.after.params.ttc_th for r in sw.results] == [0.5, 1.0, 2.0, 3.0]
    assert all(r.after.params.w1 == 100.0 for r in sw.results)


def test_sweep_stops_when_cancelled(bundled):
    calls = []

    def cancelled():  # asked before each run and after each iteration
        calls.append(1)
        return len(calls) > 5

    assert sweep(bundled, "w1", [1.0, 2.0, 3.0], cancelled=cancelled) is None
    assert len(calls) == 6  # the first run stopped at its 5th check


def test_a_prebuilt_problem_is_reused_and_checked(bundled, cold):
    problem = PlanningProblem(bundled.with_params(w1=5.0))
    archive = Archive()
    archive.add(cold)
    reused = reoptimize(bundled, archive, problem=problem, w1=5.0)
    assert reused.problem is problem
    fresh = Archive()
    fresh.add(cold)
    assert reoptimize(bundled, fresh, w1=5.0).pso.best_value == reused.pso.best_value
    with pytest.raises(ValueError, match="other parameters"):
        tv.optimize(bundled, iterations=1, problem=problem, w1=6.0)

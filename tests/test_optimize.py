"""The optimizer reproduces the paper's decision on the bundled intersection case."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import SHARED, WAYMO

import trajeval_viz as tv
from trajeval_viz.optimization import Cancelled, PlanningProblem, PSOSettings, pso
from trajeval_viz.optimization.profile import SpeedProfile
from trajeval_viz.optimization.seeds import seed_profiles

SCENARIO = trajeval_viz.data.DATA_DIR / "intersection_yield.json"


@pytest.fixture(scope="module")
def scenario():
    return tv.load_scenario(SCENARIO)


@pytest.fixture(scope="module")
def result(scenario):
    return tv.optimize(scenario, seed=0)


def test_ego_yields_and_stays_safe_and_comfortable(result):
    d = result.to_dict()
    assert d["before"]["max_int"] > 0  # constant speed: the zones overlap
    after = result.after
    assert d["after"]["max_int"] < 0  # over the whole horizon, against the opponent
    assert after.c_longi <= 0 and after.c_lat <= 0
    assert d["after"]["v_min"] <= 0.3  # slows to a crawl or stops ...
    # ... before the conflict zone, lets the opponent pass, then proceeds to the goal
    pair = after.pair("opponent")
    assert np.all(pair.int < 0)
    track = result.track
    slow = track.t[np.argmin(track.speed)]
    assert track.speed[-1] > 1.0 and slow < after.t_global
    end = np.array([track.x[-1], track.y[-1]])
    goal = result.scenario.path[-1]
    assert np.hypot(*(end - goal)) < 0.5
    assert d["after"]["t_global"] > d["before"]["t_global"]
    assert d["reached_goal"] and result.shortfall == 0.0 and result.goal_warning() is None
    assert set(d) == {
        "before",
        "after",
        "stop_duration",
        "reached_goal",
        "improved",
        "evaluations",
        "horizon",
        "horizon_clipped",
        "wall_time_s",
        "seed",
        "particles",
        "iterations",
        "iterations_run",
        "stop_reason",
    }
    assert d["iterations_run"] == d["iterations"] == 60 and d["stop_reason"] == "budget"
    assert result.stopped() == "ran all 60 iterations (the budget)"
    assert set(d["after"]) == {"max_int", "c_safe", "t_global", "c_longi", "c_lat", "q", "v_min"}


def test_same_seed_same_result(scenario, result):
    again = tv.optimize(scenario, seed=0)
    np.testing.assert_array_equal(again.pso.best_position, result.pso.best_position)
    assert again.after.q == result.after.q


def test_a_large_time_weight_changes_the_decision(scenario, result):
    """w1 = 100: the ego arrives earlier and accepts an overlap. How large an overlap
    A follows from optimality: under w1 = 100 the hurried track's Q, 100 T_h + e^(5A)
    + psi (M 1, p 5, psi >= 0), is at most that of the yielding track found with
    w1 = 1 (T_y, C_y, its comfort met), so e^(5A) <= 100 (T_y - T_h) + C_y."""
    hurried = tv.optimize(scenario, seed=0, w1=100.0)
    overlap = hurried.to_dict()["after"]["max_int"]
    t_h, t_y, c_y = hurried.after.t_global, result.after.t_global, result.after.c_safe
    assert result.after.c_longi <= 0 and result.after.c_lat <= 0
    assert t_h < t_y - 1.0  # earlier, by more than a second
    assert 0 < overlap <= np.log(100 * (t_y - t_h) + c_y) / 5  # an overlap, and bounded
    assert hurried.after.q <= 100 * t_y + c_y
    assert f"At worst its zone overlaps opponent's by {overlap:.2f} m²" in hurried.describe()
    assert "Jerks beyond the comfort limits" in hurried.describe()


def test_the_decision_is_described_in_plain_facts(result):
    text = result.describe()
    d = result.to_dict()
    # seed 0 crawls (v_min above the 0.1 m/s stop speed) rather than stands still
    assert d["stop_duration"] == 0
    assert text.startswith(f"The optimized ego slows to {d['after']['v_min']:.2f} m/s")
    dt = d["after"]["t_global"] - d["before"]["t_global"]
    assert f"reaches the goal after {d['after']['t_global']:.2f} s, {dt:.2f} s later" in text
    assert f"At worst its zone stays {-d['after']['max_int']:.2f} m from opponent's" in text
    assert (
        f"(the original's overlaps opponent's by {d['before']['max_int']:.2f} m²), by the "
        "paper method." in text
    )
    assert "Jerks within the comfort limits" in text


def test_history_and_callback_and_cancel(scenario):
    seen = []

    def cb(it):
        seen.append(it.best_value)
        if it.index == 5:
            raise Cancelled

    r = tv.optimize(scenario, seed=1, particles=10, iterations=50, callback=cb)
    assert r.pso.cancelled and len(seen) == 6
    assert r.stop_reason == "cancelled" and r.stopped() == "cancelled after 5 of 50 iterations"
    assert all(b <= a for a, b in zip(seen, seen[1:], strict=False))  # best-so-far never worsens
    assert r.history[-1].positions.shape == (10, r.problem.profile.size)
    tr = r.best_track(3)
    assert tr.t.size >= 3 and np.isfinite(tr.x).all()


def test_history_has_the_best_q_with_its_terms_per_iteration(result):
    b = result.best_terms
    best = np.array([it.best_value for it in result.history])
    np.testing.assert_allclose(b.q, best, rtol=1e-12)
    # Q from the criteria by the paper's equations, written out here: beta (M 1, p 5,
    # alpha 0.5) of max Int, psi(x) = (e^(M p x) - 1) / M for x >= 0 (else 0) of each
    # constraint, the acceleration box's C_acc included
    p = result.problem.params
    assert (p.beta.M, p.beta.p, p.beta.alpha, p.psi.M, p.psi.p) == (1.0, 5.0, 0.5, 1.0, 5.0)

    def beta(x):
        return np.where(x > 0, np.exp(5 * np.maximum(x, 0)), (1 - 10 * np.minimum(x, 0)) ** -0.5)

    def psi(x):
        return np.where(x >= 0, np.expm1(5 * np.maximum(x, 0)), 0.0)

    np.testing.assert_allclose(b.c_safe, beta(b.max_int), rtol=1e-12)
    q = p.w1 * b.t_global + p.w2 * beta(b.max_int) + psi(b.c_longi) + psi(b.c_lat)
    np.testing.assert_allclose(b.q, q + psi(b.c_acc), rtol=1e-12)
    # the trade the swarm makes on the bundled case: it ends later than its first best
    # guess, within the comfort limits, with the zones apart
    assert b.t_global[-1] != b.t_global[0] and b.c_longi[-1] <= 0 and b.max_int[-1] < 0


def test_speed_profile_is_pinned_and_boxed():
    prof = SpeedProfile.build(10.0, 0.1, 1.5, v0=4.0, a0=0.5)
    rng = np.random.default_rng(0)
    free = rng.uniform(0, 8, (5, prof.size))
    v, a = prof.speed(free)
    np.testing.assert_allclose(v[:, 0], 4.0)
    np.testing.assert_allclose(a[:, 0], 0.5)
    still = SpeedProfile.build(10.0, 0.1, 1.5, v0=4.0, a0=0.0)
    v, _ = still.speed(still.fit(np.full((1, still.t.size), 4.0)))
    np.testing.assert_allclose(v, 4.0, atol=1e-9)  # a B-spline reproduces a constant


def test_swarm_batch_equals_per_particle(scenario):
    prob = PlanningProblem(scenario)
    x = np.random.default_rng(3).uniform(0, 8, (6, prob.profile.size))
    batch = prob.evaluate(x).q
    single = np.array([prob.evaluate(xi[None]).q[0] for xi in x])
    np.testing.assert_allclose(batch, single, rtol=1e-12)


def lane(*extra):
    """Ego a (L 4) follows its own straight 20 m track at 5 m/s; d (L 6) drives 30 m
    ahead in its lane at 5 m/s; ``extra`` agents far away. With ttc_th 1.5 and
    d_safe 0.5, rx_a = 2 + 1.5 v, rx_d = 3 + 7.5 = 10.5, so the gap is
    30 + int(5 - v) dt - rx_a - 10.5: 10 m at t = 0, and never less while v <= 5.
    A car parks on the goal from 6 s on: it counts only for an ego not there yet."""
    from hand import T_HAND, agent

    x, zero = 5 * T_HAND, 0 * T_HAND
    later = np.round(np.arange(6.0, 8.0001, 0.1), 10)
    agents = [
        {**agent("a", T_HAND, x, zero), "length": 4.0},
        {**agent("d", T_HAND, x + 30, zero), "length": 6.0},
        agent("parked", later, 20 + 0 * later, 0 * later),  # on the goal, from 6 s on
    ] + [agent(f"far{i}", T_HAND, x + dx, zero + dy) for i, (dx, dy) in enumerate(extra)]
    data = {"name": "lane", "ego": "a", "agents": agents, "params": {"method": "exact"}}
    from trajeval_viz.scenario import scenario_from_dict

    return scenario_from_dict(data, "mem")


@pytest.mark.parametrize("far", [(), ((500, 300), (-400, 0), (0, 80))], ids=["one", "pruned"])
def test_swarm_terms_of_known_profiles_in_closed_form(far):
    """The swarm's terms for profiles whose Int, jerk and travel time are known:
    keeping 5 m/s (seed 0) stays 10 m from d (Int -10), has no jerk (C = 0 - tau +
    the 0.02 comfort margin the swarm aims inside), reaches the 20 m goal at 4 s of
    the 20 s horizon (the later steps cut), so Q = 4 + beta(-10) = 4 + 101^(-1/2).
    Any other profile that stays apart from d and arrives before the car parks on
    the goal: Int along the lane in closed form. Far agents, pruned, change nothing."""
    prob = PlanningProblem(lane(*far))
    assert prob.goal == pytest.approx(20.0, rel=1e-9) and prob.params.horizon == 20.0
    x = seed_profiles(prob)
    got = prob.evaluate(x)
    v, _ = prob.profile.speed(x)
    assert np.allclose(v[0], 5.0, atol=1e-9)  # seed 0 keeps the speed
    assert got.max_int[0] == pytest.approx(-10.0, abs=1e-9)
    assert got.c_longi[0] == pytest.approx(-0.88, abs=1e-9)
    assert got.c_lat[0] == pytest.approx(-0.88, abs=1e-9)
    assert got.v_min[0] == pytest.approx(5.0, abs=1e-9)
    assert got.t_global[0] == pytest.approx(4.0, abs=1e-9)
    assert got.q[0] == pytest.approx(4.0 + 101**-0.5, rel=1e-12)
    # any profile: two zones on one line, closest along it, gap(t) = (30 + 5 t) - x(t)
    # - (2 + 1.5 v(t)) - 10.5 while d exists (t <= 4 s) and the ego is short of the goal
    tr = prob.track(x)
    t = prob.t
    gap = 30 + 5 * t - tr.x - (2 + 1.5 * tr.v) - 10.5
    counted = (tr.s < prob.goal) & (t <= 4.0 + 1e-9)
    np.testing.assert_allclose(tr.y, 0.0, atol=1e-9)
    there = tr.s[:, np.searchsorted(t, 6.0 - 1e-9)] >= prob.goal  # before the car parks
    clear = np.all(np.where(counted, gap, np.inf) > 0, axis=1)
    apart = clear & there
    assert apart.sum() >= 12 and (~clear).sum() >= 1  # most seeds; the fastest overlaps
    expected = np.max(np.where(counted, -gap, -np.inf), axis=1)
    np.testing.assert_allclose(got.max_int[apart], expected[apart], atol=1e-9)
    assert np.all(got.max_int[~clear] > 0)


def test_a_pair_the_bound_calls_far_still_counts_when_it_holds_the_maximum():
    """One candidate keeping 5 m/s (rx = 9.5 m): s beside it at 8 m has a touching
    bounding circle but is 8 - 1.4 - 1.4 = 5.2 m away; d 22 m ahead in the lane has a
    circle 22 - 9.5 - 10.5 = 2 m away, which along the lane is also the true gap. The
    worst Int is d's -2, not s's -5.2."""
    from hand import T_HAND, agent

    from trajeval_viz.scenario import scenario_from_dict

    x, zero = 5 * T_HAND, 0 * T_HAND
    agents = [
        {**agent("a", T_HAND, x, zero), "length": 4.0},
        {**agent("d", T_HAND, x + 22, zero), "length": 6.0},
        {**agent("s", T_HAND, x, zero + 8), "length": 4.0},
    ]
    sc = scenario_from_dict(
        {"name": "p", "ego": "a", "agents": agents, "params": {"method": "exact"}}, "m"
    )
    prob = PlanningProblem(sc)
    keep = seed_profiles(prob)[:1]
    assert np.allclose(prob.profile.speed(keep)[0], 5.0, atol=1e-9)
    assert prob.evaluate(keep).max_int[0] == pytest.approx(-2.0, abs=1e-9)
    alone = PlanningProblem(replace(sc, agents=sc.agents[::2]))  # without d: s's -5.2
    assert alone.evaluate(keep).max_int[0] == pytest.approx(-5.2, abs=1e-9)


def crowded(scenario):
    """The bundled case with five more opponents: a copy of the opponent 10 s later
    in its lane, and four off it, some of them far away."""
    opp = scenario.agent("opponent")
    more = [
        replace(opp, id=f"copy{i}", x=opp.x + dx, y=opp.y + dy)
        for i, (dx, dy) in enumerate([(-80, 0), (0, 12), (0, 25), (60, -20), (-30, 60)])
    ]
    return replace(scenario, agents=scenario.agents + tuple(more))


@pytest.mark.parametrize("crowd", [False, True], ids=["bundled", "six-opponents"])
def test_the_pruned_swarm_max_int_is_that_of_evaluate(scenario, crowd):
    """The swarm prunes pairs and cuts the steps after the goal; evaluate() (its
    numbers pinned to closed forms in test_evaluate.py and above) does neither. Each
    candidate's track up to its goal, evaluated as the ego against every opponent,
    has the swarm's max Int."""
    from trajeval_viz.scenario.model import Agent

    prob = PlanningProblem(crowded(scenario) if crowd else scenario)
    rng = np.random.default_rng(5)
    x = np.concatenate((seed_profiles(prob), rng.uniform(0, 10, (30, prob.profile.size))))
    got = prob.evaluate(x).max_int
    tr, ego, sc = prob.track(x), prob.ego, prob.scenario
    checked = 0
    for i in range(len(x)):
        n = int(np.sum(tr.s[i] < prob.goal))  # the steps that count
        if n < 3:
            continue
        track = Agent(
            ego.id, ego.type, ego.length, ego.width, prob.t[:n] + ego.t[0],
            tr.x[i, :n], tr.y[i, :n], np.unwrap(tr.heading[i, :n]), tr.v[i, :n],
        )  # fmt: skip
        ev = tv.evaluate(sc.with_ego_track(track))
        maxima = [p.max_int for p in ev.pairs if p.max_int is not None]
        assert got[i] == pytest.approx(max(maxima), rel=1e-12, abs=1e-12), i
        checked += 1
    assert checked >= 30 and np.sum(got > 0) >= 5 and np.sum(got < 0) >= 5


def test_pso_on_a_known_minimum():
    def sphere(x):
        return np.sum((x - 0.3) ** 2, axis=1)

    r = pso(sphere, -np.ones(4), np.ones(4), PSOSettings(particles=20, iterations=200, seed=0))
    np.testing.assert_allclose(r.best_position, 0.3, atol=1e-3)


def test_cli_optimize_json_and_out(tmp_path):
    out = tmp_path / "opt.json"
    cmd = [
        sys.executable,
        "-m",
        "trajeval_viz",
        "optimize",
        "--particles",
        "12",
        "--iterations",
        "10",
        "--format",
        "json",
        "--out",
        str(out),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["particles"] == 12 and d["iterations"] == 10 and d["seed"] == 0
    assert tv.load_scenario(out).agent("ego").t.size > 3
    before = out.read_bytes()
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 2 and "--force" in again.stderr and out.read_bytes() == before


def test_a_horizon_too_short_for_the_goal_is_reported(scenario):
    """3 s at most 15 m/s cannot cover the 53 m path: the result says so, and how far
    short it ends, instead of passing the track's 3 s off as T_global."""
    r = tv.optimize(scenario, seed=0, particles=8, iterations=5, horizon=3.0)
    tr = r.problem.track(r.pso.best_position)
    assert not r.reached_goal and not r.to_dict()["reached_goal"]
    assert r.shortfall == pytest.approx(r.problem.goal - tr.s[-1]) and r.shortfall > 20
    assert "does not reach the goal within the 3 s horizon" in r.goal_warning()
    # the swarm's own T_global carries the documented penalty
    assert r.pso.best_value >= 3.0 + r.shortfall / r.problem.params.v_max


def test_cli_optimize_warns_when_the_goal_is_out_of_reach():
    cmd = [sys.executable, "-m", "trajeval_viz", "optimize", "--set", "horizon=3"]
    res = subprocess.run(
        cmd + ["--particles", "4", "--iterations", "2"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    assert "warning: the optimized track does not reach the goal" in res.stderr


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"seed": -1}, "PSOSettings.seed must be an integer >= 0, got -1"),
        ({"seed": 1.5}, "PSOSettings.seed must be an integer >= 0, got 1.5"),
        ({"particles": 2.5}, "PSOSettings.particles must be an integer >= 2, got 2.5"),
        ({"particles": "10"}, "PSOSettings.particles must be an integer >= 2, got '10'"),
        ({"iterations": 0}, "PSOSettings.iterations must be an integer >= 1, got 0"),
        ({"inertia": (0.9,)}, r"PSOSettings.inertia must be \(start, end\)"),
        ({"inertia": (0.9, float("nan"))}, r"PSOSettings.inertia\[1\] must be a finite number"),
        ({"cognitive": float("nan")}, "PSOSettings.cognitive must be a finite number >= 0"),
        ({"social": -1}, "PSOSettings.social must be a finite number >= 0, got -1"),
        ({"velocity_clamp": 0}, r"PSOSettings.velocity_clamp must be in \(0, 1\]"),
    ],
)
def test_bad_swarm_settings_are_clear_errors(scenario, settings, message):
    with pytest.raises(ValueError, match=message):
        PSOSettings(**settings)
    swarm = {k: v for k, v in settings.items() if k != "velocity_clamp"}
    if swarm:  # optimize() refuses them before any evaluation, with the same message
        with pytest.raises(ValueError, match=message):
            tv.optimize(scenario, **swarm)


@pytest.mark.parametrize("moved, said", [(0.0, "0 mm"), (0.003, "3 mm"), (4.4, "4.4 m")])
def test_an_ego_that_moves_less_than_its_length_is_refused(scenario, moved, said, capsys):
    """A track shorter than the ego itself (a standing car's jitter, BEL_Putte's 3 mm)
    is no path to plan along: one line, whatever the format."""
    ego = scenario.agent(scenario.ego)  # 4.5 m long
    u = np.linspace(0.0, 1.0, ego.t.size)
    still = replace(
        ego, x=ego.x[0] + moved * u, y=np.full_like(ego.y, ego.y[0]), speed=0 * ego.speed
    )
    sc = replace(scenario.with_ego_track(still), path=None)
    with pytest.raises(tv.ScenarioError) as err:
        tv.optimize(sc, particles=4, iterations=1)
    assert f"track ego: the ego moves {said}; nothing to optimize" in str(err.value)
    assert "shorter than its length, 4.5 m" in str(err.value)
    moving = replace(
        sc,
        agents=tuple(replace(a, x=ego.x[0] + 4.6 * u) if a.id == "ego" else a for a in sc.agents),
    )
    tv.optimize(moving, particles=4, iterations=1)  # longer than itself: a path


@pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")
def test_the_waymo_sample_sdc_stands_and_is_refused(capsys):
    from trajeval_viz.cli import main

    assert main(["optimize", str(WAYMO)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert "track 2406: the ego moves 6.81 mm; nothing to optimize" in err


def test_a_plan_worse_than_the_original_is_not_called_an_optimization(scenario, result, capsys):
    from trajeval_viz.cli.common import warn_goal as _warn_goal

    assert result.improved and result.describe().startswith("The optimized ego")
    assert result.worse_warning() is None
    # the same plan against an original of lower Q (no time weight): worse, and said so
    better = tv.evaluate(scenario, w1=0.0, w2=0.0)
    worse = replace(result, given_before=better)
    assert worse.after.q > better.q and not worse.improved
    assert worse.to_dict()["improved"] is False
    text = worse.describe()
    assert "optimized" not in text
    assert text.startswith(
        f"No better plan found: the swarm's best (Q {worse.after.q:.4g}) is worse than the "
        f"original track (Q {better.q:.4g}). That plan "
    )
    _warn_goal(worse)
    assert capsys.readouterr().err.startswith("trajeval-viz: warning: no better plan found")


def test_patience_stop_is_stated_with_the_iterations_run(capsys):
    from trajeval_viz.cli import main

    assert main(["optimize", "--iterations", "1000", "--format", "json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["stop_reason"] == "patience" and d["iterations"] == 1000
    k = d["iterations_run"]
    assert 25 < k < 1000
    assert main(["optimize", "--iterations", "1000"]) == 0
    head = capsys.readouterr().out.splitlines()[:2]
    assert head[0].endswith(f"40 particles x {k} iterations")
    assert head[1] == (
        f"swarm stopped after {k} of 1000 iterations (patience): Q improved by no more than "
        f"1e-06 (relative) in the 25 iterations since iteration {k - 25}"
    )


@pytest.mark.parametrize("patience", [1, 3, 25])
def test_patience_stops_a_swarm_that_cannot_improve(patience):
    """A constant objective never improves: the swarm stops after exactly ``patience``
    iterations (evaluations = particles x (patience + 1)). An objective whose best
    improves by a relative 1e-9 per step (below tol = 1e-6) stalls the same way."""
    flat = pso(
        lambda x: np.zeros(len(x)), -np.ones(3), np.ones(3), PSOSettings(8, 100, patience=patience)
    )
    assert flat.stop_reason == "patience" and flat.iterations == patience
    assert flat.evaluations == 8 * (patience + 1) and len(flat.history) == patience + 1

    def creeping(x):  # values in [1 - 3e-9, 1 + 3e-9]
        return 1.0 + 1e-9 * np.sum(x, axis=1)

    slow = pso(creeping, -np.ones(3), np.ones(3), PSOSettings(8, 100, patience=patience))
    assert slow.stop_reason == "patience" and slow.iterations == patience
    # with a budget below the patience, the budget stops it
    settings = PSOSettings(8, patience, patience=patience + 1)
    short = pso(lambda x: np.zeros(len(x)), -np.ones(3), np.ones(3), settings)
    assert short.stop_reason == "budget" and short.iterations == patience


def test_a_swarm_that_keeps_improving_runs_its_budget():
    """min over the box of sum(x) is at the corner -1: a best that improves by more
    than tol at least once every 25 iterations is never stopped by patience."""
    r = pso(lambda x: np.sum(x, axis=1), -np.ones(2), np.ones(2), PSOSettings(6, 20, patience=25))
    assert r.stop_reason == "budget" and r.iterations == 20


def test_seed_values_are_not_evaluated_again_and_the_run_is_the_same():
    prob = PlanningProblem(tv.load_scenario(SCENARIO))
    seeds = seed_profiles(prob)[:10]
    calls = []

    def fn(x):
        calls.append(len(x))
        return prob.evaluate(x).q

    plain = pso(fn, prob.lower, prob.upper, PSOSettings(iterations=3), seeds)
    assert calls[0] == 40
    calls.clear()
    given = pso(fn, prob.lower, prob.upper, PSOSettings(iterations=3), seeds, seed_values=fn(seeds))
    assert calls[:2] == [10, 30]  # the caller's 10, then only the 30 others
    assert given.best_value == plain.best_value and given.evaluations == plain.evaluations
    np.testing.assert_array_equal(given.best_position, plain.best_position)


def test_the_plans_facts_say_when_no_plan_keeps_the_zones_apart():
    """d_safe 2 and TTC 3 on the bundled scenario: the best plan still overlaps
    (7.31 m²) and its jerks exceed the thresholds; the safety term dominates Q."""
    sc = tv.load_scenario("intersection_yield")
    stuck = tv.optimize(sc, particles=20, iterations=15, d_safe=2.0, ttc_th=3.0)
    assert stuck.best_overlap == stuck.after.worst.max_int
    assert stuck.best_overlap == pytest.approx(7.31, abs=0.01)
    assert stuck.comfort_exceeded and not stuck.feasible
    assert stuck.after.dominant_term == "safety" and stuck.after.term_shares["safety"] > 0.99
    assert not stuck.penalties_dominate and stuck.penalty_share < 0.01
    fine = tv.optimize(sc, particles=20, iterations=15)
    assert fine.best_overlap is None and not fine.comfort_exceeded and fine.feasible
    assert fine.after.worst.max_int < 0 and fine.penalty_share == 0.0
    # comfort thresholds no plan can meet: the penalties make most of Q
    harsh = tv.optimize(sc, particles=20, iterations=15, tau_long=0.05, tau_lat=0.05)
    a = harsh.after
    share = (float(a.objective.longi_penalty) + float(a.objective.lat_penalty)) / a.q
    assert harsh.penalty_share == pytest.approx(share) and share > 0.5
    assert harsh.penalties_dominate and harsh.comfort_exceeded and not harsh.feasible
    assert harsh.best_overlap is None  # the zones stay apart: only comfort fails
    assert sum(a.term_shares.values()) == pytest.approx(1.0)


TJUNCTION = SHARED / "commonroad" / "ZAM_Tjunction-1_97_T-1.xml"


@pytest.mark.shared_data(TJUNCTION, "CommonRoad")
def test_a_q_that_cannot_rank_the_plans_is_said():
    """ZAM_Tjunction's ego overlaps 7 by 28.2 m² at its first sample: w2·C_safe =
    1.69e61 for every plan, and T_global and the jerk penalties (about 2e4) are
    below its float precision, so Q ties among the plans: the swarm's last
    particles share its best value bit for bit though they are other plans."""
    res = tv.optimize(tv.load_scenario(TJUNCTION), particles=20, iterations=10)
    o = res.after.objective
    rest = float(o.time_term + o.longi_penalty + o.lat_penalty)
    assert rest > 1.0 and float(o.safety_term) + rest == float(o.safety_term)
    last = res.history[-1]
    tied = last.values == res.pso.best_value
    assert tied.sum() >= 2 and np.ptp(last.positions[tied], axis=0).max() > 0.1  # other plans
    note = res.rank_note()
    assert note.startswith(f"Q ranks plans by w2·C_safe = {float(o.safety_term):.4g} alone")
    assert "the overlap with 7 at t = 0.00 s (the first sample, which no plan moves)" in note
    assert "the swarm's pick among plans of equal Q, not a choice" in note
    assert note[0].upper() + note[1:] in res.describe()


def test_a_q_whose_terms_all_count_has_no_rank_note():
    res = tv.optimize(tv.load_scenario(SCENARIO), particles=10, iterations=5)
    assert res.rank_note() is None and "ranks plans" not in res.describe()

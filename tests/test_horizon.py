"""A plan never runs past the opponents' data: the horizon is cut, and the result says so."""

import numpy as np
import pytest
from shared_data import WAYMO

import trajeval_viz as tv
from trajeval_viz.optimization.problem import PlanningProblem, data_horizon
from trajeval_viz.optimization.sweep import sweep
from trajeval_viz.optimization.warm import Archive, reoptimize
from trajeval_viz.scenario.model import Agent


def _car(agent_id, t, x, y=0.0):
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    speed = np.gradient(x, t)
    return Agent(agent_id, "car", 4.0, 2.0, t, x, np.full(t.size, y), np.zeros(t.size), speed)


def _road(*others, horizon=20.0):
    t = np.round(np.arange(0, 20.0001, 0.5), 10)
    ego = _car("ego", t, 5 * t)  # 100 m of path at 5 m/s
    return tv.Scenario("road", "ego", (ego, *others), tv.Params(horizon=horizon), source="h")


def test_the_horizon_is_cut_to_the_last_step_any_judged_opponent_has_data():
    ta = np.round(np.arange(0, 5.0501, 0.05), 10)  # data until 5.05 s
    tb = np.round(np.arange(1.0, 7.2501, 0.25), 10)  # until 7.25 s
    a, b = _car("a", ta, 30 + 5 * ta, 3.5), _car("b", tb, 60 + 0 * tb, -3.5)
    assert data_horizon(_road(a), tv.Params()) == pytest.approx(5.0)  # the grid step at or before
    assert data_horizon(_road(a, b), tv.Params()) == pytest.approx(7.2)  # the latest of any
    late = _car("late", [25.0, 26.0, 27.0], [0.0, 1.0, 2.0])  # never on the 0-20 s grid
    assert data_horizon(_road(a, late), tv.Params()) == pytest.approx(5.0)
    assert data_horizon(_road(late), tv.Params()) == 20.0  # judged against nobody: not cut
    assert data_horizon(_road(), tv.Params()) == 20.0
    brief = _car("brief", [0.0, 0.05], [50.0, 50.0])
    assert data_horizon(_road(brief), tv.Params()) == pytest.approx(0.2)  # at least 2 dt
    cand = Agent("c", "candidate", 4, 2, ta, ta, 0 * ta, 0 * ta, 0 * ta + 1)
    assert data_horizon(_road(cand), tv.Params()) == 20.0  # candidates are not opponents
    pb = PlanningProblem(_road(a, b))
    assert pb.horizon == pytest.approx(7.2) and pb.clipped and pb.t[-1] == pytest.approx(7.2)
    assert pb.params.horizon == 20.0  # the parameter itself is the user's
    full = PlanningProblem(_road(a, b), clip=False)
    assert full.horizon == 20.0 and not full.clipped and full.t[-1] == pytest.approx(20.0)


def test_optimize_reoptimize_and_sweep_stop_where_the_data_stop():
    ta = np.round(np.arange(0, 6.0001, 0.1), 10)
    sc = _road(_car("a", ta, 40 + 5 * ta, 3.5))
    r = tv.optimize(sc, particles=10, iterations=3)
    assert r.problem.clipped and r.problem.horizon == pytest.approx(6.0)
    assert r.track.t[-1] <= 6.0 + 1e-9  # the plan ends within the data
    assert not r.reached_goal  # 100 m of path: 6 s at v_max 15 m/s cover at most 90 m
    note = "The plan ends at t = 6.00 s, where the opponents' data end: params.horizon 20 s"
    assert note in r.describe() and r.horizon_note().startswith(note)
    assert "Raise params.horizon" not in r.goal_warning()
    assert "cut from params.horizon 20 s to the opponents' data" in r.goal_warning()
    d = r.to_dict()
    assert d["horizon"] == pytest.approx(6.0) and d["horizon_clipped"] is True
    archive = Archive()
    warm = reoptimize(sc, archive, particles=10, iterations=2, w1=3.0)
    assert warm.problem.clipped and warm.track.t[-1] <= 6.0 + 1e-9
    sw = sweep(sc, "w1", [1.0, 2.0], archive, particles=10, iterations=2)
    assert all(x.problem.clipped and x.track.t[-1] <= 6.0 + 1e-9 for x in sw.results)


def test_the_bundled_scenario_has_data_for_its_whole_horizon():
    sc = tv.load_scenario("intersection_yield")
    assert data_horizon(sc, sc.params) == sc.params.horizon == 30.0
    assert sc.agent("opponent").t[-1] == pytest.approx(30.0)


@pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")
def test_womd_plans_end_at_9_s_where_the_opponents_data_end():
    sc = tv.load_scenario(WAYMO, ego="1670")  # a vehicle driving 97 m in the 9 s
    assert max(a.t[-1] for a in sc.agents) == pytest.approx(9.0, abs=1e-3)
    r = tv.optimize(sc, particles=10, iterations=3)
    assert sc.params.horizon == 20.0 and r.problem.horizon == pytest.approx(9.0)
    assert r.track.t[-1] <= 9.0 + 1e-3
    assert "The plan ends at t = 9.00 s, where the opponents' data end" in r.describe()

"""The live re-optimization round (trajeval_viz/optimization/rounds.py), driven
without the app: its stages in order, each the run it names, and a round that
stops when it is no longer live."""

import numpy as np
import pytest
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.optimization import Cancelled, PlanningProblem
from trajeval_viz.optimization.rounds import live_round, warm_so_far
from trajeval_viz.optimization.sweep import Sweep, sweep_values
from trajeval_viz.optimization.warm import WARM_ITERATIONS, Archive

SETTINGS = {"particles": 8, "iterations": 4, "seed": 0}


@pytest.fixture(scope="module")
def scenario():
    return tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)


def test_a_round_yields_the_warm_run_the_cold_run_and_the_sweep(scenario):
    archive, seen = Archive(), []
    changes = {"w1": 5.0}
    stages = list(
        live_round(
            scenario,
            archive,
            changes,
            "w1",
            SETTINGS,
            on_warm=lambda problem, it: seen.append((problem, it)),
        )
    )
    assert [s.name for s in stages] == ["warm", "cold", "sweep"]
    warm, cold, swept = (s.result for s in stages)
    assert np.all(np.diff([s.elapsed for s in stages]) > 0)
    assert warm.problem.params.w1 == cold.problem.params.w1 == 5.0  # the overrides in force
    assert len(warm.history) - 1 <= WARM_ITERATIONS  # a warm run's budget
    assert cold.particles == SETTINGS["particles"] and cold.iterations == SETTINGS["iterations"]
    assert [it.index for _, it in seen] == [it.index for it in warm.history]  # every iteration
    problem, last = seen[-1]
    assert isinstance(problem, PlanningProblem) and problem.params.w1 == 5.0
    so_far = warm_so_far(problem, last, [it for _, it in seen], 0.0)
    assert so_far.after.q == pytest.approx(warm.after.q)  # the last best so far is the result
    assert isinstance(swept, Sweep) and swept.name == "w1"
    np.testing.assert_array_equal(swept.values, sweep_values("w1", 5.0))
    assert len(archive) >= 2 + len(swept.values)  # warm, cold and the sweep's runs warm later


def test_a_round_stops_once_it_is_no_longer_live(scenario):
    with pytest.raises(Cancelled):
        next(live_round(scenario, Archive(), {}, "w1", SETTINGS, live=lambda: False))
    stages = live_round(scenario, Archive(), {}, "ttc_th", SETTINGS, live=lambda: alive)
    alive = True
    assert next(stages).name == "warm"
    alive = False  # e.g. a newer change: no cold run, no sweep
    with pytest.raises(Cancelled):
        next(stages)

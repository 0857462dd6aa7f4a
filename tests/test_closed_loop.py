"""The closed loop (trajeval_viz/closed_loop/): predictions against closed forms,
observation without the future, causality and determinism of replay(), and its
behaviour on the bundled intersections."""

import dataclasses

import numpy as np
import pytest
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.closed_loop import predict, prediction_error
from trajeval_viz.closed_loop.predict import HISTORY_S, last_seen, turn_rate
from trajeval_viz.closed_loop.replay import check_tick
from trajeval_viz.scenario.model import Agent

DATA = trajeval_viz.data.DATA_DIR


def _agent(t, x, y, heading, speed, agent_id="o"):
    return Agent(
        agent_id, "car", 4.5, 1.8, *(np.asarray(v, float) for v in (t, x, y, heading, speed))
    )


def _circle(radius=20.0, v=5.0, t_end=10.0, dt=0.1):
    """An agent driving a circle counter-clockwise at constant speed."""
    t = np.arange(0.0, t_end + 1e-9, dt)
    w = v / radius
    a = w * t
    return _agent(t, radius * np.sin(a), radius * (1 - np.cos(a)), a, np.full(t.size, v))


@pytest.fixture(scope="module")
def bundled():
    return tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)


@pytest.fixture(scope="module")
def yield_replay(bundled):
    return tv.replay(bundled)


def test_cv_is_a_straight_line_at_the_latest_speed():
    t = np.arange(0.0, 3.01, 0.1)
    a = _agent(t, 2.0 * t, 1.0 + 0 * t, np.full(t.size, 0.3), np.full(t.size, 2.0))
    times = 2.0 + np.arange(0.0, 5.0, 0.1)
    p = predict(a, 2.0, times, "cv")
    tau = times - 2.0
    np.testing.assert_allclose(p.x, a.x[20] + 2.0 * np.cos(0.3) * tau, atol=1e-12)
    np.testing.assert_allclose(p.y, 1.0 + 2.0 * np.sin(0.3) * tau, atol=1e-12)
    assert np.all(p.speed == 2.0) and np.all(p.heading == 0.3)


def test_ctrv_follows_a_circle_and_cv_leaves_it():
    c = _circle()
    assert turn_rate(c, 50) == pytest.approx(5.0 / 20.0, rel=1e-9)
    times = 5.0 + np.arange(0.0, 5.0 + 1e-9, 0.1)
    ctrv = predict(_cut(c, 5.0), 5.0, times, "ctrv")
    err = prediction_error(ctrv, c)
    assert err.ade < 1e-9 and err.fde < 1e-9  # the circle, exactly
    cv = prediction_error(predict(_cut(c, 5.0), 5.0, times, "cv"), c)
    assert cv.fde > 5.0  # the tangent drifts off the circle


def test_log_prediction_is_the_future_and_errors_are_zero():
    c = _circle()
    times = 4.0 + np.arange(0.0, 8.0 + 1e-9, 0.1)
    p = predict(c, 4.0, times, "log")
    assert p.t[-1] == pytest.approx(10.0)  # the log ends there: no prediction beyond
    err = prediction_error(p, c)
    assert err.ade == 0.0 and err.fde == 0.0


def _cut(agent, t):
    keep = agent.t <= t + 1e-9
    return dataclasses.replace(
        agent, **{f: getattr(agent, f)[keep] for f in ("t", "x", "y", "heading", "speed")}
    )


def test_observation_reads_nothing_after_the_tick():
    c = _circle()
    times = 3.05 + np.arange(0.0, 4.0, 0.1)
    for model in ("cv", "ctrv"):  # between two samples: the earlier one is the state
        full, past = predict(c, 3.05, times, model), predict(_cut(c, 3.05), 3.05, times, model)
        np.testing.assert_array_equal(full.x, past.x)
        np.testing.assert_array_equal(full.y, past.y)
    assert last_seen(c, -0.1) is None  # not there yet
    assert last_seen(c, 10.0 + 0.2) == 100  # its last sample, 2 steps old
    assert last_seen(c, 10.0 + 0.3) is None  # gone
    assert HISTORY_S == 1.0


def test_bad_tick_and_model_are_refused(bundled):
    assert check_tick(0.5, 0.1, 30.0) is None
    for bad in (0.0, -1.0, 0.25, 31.0, float("nan"), "x"):
        assert check_tick(bad, 0.1, 30.0)
    with pytest.raises(ValueError, match="tick"):
        tv.replay(bundled, tick=0.25)
    with pytest.raises(ValueError, match="prediction must be one of cv, ctrv, log"):
        tv.replay(bundled, prediction="kalman")
    with pytest.raises(ValueError, match="seed"):
        tv.replay(bundled, seed=-1)


class _Stop(Exception):
    pass


def _plans_until(scenario, t_stop, **kw):
    """The ticks planned before ``t_stop`` (the loop stopped by its callback)."""
    ticks = []

    def keep(tick):
        if tick.t >= t_stop:
            raise _Stop
        ticks.append(tick)

    with pytest.raises(_Stop):
        tv.replay(scenario, callback=keep, **kw)
    return ticks


@pytest.mark.parametrize("model", ["cv", "ctrv"])
def test_plans_depend_only_on_what_was_observable(bundled, model):
    """Two scenarios identical until T = 3 s (in the second the opponent brakes
    from then on) give identical plans at every tick before T."""
    T = 3.0
    opp = bundled.agent("opponent")
    later = opp.t > T
    v = np.where(later, np.maximum(opp.speed - 2.0 * (opp.t - T), 0.0), opp.speed)
    x = opp.x[0] + np.r_[0.0, np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(opp.t))]
    braking = dataclasses.replace(opp, x=x, speed=v)
    other = dataclasses.replace(
        bundled, agents=tuple(braking if a.id == "opponent" else a for a in bundled.agents)
    )
    assert not np.array_equal(other.agent("opponent").x, opp.x)
    a = _plans_until(bundled, T + 1.5, prediction=model, tick=1.0)
    b = _plans_until(other, T + 1.5, prediction=model, tick=1.0)
    assert [tk.t for tk in a] == [tk.t for tk in b] == [0.0, 1.0, 2.0, 3.0, 4.0]
    for x_, y_ in zip(a, b, strict=True):
        if x_.t < T:
            for f in ("t", "x", "y", "speed"):
                np.testing.assert_array_equal(getattr(x_.plan, f), getattr(y_.plan, f))
    # and the loop did see the difference once it could
    assert not np.array_equal(
        a[-1].predictions["opponent"].speed, b[-1].predictions["opponent"].speed
    )


def test_same_call_same_replay():
    sc = tv.load_scenario(DATA / "straight_road.json")
    a, b = tv.replay(sc, tick=1.0), tv.replay(sc, tick=1.0)
    for f in ("t", "x", "y", "heading", "speed"):
        np.testing.assert_array_equal(getattr(a.executed, f), getattr(b.executed, f))
    assert [tk.decision for tk in a.ticks] == [tk.decision for tk in b.ticks]


def test_the_executed_track_is_each_plan_driven_for_one_tick(yield_replay):
    r, steps = yield_replay, 5
    ex = r.executed
    assert np.all(np.diff(ex.t) > 0)
    for k, tk in enumerate(r.ticks):
        assert tk.t == pytest.approx(ex.t[0] + 0.5 * k)
        i = int(np.searchsorted(ex.t, tk.t - 1e-9))
        n = min(steps, ex.t.size - i, tk.plan.t.size)
        for f in ("t", "x", "y", "speed"):  # perfect tracking: exactly the plan
            np.testing.assert_allclose(
                getattr(ex, f)[i : i + n], getattr(tk.plan, f)[:n], atol=1e-9
            )
    # the speed is continuous across the ticks: no jump where a new plan takes over
    assert np.max(np.abs(np.diff(ex.speed))) < 0.3


def test_cv_on_the_bundled_scenario_decides_like_the_oracle(yield_replay):
    """Its opponent drives at constant speed, so cv is exact: the loop yields,
    arrives within 15% of the oracle's time, without contact."""
    r = yield_replay
    assert r.ticks[0].decision.first == "opponent"
    assert r.reached_goal and r.oracle.reached_goal
    closed, oracle = r.executed.t[-1] - r.executed.t[0], r.oracle.after.t_global
    assert abs(closed - oracle) <= 0.15 * oracle
    cmp = r.comparison()
    assert cmp["closed_loop"]["contact"] is False and cmp["closed_loop"]["first"] == "opponent"
    assert cmp["log"]["contact"] is True  # the logged ego does not yield
    assert r.flips() == []  # the crossing behind it is no change of mind
    text = r.describe()
    assert text.startswith(f"planned {len(r.ticks)} times, every 0.5 s")
    assert "yielded to opponent from t = 0.0 s" in text and "changed its mind" not in text
    assert "no contact" in text and "arrived at t = " in text
    assert all(e.ade < 1e-9 for tk in r.ticks for e in tk.errors.values() if e.ade is not None)


def test_the_evaluation_is_against_the_logged_opponents(yield_replay, bundled):
    ev = yield_replay.evaluation
    assert ev.scenario.agent("opponent") is bundled.agent("opponent")
    assert ev.scenario.agent("ego") is yield_replay.executed
    cont = tv.evaluate(ev.scenario, continuous=True)
    assert cont.worst.first_contact_t is None

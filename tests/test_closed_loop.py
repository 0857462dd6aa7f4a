"""The closed loop (trajeval_viz/closed_loop/): predictions against closed forms,
observation without the future, causality and determinism of replay(), and its
behaviour on the bundled intersections."""

import dataclasses
import re

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import (
    AV2_SCENARIO,
    INTERACTION_CSV,
    SHARED,
    WAYMO,
    needs_av2,
    needs_interaction,
    needs_waymo,
)

import trajeval_viz as tv
from trajeval_viz.closed_loop import predict, prediction_error
from trajeval_viz.closed_loop.loop import check_tick, stances
from trajeval_viz.closed_loop.predict import HISTORY_S, last_seen, turn_rate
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


@pytest.fixture(scope="module")
def braking_replay():
    return tv.replay(tv.load_scenario(DATA / "intersection_braking.json"))


def test_an_opponent_seen_braking_makes_the_loop_go(braking_replay, yield_replay):
    """The opponent brakes and stops before the junction: the early ticks yield to
    it (cv predicts it crossing), the later ones go; the ego arrives well before
    it does when the opponent keeps its speed (intersection_yield), without contact."""
    r = braking_replay
    assert r.ticks[0].decision.first == "opponent"
    changes = stances(r.ticks)
    assert (changes[0].kind, changes[0].other, changes[0].before) == ("yield", "opponent", None)
    assert len(changes) == 2 and changes[1].kind in ("go", "clear")
    assert (changes[1].before, changes[1].since) == ("yield", 0)
    flip = changes[1].index
    assert all(tk.decision.first == "opponent" for tk in r.ticks[:flip])
    assert all(tk.decision.first != "opponent" for tk in r.ticks[flip:])
    assert r.reached_goal
    assert r.executed.t[-1] <= yield_replay.executed.t[-1] - 2.5
    assert r.comparison()["closed_loop"]["contact"] is False
    text = r.describe()
    assert f"changed its mind at t = {r.ticks[flip].t:.1f} s" in text
    assert "(yielded to it from t = 0.0 s; opponent seen braking: 8.0 -> " in text


def test_the_oracle_prediction_is_said_to_be_one(bundled):
    r = _plans_until(bundled, 1.0, prediction="log")
    assert all(e.ade == 0.0 for tk in r for e in tk.errors.values())
    from trajeval_viz.closed_loop.predict import PREDICTION_NAMES

    assert "oracle" in PREDICTION_NAMES["log"]


def test_the_replay_recording_has_a_tick_timeline(yield_replay, tmp_path):
    from test_recording import read, scalars, verify, view_kinds

    from trajeval_viz.recording import record

    r = yield_replay
    path = record(r.evaluation, tmp_path / "replay.rrd", replay=r)
    verify(path)
    reader, rows, chunks, _ = read(path)
    n = len(r.ticks)
    for entity in (
        "/world/closed_loop/plan",
        "/world/closed_loop/predictions/opponent",
        "/closed_loop/decision",
    ):
        assert rows[entity] == n, entity
        names = {f.name for ch in chunks[entity] for f in ch.to_record_batch().schema}
        assert {"tick", "time"} <= names
    arrivals = [tk.arrival for tk in r.ticks if tk.arrival is not None]
    np.testing.assert_allclose(scalars(chunks, "/closed_loop/series/arrival"), arrivals)
    assert rows["/world/agents/ego/box"] == r.executed.t.size  # the executed track's entities
    kinds = view_kinds(reader)
    assert "TextLog" in kinds and kinds.count("TimeSeries") == 4  # Int, TTC, jerk, ticks
    text = chunks["/closed_loop/decision"][0].to_record_batch().column("TextLog:text").to_pylist()
    assert text[0][0] == f"t = 0.0 s, predicting cv: {r.ticks[0].decision.sentence()}"
    summary = chunks["/summary"][0].to_record_batch().column("TextDocument:text").to_pylist()
    assert r.describe() in summary[0][0]


def test_the_replay_recording_names_each_change_of_mind(braking_replay, tmp_path):
    """The braking opponent: the tick where the loop stops yielding is logged as a
    change of mind, at level WARN, the other ticks as INFO."""
    from test_recording import read

    from trajeval_viz.recording import record

    r = braking_replay
    path = record(r.evaluation, tmp_path / "braking.rrd", replay=r)
    _, _, chunks, _ = read(path)
    batch = chunks["/closed_loop/decision"][0].to_record_batch()
    text = [row[0] for row in batch.column("TextLog:text").to_pylist()]
    level = [row[0] for row in batch.column("TextLog:level").to_pylist()]
    (k,) = r.flips()
    change = stances(r.ticks)[1].change()
    assert change == "yields to opponent → goes before opponent"
    assert text[k] == (
        f"t = {r.ticks[k].t:.1f} s, predicting cv: changed its mind ({change}). "
        f"{r.ticks[k].decision.sentence()}"
    )
    assert level[k] == "WARN" and set(level[:k] + level[k + 1 :]) == {"INFO"}


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--tick", "abc"], "--tick abc: not a number of seconds"),
        (["--tick", "0.25"], "--tick must be a whole number of planning steps dt = 0.1 s"),
        (["--tick", "0"], "--tick must be in [dt, horizon] = [0.1, 30] s, got 0"),
        (["--tick", "inf"], "--tick must be a number of seconds, got inf"),
        (["--predict", "kalman"], "--predict kalman: must be one of cv, ctrv, log"),
        (["--seed", "-1"], "--seed must be >= 0, got -1"),
        (["--record", "{tmp}/r.txt"], "--record {tmp}/r.txt: a rerun recording must end in .rrd"),
        (["--record", "{tmp}/no/r.rrd"], "--record {tmp}/no/r.rrd: the folder {tmp}/no"),
        (["--ego", "nobody"], "unknown agent id 'nobody'"),
    ],
)
def test_bad_replay_command_lines_are_one_line_errors(tmp_path, capsys, argv, message):
    from trajeval_viz.cli import main

    code = main(["replay", *(a.format(tmp=tmp_path) for a in argv)])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message.format(tmp=tmp_path) in err, err
    assert list(tmp_path.iterdir()) == []


def test_replay_command_json_and_table(tmp_path, capsys):
    import json

    from trajeval_viz.cli import main

    argv = ["replay", "straight_road", "--tick", "2", "--format", "json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"prediction", "tick", "ticks", "comparison", "flips", "stances", "describe"} <= set(out)
    assert out["prediction"] == "cv" and out["tick"] == 2.0
    assert set(out["comparison"]) == {"closed_loop", "oracle", "log"}
    assert {"t", "first", "arrival", "decision", "errors", "wall_time_s"} <= set(out["ticks"][0])
    rrd = tmp_path / "s.rrd"
    assert main(["replay", "straight_road", "--tick", "4", "--record", str(rrd)]) == 0
    table = capsys.readouterr().out
    assert "closed loop" in table and "open-loop optimum" in table and f"wrote {rrd}" in table
    assert rrd.exists() and not (tmp_path / "s.rrd.part").exists()
    assert main(["replay", "straight_road", "--tick", "4", "--record", str(rrd)]) == 2  # exists


def test_progress_after_two_seconds():
    import io

    from trajeval_viz.cli import TickProgress

    stream = io.StringIO()
    progress = TickProgress(30.0, after=0.0, every=0.0, stream=stream)
    progress(types_tick(3, 1.5))
    assert stream.getvalue().startswith("replay: tick 4 at t = 1.5 s (the loop ends at the goal")
    quiet = io.StringIO()
    TickProgress(30.0, stream=quiet)(types_tick(0, 0.0))  # before 2 s: nothing
    assert quiet.getvalue() == ""


def types_tick(index, t):
    import types

    return types.SimpleNamespace(index=index, t=t)


@needs_waymo
def test_a_standing_ego_is_refused_in_one_line(capsys):
    from trajeval_viz.cli import main

    assert main(["replay", str(WAYMO)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nothing to optimize" in err


@needs_av2
def test_argoverse_2_replays():
    sc = tv.load_scenario(AV2_SCENARIO)
    r = tv.replay(sc, tick=2.0)
    assert len(r.ticks) >= 2 and len(r.ticks[0].predictions) > 5
    assert np.all(np.diff(r.executed.t) > 0)
    assert r.reached_goal == (r.shortfall == 0.0)
    assert r.describe().startswith(f"planned {len(r.ticks)} times, every 2 s")


@needs_av2
def test_a_q_not_dominated_by_travel_time_says_which_term_dominates_it():
    """Argoverse 2 at 0.5 s ticks: the loop arrives 2.6 s before the open-loop
    optimum with a Q 1000x higher; the summary says its Q is its longitudinal
    jerk penalty, so the earlier arrival does not read as the better plan."""
    r = tv.replay(tv.load_scenario(AV2_SCENARIO))
    ev = r.evaluation
    assert r.executed.t[-1] < r.oracle.track.t[-1] and ev.q > 100 * r.oracle.after.q
    assert ev.dominant_term == "comfort_long"
    share = ev.term_shares["comfort_long"]
    assert f"Q {ev.q:.4g} for the loop (ψ(C_longi) is {share:.0%} of it), " in r.describe()
    assert f"{r.oracle.after.q:.4g} for the open-loop optimum;" in r.describe()  # time: unsaid


def test_following_and_any_method_with_continuous_evaluation():
    sc = tv.load_scenario(DATA / "straight_road.json")
    r = tv.replay(sc, tick=2.0, continuous=True, method="exact")
    ev = r.evaluation  # the executed track against the logged opponents, as asked
    assert ev.params.continuous and ev.params.method == "exact"
    assert all(p.continuous is not None for p in ev.pairs)
    assert all(not tk.optimization.problem.params.continuous for tk in r.ticks)  # grid plans
    # one road, the others ahead in the ego's lane: following, never yielding or going first
    first = stances(r.ticks)[0]
    assert {st.kind for st in stances(r.ticks)} == {"follow"}
    assert f"followed {first.other} from t = {r.ticks[first.index].t:.1f} s" in r.describe()
    worst = ev.worst  # the contact words match the numbers, between the samples included
    between = [p for p in ev.pairs if p.first_contact_t is not None]
    if worst.max_int >= 0:
        assert f"contact: its zone overlaps {worst.other}'s logged one by" in r.describe()
    elif between:
        assert "contact between the samples with" in r.describe()
    else:
        assert "none between them either" in r.describe()


def test_a_goal_reached_within_a_tick_ends_the_loop(bundled):
    """The path ends 3.6 m on: the first plan reaches it at t = 0.9 s, inside the
    first 1 s tick (at its last step but one), so that is the only tick."""
    ego = bundled.agent("ego")
    short = dataclasses.replace(bundled, path=np.stack((ego.x, ego.y), -1)[:10])
    r = tv.replay(short, tick=1.0)
    assert len(r.ticks) == 1 and r.reached_goal and r.shortfall == 0.0
    assert r.executed.t[-1] == pytest.approx(r.ticks[0].plan.t[-1])
    assert r.describe().startswith("planned once, every 1 s")
    with pytest.raises(tv.ScenarioError, match="0.80 m from the end of its path"):
        tv.replay(dataclasses.replace(bundled, path=np.stack((ego.x, ego.y), -1)[:3]))


def test_a_loop_short_of_its_goal_says_why_in_facts(bundled):
    """The opponent's log ends at 1.5 s and the horizon at 4 s: the ego cannot reach
    the end of its path; the summary says from when it drove alone, how far it had
    to go and drove (their difference the shortfall), how fast, and its jerks."""
    opp = bundled.agent("opponent")
    keep = opp.t <= 1.5
    cut = dataclasses.replace(
        opp, t=opp.t[keep], x=opp.x[keep], y=opp.y[keep], heading=opp.heading[keep],
        speed=opp.speed[keep],
    )  # fmt: skip
    agents = tuple(cut if a.id == "opponent" else a for a in bundled.agents)
    sc = dataclasses.replace(bundled, agents=agents).with_params(horizon=4.0)
    r = tv.replay(sc, tick=1.0)
    assert not r.reached_goal and r.shortfall > 0
    alone = next(k for k, tk in enumerate(r.ticks) if not tk.predictions)
    assert all(not tk.predictions for tk in r.ticks[alone:])
    tk = r.ticks[alone]
    left = tk.optimization.problem.goal
    words = r.describe()
    assert (
        f"did not reach the goal within the 4 s horizon ({r.shortfall:.1f} m short at t = " in words
    )
    assert (
        f"from t = {tk.t:.1f} s no opponent was left to predict, with {left:.1f} m to go; "
        f"alone it drove {left - r.shortfall:.1f} m in the {4.0 - tk.t:.1f} s left" in words
    )
    after = r.evaluation.t >= tk.t
    assert f"at up to {r.evaluation.speed[after].max():.1f} m/s, its jerks " in words
    assert f"; the log drives its path in {r.logged.t_global:.1f} s" in words


def _ticks(*kinds, speeds=None):
    """Ticks whose decisions take the stances ``kinds`` toward opponent "7", one
    per 0.5 s ("go", "yield": a crossing; "lead", "follow": one path 5 m apart;
    "collide": one path, the boxes overlapping; "none": no crossing, judging
    "18"), 7 predicted at ``speeds`` (m/s, one per tick; default 5)."""
    from types import SimpleNamespace

    from trajeval_viz.decision import Decision, Following

    out = []
    for k, kind in enumerate(kinds):
        t = 0.5 * k
        first = "ego" if kind in ("go", "lead") else None if kind == "none" else "7"
        following = None
        if kind in ("lead", "follow", "collide"):
            leader = "ego" if kind == "lead" else "7"
            following = Following(leader, t + 1.0, 0.0 if kind == "collide" else 5.0, 1.0)
        cross = (t + 2.0, t + 3.0) if following is None and first else (None, None)
        other = "18" if kind == "none" else "7"
        d = Decision(1.0, 0.0, 10.0, other, first, *cross, -1.0, following)
        v = 5.0 if speeds is None else speeds[k]
        seen = {"7": SimpleNamespace(speed=np.array([v]))}
        out.append(SimpleNamespace(index=k, t=t, decision=d, predictions=seen))
    return out


def test_an_opponent_seen_speeding_up_past_a_yield_is_no_change_of_mind():
    """After yielding to 7, a plan that crosses no predicted path 'stops yielding'
    (clear) when 7 was not seen faster; seen speeding up, it passed sooner than
    predicted: the yield was carried out, no change of mind (ScenarioNet's
    'stopped yielding to 15 (...; 15 seen speeding up: 3.3 -> 4.5 m/s)')."""
    kept = stances(_ticks("yield", "none", speeds=[5.0, 5.0]))
    assert [st.kind for st in kept] == ["yield", "clear"]
    sped = stances(_ticks("yield", "none", speeds=[3.3, 4.5]))
    assert [st.kind for st in sped] == ["yield"]


def test_a_re_labelled_order_is_no_change_of_mind():
    """'went before' -> 'led' and 'yielded to' -> 'followed' keep who is ahead: no
    flip (AV2's 'changed its mind at t = 2.5 s: led 139400 (went before it from
    t = 0.5 s)' was one); 'led' -> 'followed' is; a plan whose box runs into the
    prediction's neither leads nor follows (ScenarioNet flipped lead <-> follow at
    every such tick)."""
    changes = stances(_ticks("go", "lead", "go", "yield", "follow", "lead"))
    assert [(st.index, st.kind, st.before, st.since) for st in changes] == [
        (0, "go", None, 0),
        (3, "yield", "go", 0),
        (5, "lead", "yield", 3),
    ]
    assert changes[1].change() == "goes before 7 → yields to 7"
    crashes = stances(_ticks("collide", "collide", "lead", "collide"))
    assert [st.kind for st in crashes] == ["collide", "lead", "collide"]
    assert crashes[0].words() == "planned into 7"


def test_the_summary_says_what_the_open_loop_optimum_knows_its_q_and_where_contact_was_checked(
    yield_replay,
):
    """The loop arrives 0.4 s before the open-loop optimum on the bundled
    scenario: the summary says the optimum knew the whole log, gives both Qs
    (the loop's lower: the optimum's swarm is no bound), that contact was checked
    at the samples only (continuous off), and what the loop assumes; the
    comparison carries Q and what was checked."""
    r = yield_replay
    cmp = r.comparison()
    text = r.describe()
    assert (
        "the open-loop optimum is optimize() knowing the whole log in advance, planned once "
        "(no replanning)" in text
    )
    q, qo = cmp["closed_loop"]["q"], cmp["oracle"]["q"]
    assert q == pytest.approx(r.evaluation.q) and qo == pytest.approx(r.oracle.after.q)
    assert f"Q {q:.4g} for the loop, {qo:.4g} for the open-loop optimum" in text
    assert (q < qo) == ("the open-loop optimum is the best its swarm found, not a bound" in text)
    assert "oracle" not in text  # cv: no oracle anywhere
    assert text.endswith(
        "; assumes perfect tracking, non-reactive opponents (they replay their logs) and "
        "noise-free observation."
    )
    assert not r.scenario.params.continuous and cmp["closed_loop"]["continuous"] is False
    assert "no contact at the samples (zones at least 0.08 m from the logged opponents';" in text
    assert "not checked between them: continuous off" in text


SCENARIONET = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"


TJUNCTION = SHARED / "commonroad" / "ZAM_Tjunction-1_97_T-1.xml"


@pytest.mark.shared_data(TJUNCTION, "CommonRoad sample")
def test_a_contact_already_there_at_the_start_is_said_to_be(bundled):
    """ZAM_Tjunction: the ego's zone overlaps 7's at its first sample, before any
    plan acts; the summary says so beside the contact (and that 7, behind it,
    does not brake)."""
    r = tv.replay(tv.load_scenario(TJUNCTION), tick=2.0)
    worst = r.evaluation.worst
    assert worst.int[0] > 0 and worst.t[0] == r.evaluation.t[0]
    assert (
        f"(they already overlap by {worst.int[0]:.2f} m² at t = {r.evaluation.t[0]:.1f} s, the "
        "logged start, before any plan acts; 7 drives behind the ego on its path" in r.describe()
    )
    assert "before any plan acts" not in tv.replay(bundled, tick=2.0).describe()


@pytest.mark.shared_data(SCENARIONET, "ScenarioNet sample")
def test_contact_with_a_non_reactive_follower_is_said_to_be_one():
    """On the ScenarioNet sample the executed track's zones overlap 2's, which
    follows the ego on its path replaying its log: the summary says 2 is behind
    and does not brake for the ego, not just 'contact'."""
    r = tv.replay(tv.load_scenario(SCENARIONET))
    worst, d = r.evaluation.worst, r.comparison()["closed_loop"]
    assert worst.max_int > 0 and d["first"] == "ego" and d["decision"].startswith("Leads 2")
    assert (
        f"contact: its zone overlaps 2's logged one by {worst.max_int:.2f} m² at t = "
        f"{worst.t_max_int:.1f} s (2 drives behind the ego on its path and replays its log: "
        "non-reactive, it does not brake for the ego; " in r.describe()
    )
    assert not r.oracle.reached_goal  # the baseline does not arrive: said in a whole sentence
    assert (
        "arrived at t = 16.3 s, while the open-loop optimum does not arrive within the horizon"
        in (r.describe())
    )


def test_the_last_tick_that_reaches_the_goal_past_its_tick_arrives():
    """The last tick drives the rest of its plan: a goal reached after the tick's
    own steps is reached (not 'short of the goal' by a negative distance)."""
    from trajeval_viz.closed_loop import loop

    s = np.arange(11.0)  # m, one sample every dt
    assert loop._driven(s, 7.5, steps=3, horizon=0.35, dt=0.1) == (9, True, True, 0.0)
    assert loop._driven(s, 70.0, steps=3, horizon=0.35, dt=0.1) == (11, False, True, 60.0)
    assert loop._driven(s, 7.5, steps=3, horizon=5.0, dt=0.1) == (3, False, False, 0.0)


BARE_ORACLE = re.compile(r"\boracle\b(?! prediction)", re.I)  # "oracle" not of the prediction


def test_oracle_names_only_the_log_prediction_never_the_open_loop_optimum(tmp_path):
    """With --predict log the loop itself predicts with an oracle: the baseline
    it is compared with (optimize() knowing the whole log, open loop) is "the
    open-loop optimum" in every sentence (describe(), the CLI table, the
    recording's summary), never "the oracle", and the summary says both knew
    the future. The JSON keys stay ("oracle" in comparison)."""
    from trajeval_viz.cli.replay import format_replay
    from trajeval_viz.recording import replay_markdown

    r = tv.replay(tv.load_scenario("straight_road"), 4.0, "log")
    text = r.describe()
    assert "predicting the logged future (an oracle prediction)" in text
    assert "both knew the opponents' real future" in text
    assert "the open-loop optimum" in text
    table = format_replay(r)
    assert "open-loop optimum" in table and "prediction log: the logged future" in table
    # the tick rows judge each plan against its predictions, the comparison against the log
    assert "every tick: its plan against its predictions, not the log" in table
    key = table.split("\n\n")[-2]  # the key under the comparison
    assert "non-reactive opponents" in key
    assert "max Int, Q, contact and decision against the logged opponents" in key
    for words in (text, table, replay_markdown(r)):
        assert not BARE_ORACLE.findall(words), words
    assert set(r.to_dict()["comparison"]) == {"closed_loop", "oracle", "log"}


def test_the_replay_help_says_what_it_assumes():
    """`trajeval-viz replay --help` names every assumption describe() ends with
    (it said perfect tracking and log replay, not the noise-free observation)."""
    from trajeval_viz.cli.replay import DESCRIPTION
    from trajeval_viz.closed_loop.loop import ASSUMED

    assert ASSUMED in " ".join(DESCRIPTION.split()).lower()
    assert "open-loop optimum (optimize() knowing the whole log" in DESCRIPTION


@needs_interaction
def test_no_contact_says_the_exact_gap_where_the_sampled_one_is_off():
    """INTERACTION: the summary said 'zones at least 0.53 m from the logged
    opponents'' beside a Readout whose exact gap is 0.20 m; where the paper
    method's sampled D and the exact gap disagree it names the method and gives
    the exact gap too."""
    r = tv.replay(tv.load_scenario(INTERACTION_CSV))
    worst = r.evaluation.worst
    assert worst.methods_disagree and worst.max_int < 0 and worst.exact_max[0] < 0
    value, t = worst.exact_max
    assert (
        f"no contact at the samples (the paper method's zones at least {-worst.max_int:.2f} m "
        f"from the logged opponents'; the exact zones stay {-value:.2f} m apart at t = {t:.1f} s;"
        in r.describe()
    )


def test_a_contact_says_which_tick_first_foresaw_it_and_what_the_one_before_saw():
    """straight_road at 4 s ticks: the overtaker cuts in between the ticks at 4 s
    (predicted side by side, 0.70 m clear) and 8 s (an overlap its plan cannot
    avoid), and the executed track touches it at 8.7 s. describe() names both
    ticks from their own plans and predictions; a replay without contact says
    nothing of the kind."""
    rp = tv.replay(tv.load_scenario(DATA / "straight_road.json"), 4.0, "cv")
    worst = rp.evaluation.worst
    assert worst.other == "overtaker" and worst.max_int > 0
    by_t = {tk.t: tk for tk in rp.ticks}
    late, early = by_t[8.0], by_t[4.0]
    deep = late.optimization.after.pair("overtaker").max_int
    clear = -early.optimization.after.pair("overtaker").max_int
    assert deep > 0 and clear > 0
    assert all(tk.optimization.after.pair("overtaker").max_int < 0 for tk in rp.ticks if tk.t < 8)
    text = rp.describe()
    assert (
        f"the tick at t = 8.0 s was the first to predict an overlap with overtaker, {deep:.2f} m², "
        "which its plan did not avoid; the tick at t = 4.0 s predicted its zones "
        f"{clear:.2f} m clear, its prediction {early.errors['overtaker'].fde:.2f} m off the log"
    ) in text
    calm = tv.replay(tv.load_scenario(DATA / "intersection_braking.json"), 0.5, "cv")
    assert calm.evaluation.worst.max_int < 0 and "first to predict" not in calm.describe()

"""Live re-optimization in the debugger (app/panels/live.py), driven from Python:
after a parameter change the optimized decision follows in the background."""

import time

import pytest
import trajeval_viz.data

import trajeval_viz as tv

DATA = trajeval_viz.data.DATA_DIR


@pytest.fixture()
def app(open_app):
    return open_app(DATA / "intersection_yield.json", auto=None)  # auto on: a reference path


def settle(app, until=lambda: True, timeout=120.0):
    """Until the live round is done and ``until()`` holds (the round a change
    starts may begin a moment after the change: poll, do not trust one wait)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if app.live.wait(max(end - time.monotonic(), 0.01)) and until():
            return
        time.sleep(0.05)
    raise AssertionError("the live round did not finish")


def optimized_for(app, **params):
    """Whether the shown optimization was made with these parameters."""
    return lambda: (
        app.s.optimization is not None
        and all(getattr(app.s.optimization.problem.params, k) == v for k, v in params.items())
    )


def test_on_by_default_with_a_path_and_the_first_round_shows_a_decision(app):
    assert app.live.auto.value  # the bundled scenario has a reference path
    settle(app)
    s = app.s
    assert s.optimization is not None and s.shown == "optimized"
    assert s.run_note in ("auto · cold run, seed 0", "auto · warm start")
    assert f"({s.run_note})" in app.readout.state.content
    assert "Decision:" in app.readout.state.content
    assert "Yields to opponent" in app.readout.state.content
    # the settled run is never worse than pressing Optimize with the tab's settings
    cold = tv.optimize(s.scenario, **app.optimize.settings(), **s.changes)
    assert s.optimization.pso.best_value <= cold.pso.best_value + 1e-9
    # the strip: 12 values of w1, and what the decision does over them
    sw = app.live.sweep
    assert sw is not None and sw.name == "w1" and len(sw.values) == 12
    assert len(app.live.strip.data[0]) == 12 + 2  # + the cursor's two samples
    assert "Decision vs w1" in app.live.title.content
    assert "Settled on the" in app.live.status.content
    assert set(app.live.timings) == {"first", "warm", "cold", "sweep"}
    assert app.live.timings["first"] <= app.live.timings["warm"]


def test_a_weight_change_moves_the_decision_and_the_strip_sweeps_the_dragged_parameter(app):
    settle(app)
    app.params.w1.value = "100"  # its round is cancelled by the next change
    app.params.ttc.value = 1.0
    settle(app, optimized_for(app, w1=100.0, ttc_th=1.0))
    s = app.s
    assert s.optimization.problem.params.w1 == 100.0
    assert s.optimization.problem.params.ttc_th == 1.0
    assert s.decision.first == "ego"
    assert "Goes before opponent" in app.readout.state.content
    assert app.live.sweep.name == "ttc_th"  # the parameter changed last
    assert not s.stale_optimization()


def test_a_newer_change_cancels_the_round_in_flight(app):
    settle(app)
    app.params.w1.value = 5.0
    # the round for w1 = 5 is running: its warm best is shown, its cold run and sweep follow
    end = time.monotonic() + 60
    while not optimized_for(app, w1=5.0)() and time.monotonic() < end:
        time.sleep(0.005)
    assert optimized_for(app, w1=5.0)() and not app.live.idle.is_set()
    app.params.w1.value = 0.3
    settle(app, optimized_for(app, w1=0.3))
    assert app.s.optimization.problem.params.w1 == 0.3
    assert app.live.sweep.name == "w1"
    assert all(
        r.after.params.w1 == v
        for r, v in zip(app.live.sweep.results, app.live.sweep.values, strict=True)
    )


def test_switched_off_nothing_runs_and_the_stale_warning_says_press_optimize(app):
    settle(app)
    app.live.auto.value = False
    shown = app.s.optimization
    app.params.ttc.value = 2.5
    assert app.live.idle.is_set()  # nothing was queued: no round can run
    assert app.s.optimization is shown
    assert "press Optimize again" in app.optimize.stale.content
    assert "off" in app.live.status.content
    app.live.auto.value = True  # on again: it catches up with the change
    settle(app, optimized_for(app, ttc_th=2.5))
    assert app.s.optimization.problem.params.ttc_th == 2.5


def test_off_by_default_without_a_path(tmp_path, open_app):
    a = open_app(DATA / "straight_road.json", auto=None)
    assert a.s.scenario.path is None and not a.live.auto.value
    assert a.s.optimization is None


def test_the_strip_keeps_its_parameter_when_one_it_cannot_sweep_changes(app):
    settle(app)
    app.params.tau_long.value = 1.2
    settle(app, optimized_for(app, tau_long=1.2))
    assert app.live.sweep.name == "tau_long"
    app.params.samples.value = 32  # an integer of the geometry: nothing to sweep
    settle(app, optimized_for(app, samples=32))
    assert app.live.sweep.name == "tau_long"
    assert app.s.optimization.problem.params.samples == 32


def test_another_scenario_starts_a_new_round_and_forgets_the_strip(app):
    settle(app)
    app.scenario.scenario_dd.value = "left_turn_profiles"
    settle(
        app,
        lambda: (
            app.s.optimization is not None
            and app.s.optimization.scenario.name == "left_turn_profiles"
        ),
    )
    s = app.s
    assert s.scenario.name == "left_turn_profiles"
    assert s.optimization is not None
    assert s.optimization.scenario.name == "left_turn_profiles"
    assert app.live.sweep.results[0].after.scenario.name == "left_turn_profiles"


def test_a_scenario_that_cannot_be_planned_says_so_and_still_shows_each_change(tmp_path, open_app):
    import json

    from hand import agent

    t = [0.1 * k for k in range(31)]
    standing = agent("ego", t, [0.0] * 31, [0.0] * 31)  # no path, and no track to plan along
    other = agent("o", t, [-15 + 3 * v for v in t], [4.0] * 31)
    path = tmp_path / "standing.json"
    path.write_text(json.dumps({"name": "standing", "ego": "ego", "agents": [standing, other]}))
    a = open_app(path, auto=True)
    settle(a)
    assert "cannot re-optimize" in a.live.status.content and a.s.optimization is None
    before = a.readout.metrics.content
    a.params.ttc.value = 3.0
    settle(a)
    assert a.s.evaluation.params.ttc_th == 3.0
    assert a.readout.metrics.content != before  # the change reached the readout


def test_a_change_during_a_background_redraw_is_not_lost(app):
    """Muting the controls' callbacks while the session is synced to them holds
    only for the syncing thread: a user's change on another thread goes through."""
    import threading

    settle(app)
    inside, done = threading.Event(), threading.Event()

    def background():
        with app.muted():  # as a live round's redraw does
            inside.set()
            done.wait(5)

    thread = threading.Thread(target=background)
    thread.start()
    inside.wait(5)
    app.params.ttc.value = 2.0  # the user's change, meanwhile
    done.set()
    thread.join()
    assert app.s.params.ttc_th == 2.0
    settle(app, optimized_for(app, ttc_th=2.0))

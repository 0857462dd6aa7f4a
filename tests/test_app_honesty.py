"""The debugger driven from Python (no browser): what it shows never contradicts
what it has (a cancelled run, the strip's range, the switch's one rule, labels)."""

from types import SimpleNamespace

import pytest
import trajeval_viz.data
from shared_data import AV2_SCENARIO, needs_av2
from trajeval_viz_app import DebuggerApp, Session
from viser import UploadedFile

DATA = trajeval_viz.data.DATA_DIR


@pytest.fixture()
def app():
    a = DebuggerApp(
        Session.open(DATA / "intersection_yield.json"),
        host="127.0.0.1",
        port=0,
        auto_reoptimize=False,
    )
    yield a
    a.close()


def run(app, particles, iterations, cancel=False):
    panel = app.optimize
    panel.particles.value, panel.iterations.value = particles, iterations
    panel.on_run(None)
    if cancel:
        panel._cancel.set()
    panel._thread.join(timeout=120)
    return panel


def test_a_cancelled_run_does_not_replace_a_better_shown_plan(app):
    run(app, 20, 30)
    good = app.s.optimization
    panel = run(app, 4, 400, cancel=True)  # stopped at once: a worse plan
    assert panel.state == "cancelled"
    assert app.s.optimization is good and app.s.shown == "optimized"
    assert app.s.evaluation.q == pytest.approx(good.after.q)
    assert "worse than the shown plan's Q" in panel.status.content
    assert "which stays shown" in panel.status.content
    assert not panel.iter_slider.visible


@needs_av2
def test_an_upload_and_the_command_line_follow_one_rule_for_auto():
    """A recorded drive opens with its recorded track and auto off, however it is
    opened; a planning scenario (a reference path) with auto on."""
    cli = DebuggerApp(Session.open(AV2_SCENARIO), host="127.0.0.1", port=0)
    try:
        assert not cli.live.auto.value and cli.s.optimization is None
    finally:
        cli.close()
    a = DebuggerApp(Session.open(DATA / "intersection_yield.json"), host="127.0.0.1", port=0)
    try:
        assert a.live.auto.value  # the bundled scenario has a reference path
        a.live.wait(120)
        upload = UploadedFile(AV2_SCENARIO.name, AV2_SCENARIO.read_bytes())
        a.scenario.on_upload(SimpleNamespace(target=SimpleNamespace(value=upload), client=None))
        assert a.s.scenario.ego == cli.s.scenario.ego
        assert not a.live.auto.value and "off" in a.live.status.content
        a.live.wait(60)
        assert a.s.optimization is None and a.s.shown == "original"  # the recorded track
        a.scenario.scenario_dd.value = "intersection_yield"
        assert a.live.auto.value
    finally:
        a.close()

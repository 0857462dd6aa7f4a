"""The debugger driven from Python (no browser): what it shows never contradicts
what it has (a cancelled run, the strip's range, the switch's one rule, labels)."""

import pytest
import trajeval_viz.data
from trajeval_viz_app import DebuggerApp, Session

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

"""What a demanding reviewer reads on screen, driven from Python (no browser):
the closed-loop strip's marks and keys, the words of its staleness, and what
each decision on screen is judged against."""

import time
from types import SimpleNamespace

import numpy as np
import pytest
import trajeval_viz.data
from trajeval_viz_app import Session, replay_plots
from trajeval_viz_app.replays import track_name

from trajeval_viz.decision import Decision

DATA = trajeval_viz.data.DATA_DIR


def fake_replay(max_ints, exacts):
    """A replay of ticks 0.5 s apart whose decisions have these max Ints (paper
    method, and the exact ones where they disagree); the first yields, the rest go."""
    ticks = [
        SimpleNamespace(
            t=0.5 * i,
            arrival=10.0 + i,
            errors={},
            decision=Decision(
                wait_s=0.0,
                stop_s=0.0,
                arrival_s=10.0,
                other="7",
                first="7" if i == 0 else "ego",
                t_ego=5.0,
                t_other=4.0,
                max_int=m,
                exact_max_int=x,
            ),
        )
        for i, (m, x) in enumerate(zip(max_ints, exacts, strict=True))
    ]
    return SimpleNamespace(
        ticks=ticks, flips=lambda: [1], executed=SimpleNamespace(t=np.array([0.0, 5.0]))
    )


def test_the_strip_marks_every_overlapping_tick_in_a_row_of_its_own():
    """A red mark at each tick whose plan overlaps a prediction (as its decision
    says: exact where the methods disagree), in a row of its own below the
    who-goes-first row, not on the max Int line where a large overlap sat under
    that row's dots."""
    rp = fake_replay([4.9, 3.2, -0.3, -0.2, 0.1], [None, None, None, 0.05, -0.01])
    spec = replay_plots.decision_strip(rp, 0.0, {"7": (200, 100, 0)})
    labels = [s["label"] for s in spec["series"]]
    i = labels.index("overlap")
    assert spec["series"][i]["scale"] == "band"
    x = np.asarray(spec["data"][0], float)
    marks = np.asarray(spec["data"][i], float)
    marked = sorted({float(t) for t in x[np.isfinite(marks)]})
    assert marked == [0.0, 0.5, 1.5]  # 0.1 paper but -0.01 exact: the sentence says apart
    row = set(marks[np.isfinite(marks)])
    top = {
        float(v)
        for j, lab in enumerate(labels)
        if lab in ("ego", "7", "no crossing", "flip")
        for v in np.asarray(spec["data"][j], float)
        if np.isfinite(v)
    }
    assert len(row) == 1 and not row & top and max(row) < min(top)
    arrival, max_int = (spec["series"][labels.index(n)] for n in ("arrival", "max Int"))
    assert max_int.get("dash") and not arrival.get("dash")  # the two lines look different
    low, high = spec["scales"]["y"]["range"]
    assert (np.nanmax(np.asarray(spec["data"][1], float)) - low) / (high - low) < min(row)
    legend = replay_plots.strip_legend(rp, {"7": (200, 100, 0)})
    assert "dashed" in legend and "overlaps a prediction" in legend
    assert "arrival (left)" in legend and "vs predictions (right)" in legend


@pytest.fixture(scope="module")
def braking(open_module_app):
    app = open_module_app(DATA / "intersection_braking.json")
    app.closed_loop.run_btn.value = True  # a click: runs its callback
    end = time.monotonic() + 240
    while time.monotonic() < end and not (
        app.closed_loop.worker.wait(1.0) and app.closed_loop.state != "running"
    ):
        pass
    assert app.s.shown == track_name("cv", 0.5)
    return app


def test_each_decision_on_screen_says_what_it_is_judged_against(braking):
    """The Readout's decision of the executed track (vs the logged opponents) and
    the tab's decision of the tick in force (vs its predictions) can differ: each
    says which it is."""
    state = braking.readout.state.content
    assert "<b>Decision (vs the logged opponents):</b>" in state
    assert "<b>Decided vs its predictions</b>" in braking.closed_loop.now.content
    # its 'after 9.20 s' counts from the tick, its 't = 17.70 s' is scenario time: both said
    assert "(durations from the tick, t = on the scenario" in braking.closed_loop.now.content


def test_a_stale_replay_names_the_parameters_as_their_controls_do(braking):
    app = braking
    app.params.ttc.value = 2.0
    try:
        status, state = app.closed_loop.status.content, app.readout.state.content
        assert "TTC threshold 1.5 → 2" in status and "TTC threshold 1.5 → 2" in state
        assert "ttc_th" not in status and "ttc_th" not in state
    finally:
        app.params.ttc.value = 1.5
    assert "Stale" not in app.closed_loop.status.content


def test_the_sweep_verdict_agrees_with_its_red_marks():
    """The same decision at every value, but the zones overlap from w1 10 on: the
    verdict says both (it said only 'does not change' above red marks)."""
    from test_app_plots import _fake_sweep
    from trajeval_viz_app import plots

    values = np.geomspace(0.1, 100, 4)
    sw = _fake_sweep(values, ["o"] * 4, [18.0, 17.5, 17.0, 16.0], [1.0] * 4, [-0.5, -0.3, 0.2, 0.4])
    marks = plots.sweep_plot(sw, 1.0)["data"][5]
    assert np.isfinite(marks).sum() == 2  # red at 10 and 100
    legend = plots.sweep_legend(sw)
    assert "The decision is the same over w1 (time) in [0.1, 100]: yields to o" in legend
    assert "the zones overlap over w1 (time) [10, 100] (red dots)" in legend
    assert "does not change" not in legend
    apart = _fake_sweep(values, ["o"] * 4, [18.0] * 4, [1.0] * 4, [-0.5] * 4)
    assert "the zones stay apart at every value" in plots.sweep_legend(apart)
    split = _fake_sweep(values, ["o", "ego", "ego", "o"], [18.0] * 4, [1.0] * 4, [0.1, -1, -1, 2])
    verdict = plots.sweep_verdict(split)
    assert verdict.startswith("Flips between w1 0.1 and 1")
    assert verdict.endswith("the zones overlap over w1 (time) 0.1, 100 (red dots)")


def optimized_session() -> Session:
    """The bundled intersection with its default optimized plan shown (whose
    closest approach the paper method's D overstates by more than 2x)."""
    s = Session.open(DATA / "intersection_yield.json")
    s.set_optimization(trajeval_viz.optimize(s.scenario), "test")
    return s


def test_the_scene_draws_the_exact_gap_beside_the_papers_where_they_disagree(open_app):
    """Default scenario at its worst moment: the paper method's sampled D (0.33 m)
    is more than twice the exact gap there, so the scene draws the exact gap
    segment in its own colour, each labelled by name; with the exact method
    there is one gap, plainly 'D'."""
    from trajeval_viz_app.panels.scenario import scene_legend
    from trajeval_viz_app.scene import EXACT_GAP

    from trajeval_viz.palette import GAP, OPPONENTS, hex_color

    app = open_app(optimized_session())
    app.reload()
    app.readout.go_to(app.s.evaluation.worst.t_max_int)
    pr, k = app.s.evaluation.worst, app.s.time_index
    i = int(np.flatnonzero(pr.steps == k)[0])
    paper, exact = -float(pr.int[i]), -float(pr.exact.value[i])
    assert paper > 2 * exact > 0  # they disagree here by more than 2x
    handles = app.scene.handles
    segment = np.asarray(handles["gaps/exact"].points)[0][:, :2]
    expected = np.stack((pr.exact.n_v[i], pr.exact.n_o[i]))
    np.testing.assert_allclose(segment, expected, atol=1e-9)
    assert np.hypot(*(segment[1] - segment[0])) == pytest.approx(exact, abs=1e-6)
    assert handles["gaps/exact"].visible and handles["gaps/paper"].visible
    assert tuple(np.asarray(handles["gaps/exact"].colors).reshape(-1, 3)[0]) == EXACT_GAP != GAP
    assert EXACT_GAP not in OPPONENTS
    assert handles["gap_label"].text == f"paper D = {paper:.2f} m (opponent)"
    assert handles["exact_gap_label"].text == f"exact gap {exact:.2f} m (opponent)"
    assert handles["exact_gap_label"].visible
    assert hex_color(EXACT_GAP) in scene_legend() and "exact gap" in scene_legend()
    app.params.method.value = "exact"  # one method: one gap, no second segment
    assert not handles["gaps/exact"].visible and not handles["exact_gap_label"].visible
    assert handles["gap_label"].text.startswith("D = ")


def test_no_scene_handle_is_the_parent_of_another(open_app):
    """viser hides a node's children with it: the exact gap (shown where the paper
    method samples an overlap) must not sit under the paper's gap segments, which
    are hidden then; and removing a parent would remove its children twice."""
    names = sorted(open_app(optimized_session()).scene.handles)
    nested = [(a, b) for a in names for b in names if b.startswith(a + "/")]
    assert not nested


def test_the_explain_and_decision_lines_never_state_the_sampled_value_alone():
    """Where the methods disagree, the Explain line names both values, each
    named; the Decision line states no sampled gap as the truth."""
    s = optimized_session()
    worst = s.evaluation.worst
    assert worst.methods_disagree
    explain = s.evaluation.explain()
    assert "paper method's sampled D" in explain and "the exact gap is" in explain
    sentence = s.decision.sentence()
    assert f"{-worst.max_int:.3g} m" not in sentence and "apart" not in sentence


def test_a_scenario_without_opponents_says_so_in_the_state_line(open_app):
    app = open_app(DATA / "left_turn_profiles.json")
    assert not app.s.evaluation.pairs
    assert "vs no opponent<br>" in app.readout.state.content
    assert "all 0 opponents" not in app.readout.state.content


def test_an_exact_touch_beside_a_sampled_overlap_draws_no_segment_and_does_not_fail():
    """The paper method's sampled A > 0 where the exact zones just touch (exact
    Int 0, no closest points): they disagree in sign, but there is no exact gap
    segment to draw, and the scene must not fail on it (it did, in a live round)."""
    from trajeval_viz_app.scene import _exact_if_off

    nan = np.full((1, 2), np.nan)
    exact = SimpleNamespace(value=np.array([0.0]), n_v=nan, n_o=nan)
    pr = SimpleNamespace(
        interaction=SimpleNamespace(method="paper"), int=np.array([0.4]), exact=exact
    )
    assert _exact_if_off(pr, 0) == (0.0, None)  # off in sign, nothing to draw


def test_both_gap_labels_of_one_pair_show_at_the_readmes_camera(open_app, monkeypatch):
    """The README's picture (1400x900, the camera the browser reported): 'paper D =
    0.33 m' above its gap and 'worst: opponent' below left the exact gap's label no
    place whose leader crossed neither, and it was hidden beside its fuchsia segment."""
    app = open_app(optimized_session())
    app.reload()
    app.readout.go_to(app.s.evaluation.worst.t_max_int)
    x, y = app.scene.positions[app.s.ego][:2]
    camera = SimpleNamespace(
        image_height=900,
        image_width=552,
        position=(x + 4.0, y - 1.8, 51.0),
        look_at=(x + 4.0, y - 1.8, 0.0),
        up_direction=(0.0, 1.0, 0.0),
        fov=1.309,
        aspect=0.6133,
    )
    monkeypatch.setattr(app.server, "get_clients", lambda: {0: SimpleNamespace(camera=camera)})
    app.scene.place_labels()
    handles = app.scene.handles
    assert handles["gap_label"].text.startswith("paper D = ") and handles["gap_label"].visible
    assert handles["exact_gap_label"].text.startswith("exact gap ")
    assert handles["exact_gap_label"].visible

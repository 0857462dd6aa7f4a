"""The debugger's Closed loop tab (app/panels/closed_loop.py), driven from Python:
a replay in the background becomes a shown track, the scene draws the tick in
force, the strip and the error plot follow the time, a parameter change makes
the replay stale, a cancel stops it, and a refused ego is said."""

import html
import re
import time

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import AV2_SCENARIO, SHARED, WAYMO, needs_av2
from trajeval_viz_app.fmt import interaction, seconds
from trajeval_viz_app.replays import tick_at, track_name
from trajeval_viz_app.worker import STATES

import trajeval_viz as tv
from trajeval_viz.palette import OPPONENTS

DATA = trajeval_viz.data.DATA_DIR


def replayed(app, timeout=240.0) -> None:
    """Press Replay and wait for the tab to leave 'running'."""
    app.closed_loop.run_btn.value = True  # a click: runs its callback
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if app.closed_loop.worker.wait(1.0) and app.closed_loop.state != "running":
            return
    raise AssertionError("the replay did not finish")


@pytest.fixture(scope="module")
def braking(open_module_app):
    app = open_module_app(DATA / "intersection_braking.json")
    replayed(app)
    return app


def test_the_executed_track_is_shown_with_its_run_and_assumptions(braking):
    app, s = braking, braking.s
    name = track_name("cv", 0.5)
    assert app.closed_loop.state == "done" and s.shown == name
    rp = s.replays[name]
    assert name in app.readout.track.options and app.readout.track.value == name
    ego = s.evaluation  # the executed track evaluated against the logged opponents
    np.testing.assert_allclose(ego.t, rp.executed.t)
    assert ego.worst.max_int == pytest.approx(rp.evaluation.worst.max_int)
    state = app.readout.state.content
    assert name in state and "perfect tracking" in state and "non-reactive" in state
    assert f"{len(rp.ticks)} ticks" in app.closed_loop.status.content
    c = rp.comparison()  # the verdict beside the open-loop optimum's, outside the Summary
    assert (
        f"arrived at t = {seconds(c['closed_loop']['arrival'])} (open-loop optimum, whole log "
        "known: "
        f"{seconds(c['oracle']['arrival'])}); no contact at the samples"
        in app.closed_loop.status.content
    )
    summary = app.closed_loop.summary.content  # the core's words and the comparison
    assert html.escape(rp.describe()) in summary
    c = rp.comparison()
    for row in ("closed_loop", "oracle", "log"):
        arrival = c[row]["arrival"]
        assert (seconds(arrival) if arrival is not None else "not reached") in summary


def test_the_flip_is_named_and_jumping_moves_time_and_camera(braking):
    app, rp = braking, braking.closed_loop.replay
    (k,) = rp.flips()  # the braking opponent: yield first, then go
    flip = rp.ticks[k]
    (label,) = app.closed_loop.jump.options
    assert label == f"{flip.t:.1f} s → goes before opponent"
    app.readout.go_to(0.0)
    app.closed_loop.jump.value = label
    app.closed_loop._on_jump(None)
    assert app.s.time == pytest.approx(flip.t)
    assert tick_at(rp, app.s.time) is flip
    assert f"t = {flip.t:.1f} s ({k + 1} of {len(rp.ticks)})" in app.closed_loop.now.content
    assert flip.decision.sentence() in app.closed_loop.now.content


def test_jumping_to_a_flip_frames_the_relevant_part_of_its_plan(braking, monkeypatch):
    """Jump to flip frames the ego, the opponent and the tick's plan and
    prediction up to when both pass the crossing (at most FOCUS_MAX_S ahead),
    not only the ego and the opponent: a plan stretched 10x about its start (a
    plan far off the executed track) is framed as far as that, and the rest of
    it is not (the frame does not zoom out to all of a long plan)."""
    import dataclasses
    from types import SimpleNamespace

    from trajeval_viz_app import camera
    from trajeval_viz_app.replays import FOCUS_MAX_S, focus_points

    app, rp = braking, braking.closed_loop.replay
    flip = rp.ticks[rp.flips()[0]]
    d = flip.decision
    until = flip.t + min(max(d.t_ego, d.t_other) - flip.t, FOCUS_MAX_S)
    assert until == pytest.approx(flip.t + FOCUS_MAX_S)  # the opponent crosses later
    p = flip.plan
    far = dataclasses.replace(p, x=p.x[0] + 10 * (p.x - p.x[0]), y=p.y[0] + 10 * (p.y - p.y[0]))
    stretched = dataclasses.replace(flip, plan=far)
    cam = SimpleNamespace(
        aspect=0.61, fov=1.3, position=(0.0, 0.0, 1.0), look_at=(0.0, 0.0, 0.0),
        up_direction=(0.0, 1.0, 0.0), image_height=900,
    )  # fmt: skip
    client = SimpleNamespace(camera=cam, client_id=-1)
    monkeypatch.setattr(app.server, "get_clients", lambda: {-1: client})
    monkeypatch.setitem(app.closed_loop._jumps, "flip", stretched)
    app.closed_loop.jump.value = "flip"
    app.closed_loop._on_jump(None)
    lo, hi = camera.visible_box(cam)
    pred = flip.predictions[d.other]
    for track in (far, pred):
        k = track.t <= until + 1e-9
        xy = np.stack((track.x[k], track.y[k]), -1)
        assert ((xy >= lo) & (xy <= hi)).all(), (track.id, lo, hi)
    assert not ((np.stack((far.x, far.y), -1) >= lo) & (np.stack((far.x, far.y), -1) <= hi)).all()
    pts = focus_points(stretched)
    assert pts.shape[1] == 2 and (pts >= lo).all() and (pts <= hi).all()


def test_the_scene_draws_the_tick_in_force(braking):
    app, rp = braking, braking.closed_loop.replay
    handles = app.scene.handles
    app.readout.go_to(rp.ticks[0].t)
    plan = np.array(handles["closed_loop/plan"].points)
    assert handles["closed_loop/plan"].visible
    first = rp.ticks[0].plan
    assert np.hypot(plan[:, :, 0] - first.x[0], plan[:, :, 1] - first.y[0]).min() < 1e-4
    slot = OPPONENTS.index(app.s.colors["opponent"])
    pred = handles[f"closed_loop/prediction/{slot}"]
    real = handles[f"closed_loop/real/{slot}"]
    assert pred.visible and real.visible and handles["closed_loop/error"].visible
    p = rp.ticks[0].predictions["opponent"]  # its cv prediction reaches its end point
    assert np.hypot(*(np.array(pred.points)[:, :, :2] - [p.x[-1], p.y[-1]]).T).min() < 3.0
    before = np.array(pred.points)
    app.readout.go_to(rp.ticks[rp.flips()[0]].t)  # another tick: another prediction
    assert np.array(pred.points).shape != before.shape or np.abs(pred.points - before).max() > 1
    app.readout.go_to(rp.ticks[-1].t)  # the opponent has stopped: nothing to draw of it
    assert not pred.visible and handles["closed_loop/plan"].visible
    app.scenario.layers["closed_loop"].value = False  # the layer's checkbox hides it all
    assert not any(h.visible for name, h in handles.items() if name.startswith("closed_loop/"))
    app.scenario.layers["closed_loop"].value = True
    assert handles["closed_loop/plan"].visible


def test_the_strip_and_error_plot_cover_every_tick(braking):
    app, rp = braking, braking.closed_loop.replay
    n = len(rp.ticks)
    strip, errors = app.closed_loop.strip, app.closed_loop.errors
    assert len(strip.data[0]) == n + 2  # the ticks and the cursor's two samples
    assert len(errors.data[0]) == n + 2
    arrival = np.asarray(strip.data[1], float)
    known = [tk.arrival for tk in rp.ticks if tk.arrival is not None]
    assert np.nanmax(arrival) == pytest.approx(max(known))
    labels = [s["label"] for s in errors.series]
    assert "ADE opponent" in labels and "FDE opponent" in labels
    ade = rp.ticks[0].errors["opponent"].ade
    assert np.asarray(errors.data[labels.index("ADE opponent")], float)[0] == pytest.approx(ade)
    assert "top row, who goes first" in app.closed_loop.strip_legend.content


def test_saved_files_are_named_after_the_closed_loop_without_spaces(braking):
    assert braking.files._name().startswith("intersection_braking-closed_loop_cv_0.5_s_ticks-t")


def test_a_parameter_change_makes_the_replay_stale(braking):
    app = braking
    app.params.w1.value = 5.0
    try:
        assert "Stale" in app.closed_loop.status.content and "w1" in app.closed_loop.status.content
        assert "re-scored, not replayed" in app.readout.state.content
        # the Summary's Qs are the replay's, beside a Readout that re-scores: said
        assert "As replayed, under its own parameters (w1" in app.closed_loop.summary.content
        app.closed_loop.model.value = "ctrv: constant turn rate and speed"
    finally:
        app.params.w1.value = 1.0
    assert "Stale" not in app.closed_loop.status.content
    assert "As replayed" not in app.closed_loop.summary.content
    app.closed_loop.refresh()
    assert "closed loop (ctrv, 0.5 s ticks): press Replay" in app.closed_loop.status.content
    app.closed_loop.model.value = "cv: constant velocity"


@pytest.mark.parametrize("phase", ["ticking", "comparing", "drawing"])
def test_cancel_stops_a_replay_and_shows_nothing_new(open_app, monkeypatch, phase):
    """Cancel pressed while the replay ticks, while the oracle is optimized after
    the last tick, or while the ticks are drawn: the tab says cancelled, not
    running for ever, and nothing is shown. The press is made from inside the
    run, at the phase, so the test does not race a fast replay."""
    app = open_app(DATA / "intersection_yield.json")
    panel = app.closed_loop
    comparison = tv.Replay.comparison
    drawing = app.scene.tick_drawing

    def press() -> None:
        if panel.state == "running" and panel.run.cancelled < panel.run.generation:
            panel.on_cancel(None)

    if phase == "ticking":
        ui = app.yield_to_ui
        monkeypatch.setattr(app, "yield_to_ui", lambda *a: (press(), ui(*a)))
    elif phase == "comparing":
        monkeypatch.setattr(tv.Replay, "comparison", lambda rp: (press(), comparison(rp))[1])
    else:
        monkeypatch.setattr(app.scene, "tick_drawing", lambda *a: (press(), drawing(*a)))
    panel.on_run(None)
    assert panel.worker.wait(60)
    assert panel.state == "cancelled" and "nothing shown" in panel.status.content
    assert not panel.cancel_btn.visible and not panel.run_btn.disabled
    assert app.s.shown == "original" and not app.s.replays


def test_a_refused_tick_and_a_standing_ego_are_said(open_app):
    app = open_app(DATA / "intersection_yield.json")
    app.closed_loop.tick.value = 0.25  # not a whole number of dt = 0.1 s steps
    replayed(app, 30)
    assert app.closed_loop.state == "failed"
    assert "tick must be a whole number" in app.closed_loop.status.content
    assert app.s.shown == "original"
    # a tick chosen after the failure: what Replay will run now, the failure as history
    # (the status read 'Failed: Replay will run ...', in red)
    app.closed_loop.tick.value = 0.5
    status = app.closed_loop.status.content
    assert app.closed_loop.state == "idle" and "<b>Failed</b>" not in status
    assert "Replay will run closed loop (cv, 0.5 s ticks)" in status
    assert "The last replay failed: cannot replay: tick must be a whole number" in status


def test_a_chosen_prediction_or_tick_is_said_at_once(open_app):
    """Choosing a model or a tick says what Replay will run, and a refused tick
    why, before any press (they were said only at the next redraw); after a
    replay, that the controls ask for another one."""
    app = open_app(DATA / "intersection_braking.json")
    panel = app.closed_loop
    panel.tick.value = 0.25
    assert "tick must be a whole number of planning steps dt = 0.1 s" in panel.status.content
    panel.model.value = "oracle prediction: the real future (log)"
    words = html.escape(track_name("log", 0.25))
    assert f"Replay will run {words}" in panel.status.content
    panel.tick.value = 2.0
    assert "tick must be" not in panel.status.content
    replayed(app)
    assert panel.state == "done"
    panel.model.value = "cv: constant velocity"
    assert f"The controls ask for {html.escape(track_name('cv', 2.0))}" in panel.status.content


def test_a_tick_whose_plan_stops_short_says_so(open_app):
    """A 4 s horizon: no tick's plan reaches the goal; the tick in force says how
    far short it stops, where it said nothing of its arrival."""
    from trajeval_viz_app import Session

    sc = tv.load_scenario(DATA / "intersection_yield.json").with_params(horizon=4.0)
    session = Session(sc, sc.ego, None)
    session.recompute()
    app = open_app(session)
    app.closed_loop.tick.value = 1.0
    replayed(app, 60)
    rp = app.closed_loop.replay
    tk = tick_at(rp, app.s.time)
    assert tk.arrival is None and not rp.reached_goal
    assert (
        f"its plan stops {tk.optimization.shortfall:.1f} m short of its goal at "
        f"t = {tk.plan.t[-1]:.1f} s (the horizon)" in app.closed_loop.now.content
    )


@needs_av2
def test_argoverse_2_replays_against_its_many_opponents(open_app):
    app = open_app(AV2_SCENARIO)
    replayed(app)
    s, panel = app.s, app.closed_loop
    rp = panel.replay
    # its jerks make its Q (psi(C_longi) 1.357e4 against T 11.5): not the green of success
    o = rp.evaluation.objective
    assert float(o.longi_penalty + o.lat_penalty) > float(o.time_term + o.safety_term)
    assert panel.state == "unsafe" and s.shown == track_name("cv", 0.5)
    assert "; jerks beyond τ: the comfort penalties are " in panel.status.content
    assert len(s.evaluation.pairs) > 10  # the executed track against every logged opponent
    shown = [sr["label"] for sr in panel.errors.series if sr["label"].startswith("ADE ")]
    assert 1 <= len(shown) <= 4 and len(rp.flips()) == len(panel._jumps)
    tick = tick_at(rp, s.time)
    judged = tick.decision.other
    if judged is not None and judged in tick.predictions:  # its footprints are drawn
        slot = OPPONENTS.index(s.colors[judged])
        assert app.scene.handles[f"closed_loop/prediction/{slot}"].visible


TJUNCTION = SHARED / "commonroad" / "ZAM_Tjunction-1_97_T-1.xml"


@pytest.mark.shared_data(TJUNCTION, "CommonRoad ZAM_Tjunction")
def test_the_status_line_says_with_whom_the_contact_is_and_that_no_plan_caused_it(open_app):
    """ZAM_Tjunction's ego and 7 overlap at the logged start: the status line
    said only 'contact', as if the loop had driven into 7; it names whom, how
    deep and when, and that the overlap is there from the start (the Summary
    says the same at length)."""
    app = open_app(TJUNCTION)
    replayed(app, 120)
    rp, status = app.closed_loop.replay, app.closed_loop.status.content
    worst = rp.evaluation.worst
    assert rp.comparison()["closed_loop"]["contact"] and worst.t_max_int == rp.executed.t[0]
    assert (
        f"contact: overlaps 7 by {interaction(worst.max_int)} at t = "
        f"{seconds(worst.t_max_int)}, there from the logged start" in status
    )
    assert "they already overlap" in app.closed_loop.summary.content
    # done, on a track whose zones overlap: the orange of an unsafe result, not green
    assert app.closed_loop.state == "unsafe" and "<b>Done</b>: " in status
    assert f"background:{STATES['unsafe'][0]}" in status and STATES["done"][0] not in status


@pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")
def test_the_waymo_sdc_that_barely_moves_is_refused_in_one_sentence(open_app):
    app = open_app(WAYMO)
    replayed(app, 60)
    panel = app.closed_loop
    assert panel.state == "failed" and "cannot replay" in panel.status.content
    assert "nothing to" in panel.status.content  # the core's refusal, not a traceback
    assert "Traceback" not in panel.status.content and app.s.shown == "original"
    assert panel.now.content == "" and not app.scene.handles["closed_loop/plan"].visible


def test_the_oracle_is_named_so_and_a_replay_without_flip_goes_to_its_worst_moment(open_app):
    app = open_app(DATA / "intersection_yield.json")
    app.closed_loop.model.value = "oracle prediction: the real future (log)"
    replayed(app)
    s, panel = app.s, app.closed_loop
    assert s.shown == "closed loop (oracle prediction, 0.5 s ticks)"
    assert "an oracle prediction (the planner knew the real future)" in app.readout.state.content
    assert "0 by construction: an oracle prediction" in panel.error_legend.content
    # the baseline is the open-loop optimum: "oracle" names only the prediction
    bare = re.compile(r"\boracle\b(?! prediction)", re.I)
    words = [panel.status.content, panel.summary.content, app.readout.state.content]
    words += [panel.model.value, panel.now.content]
    assert not any(bare.findall(w) for w in words), words
    assert (
        "open-loop optimum" in panel.status.content and "open-loop optimum" in panel.summary.content
    )
    labels = [sr["label"] for sr in panel.errors.series]
    ade = np.asarray(panel.errors.data[labels.index("ADE opponent")], float)
    assert np.nanmax(np.abs(ade)) < 1e-9  # the logged future predicts itself
    assert not panel.replay.flips() and not panel.jump.visible
    assert "no flip" in panel.strip_legend.content
    assert s.time == pytest.approx(s.evaluation.worst.t_max_int)


def test_the_strip_axis_labels_fit_its_height():
    """The strip's rotated axis labels fit its 108 px (a 900 px window): at 1400x900
    'arrival t (s)' showed as 'arrival t (s', 12 of its 13 characters."""
    from trajeval_viz_app.panels.closed_loop import STRIP_HEIGHT
    from trajeval_viz_app.replay_plots import decision_strip

    assert STRIP_HEIGHT == 108
    labels = [a["label"] for a in decision_strip(None, 0.0, {})["axes"] if a.get("label")]
    assert labels and all(len(label) <= 11 for label in labels), labels


def test_a_replay_leaves_a_camera_that_follows_the_ego_following_it(open_app, monkeypatch):
    """With Follow ego on, the end of a replay moves the time to its flip but does
    not frame the flip (Jump to flip already did not): the camera was framed away
    from the ego while Follow ego still said it followed."""
    app = open_app(DATA / "intersection_braking.json")
    app.readout.set_following(True)
    framed = []
    monkeypatch.setattr(app, "frame_all_clients", lambda *a, **k: framed.append(a))
    replayed(app)
    rp = app.closed_loop.replay
    assert rp.flips() and app.s.time == pytest.approx(rp.ticks[rp.flips()[0]].t)
    assert framed == [] and app.shared.following


def test_a_no_contact_the_exact_zones_contradict_is_qualified(braking, monkeypatch):
    """Where the paper method's sampled D keeps the zones apart but the exact
    zones overlap, the status line says 'no contact ... by the paper method (the
    exact zones overlap by …)', as the Summary does, not a bare 'no contact'."""
    from trajeval_viz_app.panels.closed_loop import verdict

    from trajeval_viz.evaluation import PairResult

    rp = braking.closed_loop.replay
    assert "no contact at the samples" in verdict(rp) and "exact" not in verdict(rp)
    monkeypatch.setattr(PairResult, "methods_disagree", property(lambda self: True))
    monkeypatch.setattr(PairResult, "exact_max", property(lambda self: (0.5, 7.6)))
    assert verdict(rp).endswith(
        "no contact at the samples by the paper method (the exact zones overlap by "
        f"{interaction(0.5)} at t = {seconds(7.6)})"
    )
    assert "no contact by the paper method at the samples (the paper method's zones" in (
        rp.describe()
    )

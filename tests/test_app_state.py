"""The debugger driven from Python: GUI handle values set directly (their callbacks
run synchronously), no browser."""

import json
import time
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import trajeval_viz.data
from labels import placed
from shared_data import AV2_SCENARIO, WAYMO, needs_av2
from trajeval_viz_app import Session
from trajeval_viz_app.fmt import interaction, num
from trajeval_viz_app.scene import NEAREST_GAPS
from viser import UploadedFile

import trajeval_viz as tv
from trajeval_viz.palette import OPPONENTS, hex_color
from trajeval_viz.scenario import save_native

DATA = trajeval_viz.data.DATA_DIR


def max_int(app) -> float:
    return app.s.evaluation.worst.max_int


def test_parameter_change_recomputes_everything(app):
    before = max_int(app)
    before_md = app.readout.metrics.content
    app.params.ttc.value = 3.0
    assert app.s.params.ttc_th == 3.0
    assert max_int(app) > before
    assert app.readout.metrics.content != before_md
    assert interaction(max_int(app)) in app.readout.metrics.content
    app.params.method.value = "exact"
    assert app.s.params.method == "exact"
    assert app.readout.alternative.wait()  # the other method runs in the background
    assert "paper:" in app.readout.metrics.content  # both numbers shown when they differ
    app.params.beta_m.value = 2.0
    assert app.s.evaluation.params.beta.M == 2.0
    overlap = max_int(app)  # the paper's beta for an overlap: M exp(p A / M), M 2, p 5
    assert overlap > 0 and app.s.evaluation.c_safe == pytest.approx(2 * np.exp(2.5 * overlap))


def test_time_scrub_moves_the_zones(app):
    app.readout.slider.value = 0.0
    zones = app.scene.handles["zones/ego"]
    first = np.array(zones.points)
    app.readout.slider.value = 6.0
    assert app.s.time == pytest.approx(6.0)
    moved = np.array(zones.points)
    assert np.abs(moved - first).max() > 5
    boxes = app.scene.handles["agents"]
    i = app.scene.agent_ids.index("ego")
    ego = app.s.scenario.agent("ego")
    k = app.s.time_index
    np.testing.assert_allclose(boxes.batched_positions[i, :2], (ego.x[k], ego.y[k]), atol=1e-5)
    np.testing.assert_allclose(boxes.batched_scales[i], (ego.length, ego.width, 1.4), atol=1e-6)


def test_clicking_a_box_selects_its_agent(app):
    app.scene._clicked("opponent")
    assert app.scene.selected == "opponent"
    assert '<td class="k">selected</td>' in app.readout.metrics.content
    app.scene._clicked("opponent")  # a second click lets go
    assert app.scene.selected is None


def test_overlap_shows_polygon_and_gap_hides(app):
    app.readout.slider.value = app.s.evaluation.worst.t_max_int
    assert app.scene.handles["polygons"].visible
    assert not app.scene.handles["gap_label"].visible
    app.readout.slider.value = 0.0
    assert not app.scene.handles["polygons"].visible
    assert app.scene.handles["gap_label"].visible and "D = " in app.scene.handles["gap_label"].text


def test_bad_upload_is_an_error_notification_and_the_app_keeps_running(app, monkeypatch):
    seen = []
    monkeypatch.setattr(
        app, "notify", lambda title, body, color="blue", client=None: seen.append((title, body))
    )
    name = app.s.scenario.name
    event = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("bad.json", b"{nope")), client=None
    )
    app.guarded(app.scenario.on_upload)(event)
    assert seen and seen[0][0] == "Invalid input" and "malformed JSON" in seen[0][1]
    assert app.s.scenario.name == name
    event = SimpleNamespace(target=SimpleNamespace(value=UploadedFile("x.exe", b"MZ")), client=None)
    app.guarded(app.scenario.on_upload)(event)
    assert "unknown format" in seen[-1][1]
    big = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("big.json", b" " * (51 << 20))), client=None
    )
    app.guarded(app.scenario.on_upload)(big)
    assert "larger than 50 MB" in seen[-1][1]
    app.params.ttc.value = 2.0  # still serving
    assert app.s.params.ttc_th == 2.0


def test_upload_loads_a_scenario(app, tmp_path):
    content = (DATA / "straight_road.json").read_bytes()
    event = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("my road.json", content)), client=None
    )
    app.guarded(app.scenario.on_upload)(event)
    assert app.s.scenario.name == "straight_following_overtaking"
    assert any(o.startswith("leader · car") for o in app.scenario.opp_dd.options)


def test_session_round_trip(app):
    app.params.ttc.value = 2.5
    app.readout.slider.value = 4.0
    text = app.s.to_json()
    other = Session.open(DATA / "straight_road.json")
    other.load_json(text)
    assert other.scenario.name == "intersection_yield" and other.params.ttc_th == 2.5
    assert other.time == pytest.approx(4.0)
    with pytest.raises(tv.ScenarioError, match="not a trajeval-viz session"):
        other.load_json(json.dumps({"version": 99}))


def run_optimizer(app, particles=10, iterations=6, cancel=False, check_running=True):
    panel = app.optimize
    panel.particles.value, panel.iterations.value = particles, iterations
    panel.on_run(None)
    if check_running:  # (a run that fails at once may be over already)
        assert panel.state == "running" and panel.progress.animated and panel.cancel_btn.visible
    if cancel:
        panel.on_cancel(None)
    panel.run.wait(60)
    return panel


def test_optimize_in_background(app):
    panel = run_optimizer(app)
    opt = app.s.optimization
    assert opt is not None and panel.state == "done"
    assert panel.iter_slider.visible and panel.iter_slider.max == len(opt.history) - 1
    assert panel.progress.value == 100.0 and not panel.progress.animated
    assert "Done" in panel.status.content and not panel.cancel_btn.visible
    labels = [s["label"] for s in panel.conv_plot.series]  # best Q, its four terms, the cursor
    assert labels == [
        "iteration",
        "log10 best Q",
        "w1·T_global",
        "w2·C_safe",
        "ψ(C_longi)",
        "ψ(C_lat)",
        "selected",
    ]
    assert len(panel.conv_plot.data) == len(labels)
    for row in ("T_global", "max Int", "C_longi (m/s³)", "min speed"):
        assert f"<td class='k'>{row}</td>" in panel.result.content
    assert "optimized" in app.compare.table.content
    panel.iter_slider.value = 0
    assert "Iteration 0" in panel.conv_legend.content
    cursor = panel.conv_plot.data[-1]
    assert np.nanmin(cursor) < np.nanmax(cursor) and panel.conv_plot.data[0][0] == 0.0
    # the shown track is the optimized one, says so, and the slider spans it
    assert app.s.shown == "optimized" and app.readout.track.value == "optimized"
    assert "optimized</span> track" in app.readout.state.content
    assert app.readout.slider.max >= opt.track.t[-1] - 1e-9
    app.readout.track.value = "original"
    assert app.s.shown == "original"
    assert app.readout.slider.max == pytest.approx(app.s.scenario.agent("ego").t[-1])
    assert app.scene.handles["trajectories/other"].visible  # the optimized one, as a ghost


def test_a_run_goes_stale_when_the_parameters_change(app):
    run_optimizer(app)
    assert not app.optimize.stale.content and "optimized for other" not in app.readout.state.content
    app.params.ttc.value = 3.0
    # the parameters in effect: the warning names them (no 'changed:' line saying it again)
    assert "changed: " not in app.readout.state.content
    assert "optimized for other parameters (TTC threshold 1.5 → 3)" in app.readout.state.content
    assert "Stale" in app.optimize.stale.content
    app.params.ttc.value = 1.5
    assert not app.optimize.stale.content


def test_a_new_run_clears_the_last_results_and_a_cancelled_run_says_so(app):
    panel = run_optimizer(app)
    assert panel.iter_slider.visible and panel.result.content
    panel = run_optimizer(app, particles=10, iterations=400, cancel=True)
    assert panel.state == "cancelled" and "Cancelled" in panel.status.content
    assert "stopped at iteration" in panel.status.content and not panel.progress.animated
    assert panel.progress.value < 100.0
    panel.particles.value = 4
    panel.on_run(None)  # a new run: the old table and slider go at once
    assert not panel.iter_slider.visible and panel.result.content == ""
    panel.run.wait(60)


def test_a_failed_run_is_shown_as_failed(app, monkeypatch):
    def boom(*_a, **_k):
        raise RuntimeError("no path")

    monkeypatch.setattr(tv, "optimize", boom)
    panel = run_optimizer(app, check_running=False)
    assert panel.state == "failed" and "RuntimeError: no path" in panel.status.content
    assert not panel.progress.animated and not panel.cancel_btn.visible


def test_optimize_warns_when_the_goal_is_out_of_reach(tmp_path, open_app):
    short = tv.load_scenario(DATA / "intersection_yield.json").with_params(horizon=3.0)
    save_native(short, tmp_path / "short.json")
    a = open_app(tmp_path / "short.json")
    run_optimizer(a, particles=4, iterations=2)
    assert "the optimized track does not reach the goal" in a.optimize.result.content


def test_opponent_colours_are_stable_across_parameter_changes(app):
    def stroke():
        ids = set(app.s.scenario.ids)
        return {s["label"]: s["stroke"] for s in app.readout.int_plot.series if s["label"] in ids}

    before = stroke()
    assert before == {"opponent": "#ea8a00"}  # the palette's first colour
    app.params.ttc.value = 3.0
    app.params.method.value = "exact"
    assert stroke() == before and app.s.colors == {"opponent": (234, 138, 0)}


def test_focus_worst_and_jumps_move_the_time(app):
    app.readout.slider.value = 0.0
    app.readout.camera.value = "Focus worst"
    app.readout.focus_worst()
    assert app.s.time == pytest.approx(app.s.evaluation.worst.t_max_int)
    first = next(m for m in app.s.moments if m.key == "first_overlap")
    label = next(k for k in app.readout.jump.options if k.startswith("1st overlap"))
    app.readout.jump.value = label
    app.readout._on_jump(None)
    assert app.s.time == pytest.approx(first.t, abs=0.051)
    assert app.scene.handles["labels/first_overlap"].visible


def test_session_opens_at_the_worst_moment():
    s = Session.open(DATA / "intersection_yield.json")
    assert s.time == pytest.approx(s.evaluation.worst.t_max_int)


def test_planner_outputs_are_kept_apart_and_checked_against_the_scenario(app):
    own = tv.load_scenario(DATA / "intersection_yield.json")
    assert app.s.add_upload("plan", own) == ("plan", None)  # starts where the ego is
    key, warning = app.s.add_upload("plan", tv.load_scenario(DATA / "straight_road.json"))
    assert key == "plan (2)" and set(app.s.uploads) == {"plan", "plan (2)"}
    assert "m from the ego's position at t = 0.00 s: is it for this scenario?" in warning
    ego = own.agent(own.ego)
    late = own.with_ego_track(replace(ego, t=ego.t + 100.0))
    assert (
        "starts at t = 100.00 s, outside the ego's 0.00-13.25 s" in app.s.add_upload("x", late)[1]
    )
    assert {"uploaded plan", "uploaded plan (2)", "uploaded x"} <= set(app.s.candidates())


def test_compare_lists_every_candidate(open_app):
    a = open_app(DATA / "left_turn_profiles.json")
    for name in ("original (balanced)", "conservative", "assertive"):
        assert name in a.compare.table.content
    for key, extra in (("speed", 1), ("int", 1), ("j_long", 3), ("j_lat", 3)):
        assert len(a.compare.plots[key].data) == 1 + 3 + extra  # + cursor (and ±τ)
    labels = [s["label"] for s in a.compare.plots["j_long"].series]
    assert labels[1:4] == ["original (balanced)", "conservative", "assertive"]
    strokes = {s["stroke"] for s in a.compare.plots["j_long"].series[2:4]}
    assert not strokes & {hex_color(c) for c in OPPONENTS}  # candidates never in opponent colours


def test_layers_toggle(app):
    app.scenario.layers["zones"].value = False
    assert not app.scene.handles["zones/ego"].visible
    app.scenario.layers["zones"].value = True
    assert app.scene.handles["zones/ego"].visible
    app.scenario.layers["ghosts"].value = True
    assert app.scene.handles["ghosts"].visible


def test_playback_advances_time(app):
    app.readout.slider.value = 0.0
    app.scenario.speed.value = "4x"
    app.readout.playing = True
    deadline = time.monotonic() + 10
    while app.s.time_index < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    app.readout.playing = False
    assert app.s.time_index >= 3


def test_cli_app_opens_at_an_interaction(monkeypatch):
    """The command `trajeval-viz top` prints: ego, one opponent, a time. The app it
    starts (the real start, in this process, on a free port) shows that ego against
    that opponent only, at that time."""
    import trajeval_viz_app

    from trajeval_viz.cli import main

    opened = []

    def serve_once(path, host, port, **options):
        opened.append(trajeval_viz_app.start(path, host, 0, **options))

    monkeypatch.setattr(trajeval_viz_app, "run", serve_once)
    argv = ["app", str(DATA / "straight_road.json"), "--ego", "overtaker", "--against", "leader"]
    assert main(argv + ["--time", "9", "--port", "0"]) == 0
    (app,) = opened
    try:
        assert app.s.ego == "overtaker" and app.s.opponents == ["leader"]
        assert [p.other for p in app.s.evaluation.pairs] == ["leader"]
        assert app.s.time == pytest.approx(9.0, abs=1e-9) and app.readout.slider.value == 9.0
        assert app.scenario.ego_dd.value == "overtaker"
        assert app.scenario.opp_dd.value.startswith("leader · ")
    finally:
        app.close()


def test_cli_app_serves_and_refuses_a_bad_ego():
    """A real process: it prints its URL within 30 s (enforced: the output is read on
    a thread), and the URL serves the page."""
    import queue
    import subprocess
    import sys
    import threading
    import urllib.request

    proc = subprocess.Popen(
        [sys.executable, "-m", "trajeval_viz", "app", str(DATA / "straight_road.json")]
        + ["--ego", "ego", "--against", "leader", "--time", "9", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    try:
        deadline, line = time.monotonic() + 30, ""
        while "debugger on" not in line:
            left = deadline - time.monotonic()
            assert left > 0, "no URL within 30 s"
            try:
                line = lines.get(timeout=left)
            except queue.Empty:
                pytest.fail("no URL within 30 s")
        assert "debugger on http://127.0.0.1:" in line
        url = line.split("debugger on ")[1].split()[0]
        page = urllib.request.urlopen(url, timeout=10)
        assert page.status == 200 and b"<html" in page.read().lower()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    bad = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "app", "--ego", "nobody"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and "unknown agent id 'nobody'" in bad.stderr


def test_session_open_with_opponent_and_time():
    s = Session.open(DATA / "straight_road.json", ego="ego", against="leader", time=9.0)
    assert [p.other for p in s.evaluation.pairs] == ["leader"]
    assert s.time == pytest.approx(9.0)


def test_compare_follows_parameter_changes_in_the_background(app):
    before = app.compare.table.content
    app.params.ttc.value = 0.5  # smaller zones: the pair no longer overlaps, Q drops by 1e11
    deadline = time.monotonic() + 10
    while app.compare.table.content == before and time.monotonic() < deadline:
        time.sleep(0.05)
    ev = app.s.evaluation
    assert ev.worst.max_int < 0
    assert f"<td class='v'>{interaction(ev.worst.max_int)}</td>" in app.compare.table.content
    assert f"<td class='v'>{num(ev.q)}</td>" in app.compare.table.content


def test_save_rrd_and_session_downloads(app, tmp_path):
    import subprocess

    got = {}
    client = SimpleNamespace(send_file_download=lambda name, data: got.__setitem__(name, data))
    app.files.on_save_rrd(SimpleNamespace(client=client))
    ((name, data),) = got.items()
    assert name == "intersection_yield.rrd"
    path = tmp_path / name
    path.write_bytes(data)
    from test_recording import rerun_command

    out = subprocess.run(
        rerun_command() + ["rrd", "verify", str(path)], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    got.clear()
    app.params.ttc.value = 2.2
    app.files.on_save_session(SimpleNamespace(client=client))
    ((name, data),) = got.items()
    assert name.endswith(".session.json")
    restored = Session.open(DATA / "straight_road.json")
    restored.load_json(data.decode())
    assert restored.params.ttc_th == 2.2 and restored.scenario.name == "intersection_yield"


@needs_av2
def test_a_busy_scene_draws_gap_segments_to_the_nearest_opponents_only(open_app):
    a = open_app(AV2_SCENARIO)
    a.readout.slider.value = 5.0
    ev, k = a.s.evaluation, a.s.time_index
    separated = [p for p in ev.pairs if k in p.steps and not p.overlap[list(p.steps).index(k)]]
    assert len(separated) > 10  # dozens of opponents in view
    gaps = a.scene.handles["gaps/paper"].points  # (segments, 2, 3): one segment per gap
    assert len(gaps) == NEAREST_GAPS
    nearest = min(p.interaction.distance[list(p.steps).index(k)] for p in separated)
    assert a.scene.handles["gap_label"].text.startswith(f"D = {nearest:.2f} m")
    # the label sits beside its segment: its anchor points away from the line
    seg = gaps[0][:, :2]
    along = seg[1] - seg[0]
    pos = np.array(a.scene.handles["gap_label"].position[:2]) - seg.mean(axis=0)
    assert abs(np.dot(pos, along)) < 1e-3 * np.hypot(*pos) * np.hypot(*along)
    assert np.hypot(*pos) > 0.2
    # a recorded human drive: the explanation warns that its jerks are noise
    assert "noise" in a.readout.explain.content and "savgol" in a.readout.explain.content


@needs_av2
def test_several_opponents_from_the_command_line_are_one_choice(open_app):
    s = Session.open(AV2_SCENARIO, against=["139509", "139417"])
    assert [p.other for p in s.evaluation.pairs] == ["139509", "139417"]
    a = open_app(s)
    assert a.scenario.opp_dd.value == "2 chosen: 139509, 139417"
    a.scenario.opp_dd.value = next(o for o in a.scenario.opp_dd.options if o.startswith("1395"))
    assert len(a.s.opponents) == 1


def test_a_taken_port_is_refused_not_moved():
    import socket

    from trajeval_viz_app import start

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(OSError, match=f"port {port} is in use"):
            start(DATA / "intersection_yield.json", "127.0.0.1", port)


def test_a_deeply_nested_session_is_a_clear_error():
    s = Session.open(DATA / "straight_road.json")
    with pytest.raises(tv.ScenarioError, match="nested too deeply"):
        s.load_json("[" * 100_000 + "]" * 100_000, "deep.json")


def test_labels_never_cover_each_other_nor_what_they_explain(app, monkeypatch):
    """At the worst moment the gap label, the ego's and the worst opponent's id
    labels are placed clear of the gap segment, of both boxes and of each other;
    where there is no room the less important one is hidden."""
    from trajeval_viz_app.scene import LABEL_PRIORITY, _overlaps, _text_box

    camera = SimpleNamespace(
        image_height=900, position=(0.0, 0.0, 60.0), look_at=(0.0, 0.0, 0.0), fov=1.3, aspect=1.0
    )
    monkeypatch.setattr(app.server, "get_clients", lambda: {0: SimpleNamespace(camera=camera)})
    scene = app.scene
    labelled = 0
    for t in (app.s.evaluation.worst.t_max_int, 5.0, 7.0, 8.0, 12.0):
        app.readout.go_to(t)
        scene.update(app.s)  # (go_to to the time shown already draws nothing)
        mpp = 2 * 60.0 * np.tan(1.3 / 2) / 900
        shown = [scene.handles[n] for n in LABEL_PRIORITY if scene.handles[n].visible]
        assert scene.handles["labels/ego"] in shown
        labelled += scene.handles["gap_label"] in shown
        texts = [_text_box(label, mpp) for label in shown]
        for box in texts:
            assert not any(_overlaps(box, p) for p in scene._protected)
        for i, a in enumerate(texts):
            assert not any(_overlaps(a, b) for b in texts[i + 1 :])
    assert labelled >= 3  # the zones apart: the gap labelled
    worst, ego = scene.handles["labels/worst"], scene.handles["labels/ego"]
    scene._protected = [(-1e4, -1e4, 1e4, 1e4)]  # no room anywhere: both hidden
    scene.place_labels()
    assert not worst.visible and not ego.visible
    scene._protected = []  # room again (the camera moved): shown again
    scene.place_labels()
    assert worst.visible and ego.visible


@pytest.mark.parametrize("path", [None, pytest.param(AV2_SCENARIO, marks=needs_av2)])
def test_a_label_moved_away_from_what_it_names_has_a_leader_line_to_it(open_app, monkeypatch, path):
    """AV2's sub-metre gap segment sits among boxes, its label up to 70 px away: a
    thin leader line runs from what each label names (the gap's middle, the box's
    rear) to the label, across no other gap segment and no other label."""
    from trajeval_viz_app.scene import LABEL_CLEARANCE_PX, LABEL_PRIORITY, LEADER_PX, _text_box

    app = open_app(path)
    scene = app.scene
    x, y, _ = scene.positions[app.s.ego]
    camera = SimpleNamespace(
        image_height=900, position=(x, y, 40.0), look_at=(x, y, 0.0), fov=1.3, aspect=1.0
    )
    monkeypatch.setattr(app.server, "get_clients", lambda: {0: SimpleNamespace(camera=camera)})
    scene.place_labels()
    mpp = 2 * 40.0 * np.tan(1.3 / 2) / 900
    leaders = scene.handles["labels/leaders"]
    segments = np.asarray(leaders.points)[:, :, :2] if leaders.visible else np.zeros((0, 2, 2))
    far = 0
    for name, label, home, box in placed(scene, mpp):
        end = np.clip(home, box[:2], box[2:])
        if np.hypot(*(end - home)) <= LEADER_PX * mpp:
            continue
        far += 1
        drawn = [g for g in segments if np.allclose(g[0], home) and np.allclose(g[1], end)]
        assert drawn, f"{label.text}: {np.hypot(*(end - home)) / mpp:.0f} px away, no leader"
        f = np.linspace(0.0, 1.0, 30)[:, None]
        points = home + f * (end - home)
        near = 3 * LABEL_CLEARANCE_PX / 2 * mpp  # where it leaves what it names
        points = points[np.hypot(*(points - home).T) > near]
        others = [
            _text_box(scene.handles[n], mpp)
            for n in LABEL_PRIORITY
            if n != name and scene.handles[n].visible
        ]
        named = scene._named.get(name, [])  # what it names: its box, its gap's pieces
        # (it may cross a box where every place with a leader clear of boxes was taken)
        for b in [b for b in scene._pieces if b not in named] + others:
            inside = (points[:, 0] > b[0]) & (points[:, 0] < b[2])
            inside &= (points[:, 1] > b[1]) & (points[:, 1] < b[3])
            assert not inside.any(), f"{label.text}'s leader crosses {b}"
    assert far >= 1 and len(segments) == far


def test_no_label_covers_the_overlap_area_it_explains(app, monkeypatch):
    """The default at its worst moment, as it opens at 1400x900: the 'ego' label
    sat on the red overlap area of the two zones."""
    from trajeval_viz_app.scene import LABEL_PRIORITY, _overlaps, _text_box

    from trajeval_viz.drawing import step_zones

    scene, s = app.scene, app.s
    zones = step_zones(s.evaluation.pairs, s.time_index, s.colors)
    assert zones.polygons  # the zones overlap now
    areas = [(*p.min(axis=0), *p.max(axis=0)) for p in zones.polygons]
    for height in (20.0, 30.0, 45.0):  # close to far
        x, y, _ = scene.positions[s.ego]
        camera = SimpleNamespace(
            image_height=842, position=(x, y, height), look_at=(x, y, 0.0), fov=1.3, aspect=0.6
        )
        monkeypatch.setattr(
            app.server, "get_clients", lambda c=camera: {0: SimpleNamespace(camera=c)}
        )
        scene.place_labels()
        mpp = 2 * height * np.tan(1.3 / 2) / 842
        for name in LABEL_PRIORITY:
            label = scene.handles[name]
            if label.visible:
                box = _text_box(label, mpp)
                assert not any(_overlaps(box, a) for a in areas), (label.text, height)


@pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")
def test_the_gap_label_is_placed_further_out_rather_than_hidden(open_app, monkeypatch):
    """Waymo at 1920x1080 (the camera the browser reported): the 0.27 m gap between
    the ego and 1584 had no free place within 70 px, and its label was hidden."""
    app = open_app(WAYMO)
    camera = SimpleNamespace(
        image_height=1080,
        image_width=1072,
        position=(-7784.4, -6683.4, 29.5),
        look_at=(-7784.4, -6683.4, 0.0),
        up_direction=(0.0, 1.0, 0.0),
        fov=1.309,
        aspect=0.9926,
    )
    monkeypatch.setattr(app.server, "get_clients", lambda: {0: SimpleNamespace(camera=camera)})
    app.scene.place_labels()
    label = app.scene.handles["gap_label"]
    assert label.text == "D = 0.27 m (1584)" and label.visible


@pytest.fixture()
def hand_app(tmp_path, open_app):
    """The hand-computed scenario of tests/hand.py: ego a; b 1.0 m from a and 3.4 m
    from c; c 7.6 m from a (exact method)."""
    from hand import side_by_side, write

    return open_app(write(tmp_path, side_by_side()))


def beta_gap(gap: float, M: float = 1.0, p: float = 5.0, alpha: float = 0.5) -> float:
    """The paper's beta for Int = -gap <= 0."""
    return M * (1 + p * gap / (M * alpha)) ** -alpha


def test_the_ego_dropdown_evaluates_the_chosen_ego(hand_app):
    app = hand_app
    assert app.s.ego == "a" and tuple(app.scenario.ego_dd.options) == ("a", "b", "c", "d")
    app.scenario.ego_dd.value = "b"
    ev = app.s.evaluation
    assert app.s.ego == ev.ego == "b" and {p.other for p in ev.pairs} == {"a", "c", "d"}
    assert ev.pair("a").max_int == pytest.approx(-1.0, abs=1e-9)
    assert ev.pair("c").max_int == pytest.approx(-3.4, abs=1e-9)
    assert ev.c_safe == pytest.approx(beta_gap(1.0), rel=1e-9)
    assert 'ego <b><span title="b">b</span></b> vs all 3 opponents' in app.readout.state.content
    assert not any(o.startswith("b · ") for o in app.scenario.opp_dd.options)  # not its own
    assert any(o.startswith("a · car") for o in app.scenario.opp_dd.options)


def test_the_opponent_dropdown_restricts_the_pairs(hand_app):
    app = hand_app
    (label,) = [o for o in app.scenario.opp_dd.options if o.startswith("c · ")]
    app.scenario.opp_dd.value = label
    ev = app.s.evaluation
    assert app.s.opponents == ["c"] and [p.other for p in ev.pairs] == ["c"]
    assert ev.worst.max_int == pytest.approx(-7.6, abs=1e-9)  # a to c, not a to b
    assert ev.c_safe == pytest.approx(beta_gap(7.6), rel=1e-9)
    app.scenario.opp_dd.value = app.scenario.opp_dd.options[0]  # all opponents again
    assert app.s.opponents is None and {p.other for p in app.s.evaluation.pairs} == set("bcd")
    assert app.s.evaluation.worst.max_int == pytest.approx(-1.0, abs=1e-9)


def test_load_session_restores_scenario_ego_opponents_parameters_and_time(app):
    """A session file (the documented fields) uploaded on the Files tab: d_safe 0.3
    gives ry 1.2 (a) and 1.4 (b), so b is 4 - 2.6 = 1.4 m from a."""
    from hand import side_by_side
    from trajeval_viz_app.session import SESSION_VERSION

    text = json.dumps(
        {
            "version": SESSION_VERSION,
            "scenario": side_by_side(),
            "ego": "b",
            "opponents": ["a"],
            "params": {"d_safe": 0.3},
            "time": 2.0,
        }
    )
    event = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("mine.session.json", text.encode())), client=None
    )
    app.guarded(app.files._on_load_session)(event)
    s = app.s
    assert s.scenario.name == "hand" and s.ego == "b" and s.opponents == ["a"]
    assert s.params.d_safe == 0.3 and app.params.d_safe.value == "0.3"
    assert app.scenario.ego_dd.value == "b" and app.scenario.scenario_dd.value == "hand"
    assert [p.other for p in s.evaluation.pairs] == ["a"]
    assert s.evaluation.worst.max_int == pytest.approx(-1.4, abs=1e-9)
    assert s.time == pytest.approx(2.0)


def test_a_planner_output_upload_is_compared_against_the_same_opponents(hand_app, monkeypatch):
    """A planner's ego track 0.5 m to the left of a's: 4 - 0.5 - 3.0 = 0.5 m from b,
    10 - 0.5 - 2.4 = 7.1 m from c; it starts 0.5 m from the ego (within 2 m: no
    warning)."""
    import numpy as np
    from hand import T_HAND, agent

    app = hand_app
    seen = []
    monkeypatch.setattr(
        app, "notify", lambda title, body, color="blue", client=None: seen.append((title, body))
    )
    t = T_HAND
    plan = {
        "name": "planner",
        "ego": "mine",
        "agents": [{**agent("mine", t, 5 * t, 0 * t + 0.5), "length": 4.0, "width": 1.8}],
    }
    event = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("plan.json", json.dumps(plan).encode())),
        client=None,
    )
    app.guarded(app.compare._on_upload_track)(event)
    assert seen == [("Candidate added", "plan: ego track mine")]
    ev = app.s.candidates()["uploaded plan"]
    assert ev.ego == "a" and {p.other for p in ev.pairs} == set("bcd")
    np.testing.assert_allclose(ev.pair("b").int, -0.5, atol=1e-9)
    np.testing.assert_allclose(ev.pair("c").int, -7.1, atol=1e-9)
    assert "uploaded plan" in app.compare.table.content
    assert app.s.evaluation.worst.max_int == pytest.approx(-1.0, abs=1e-9)  # the original


def test_plots_grow_in_a_tall_window(app):
    app.readout.fit_height(900)
    short = app.readout.int_plot.height, app.readout.jerk_plot.height
    app.readout.fit_height(1080)
    assert app.readout.int_plot.height > short[0] and app.readout.jerk_plot.height > short[1]


def test_the_state_lines_time_never_breaks_between_number_and_unit(app):
    """intersection_yield's optimized track at 1400x900 wrapped the state line as
    't = 9.10' and, alone on the next line, 's'."""
    app.readout.go_to(9.1)
    state = app.readout.state.content
    assert "<b>t&nbsp;=&nbsp;9.10&nbsp;s</b>" in state and "t = 9.10 s" not in state


def test_the_decisions_times_never_break_between_their_words():
    """AV2's decision wrapped '... apart at t' / '= 9.80 s)' at 1400x900."""
    from trajeval_viz_app.fmt import unbroken_times

    text = unbroken_times("apart at t = 9.80 s): ends at t = 10.90 s; at = 3 s")
    assert (
        text == "apart at t&nbsp;=&nbsp;9.80&nbsp;s): ends at t&nbsp;=&nbsp;10.90&nbsp;s; at = 3 s"
    )


def test_the_state_lines_decision_has_its_times_unbroken(app):
    state = app.readout.state.content
    assert "record ends at t&nbsp;=&nbsp;" in state and "t = " not in state

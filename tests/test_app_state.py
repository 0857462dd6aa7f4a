"""The debugger driven from Python: GUI handle values set directly (their callbacks
run synchronously), no browser."""

import json
import time
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import AV2_SCENARIO, needs_av2
from trajeval_viz_app import DebuggerApp, Session
from trajeval_viz_app.scene import NEAREST_GAPS
from viser import UploadedFile

import trajeval_viz as tv
from trajeval_viz.scenario import save_native

DATA = trajeval_viz.data.DATA_DIR


@pytest.fixture()
def app():
    a = DebuggerApp(Session.open(DATA / "intersection_yield.json"), host="127.0.0.1", port=0)
    yield a
    a.close()


def max_int(app) -> float:
    return app.s.evaluation.worst.max_int


def test_parameter_change_recomputes_everything(app):
    before = max_int(app)
    before_md = app.metrics.content
    app.ttc.value = 3.0
    assert app.s.params.ttc_th == 3.0
    assert max_int(app) > before
    assert app.metrics.content != before_md and f"{max_int(app):.3f}" in app.metrics.content
    app.method.value = "exact"
    assert app.s.params.method == "exact"
    assert "paper:" in app.metrics.content  # both numbers shown when they differ
    app.beta_m.value = 2.0
    assert app.s.evaluation.params.beta.M == 2.0
    assert app.s.evaluation.c_safe == pytest.approx(float(tv.beta(max_int(app), 2.0, 5.0, 0.5)))


def test_time_scrub_moves_the_zones(app):
    zones = app.scene.handles["zones/ego"]
    first = np.array(zones.points)
    app.time_slider.value = 6.0
    assert app.s.time == pytest.approx(6.0)
    moved = np.array(zones.points)
    assert np.abs(moved - first).max() > 5
    box = app.scene.boxes["ego"]
    ego = app.s.scenario.agent("ego")
    k = app.s.time_index
    np.testing.assert_allclose(box.position[:2], (ego.x[k], ego.y[k]), atol=1e-6)


def test_overlap_shows_polygon_and_gap_hides(app):
    app.time_slider.value = app.s.evaluation.worst.t_max_int
    assert app.scene.handles["polygons"].visible
    assert not app.scene.handles["gap_label"].visible
    app.time_slider.value = 0.0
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
    app.guarded(app._on_upload)(event)
    assert seen and seen[0][0] == "Invalid input" and "malformed JSON" in seen[0][1]
    assert app.s.scenario.name == name
    event = SimpleNamespace(target=SimpleNamespace(value=UploadedFile("x.exe", b"MZ")), client=None)
    app.guarded(app._on_upload)(event)
    assert "unknown format" in seen[-1][1]
    big = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("big.json", b" " * (51 << 20))), client=None
    )
    app.guarded(app._on_upload)(big)
    assert "larger than 50 MB" in seen[-1][1]
    app.ttc.value = 2.0  # still serving
    assert app.s.params.ttc_th == 2.0


def test_upload_loads_a_scenario(app, tmp_path):
    content = (DATA / "straight_road.json").read_bytes()
    event = SimpleNamespace(
        target=SimpleNamespace(value=UploadedFile("my road.json", content)), client=None
    )
    app.guarded(app._on_upload)(event)
    assert app.s.scenario.name == "straight_following_overtaking"
    assert "leader" in app.opp_dd.options


def test_session_round_trip(app):
    app.ttc.value = 2.5
    app.time_slider.value = 4.0
    text = app.s.to_json()
    other = Session.open(DATA / "straight_road.json")
    other.load_json(text)
    assert other.scenario.name == "intersection_yield" and other.params.ttc_th == 2.5
    assert other.time == pytest.approx(4.0)
    with pytest.raises(tv.ScenarioError, match="not a trajeval-viz session"):
        other.load_json(json.dumps({"version": 99}))


def test_optimize_in_background(app):
    app.particles.value, app.iterations.value = 10, 6
    app._on_optimize(None)
    app._opt_thread.join(timeout=60)
    assert app.s.optimization is not None
    assert app.iter_slider.visible and app.iter_slider.max == len(app.s.optimization.history) - 1
    assert app.progress.value == 100.0 and "Done" in app.opt_md.content
    labels = [s["label"] for s in app.conv_plot.series]  # best Q and its four terms
    assert labels == [
        "iteration",
        "log10 best Q",
        "w1·T_global",
        "w2·C_safe",
        "ψ(C_longi)",
        "ψ(C_lat)",
    ]
    assert len(app.conv_plot.data) == len(labels)
    assert "optimized" in app.compare_md.content
    app.iter_slider.value = 0
    assert "Iteration 0" in app.opt_md.content


def test_optimize_warns_when_the_goal_is_out_of_reach(tmp_path):
    short = tv.load_scenario(DATA / "intersection_yield.json").with_params(horizon=3.0)
    save_native(short, tmp_path / "short.json")
    a = DebuggerApp(Session.open(tmp_path / "short.json"), host="127.0.0.1", port=0)
    try:
        a.particles.value, a.iterations.value = 4, 2
        a._on_optimize(None)
        a._opt_thread.join(timeout=60)
        assert "**Warning**: the optimized track does not reach the goal" in a.opt_md.content
    finally:
        a.close()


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


def test_compare_lists_every_candidate():
    a = DebuggerApp(Session.open(DATA / "left_turn_profiles.json"), host="127.0.0.1", port=0)
    try:
        for name in ("original (balanced)", "conservative", "assertive"):
            assert name in a.compare_md.content
        assert len(a.compare_plot.data) == 1 + 3
    finally:
        a.close()


def test_layers_toggle(app):
    app.layers["zones"].value = False
    assert not app.scene.handles["zones/ego"].visible
    app.layers["zones"].value = True
    assert app.scene.handles["zones/ego"].visible
    app.layers["ghosts"].value = True
    assert app.scene.handles["ghosts"].visible


def test_playback_advances_time(app):
    app.speed.value = "4x"
    app._playing = True
    deadline = time.monotonic() + 10
    while app.s.time_index < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    app._playing = False
    assert app.s.time_index >= 3


def test_cli_app_opens_at_an_interaction(tmp_path):
    """The command `trajeval-viz top` prints: ego, one opponent, a time."""
    import subprocess
    import sys
    import urllib.request

    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trajeval_viz",
            "app",
            str(DATA / "straight_road.json"),
            "--ego",
            "ego",
            "--against",
            "leader",
            "--time",
            "9",
            "--port",
            "0",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = ""
        deadline = time.monotonic() + 30
        while "debugger on" not in line and time.monotonic() < deadline:
            line = proc.stdout.readline()
        assert "debugger on http://127.0.0.1:" in line
        url = line.split("debugger on ")[1].split()[0]
        assert urllib.request.urlopen(url, timeout=10).status == 200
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
    before = app.compare_md.content
    app.ttc.value = 0.5  # smaller zones: the pair no longer overlaps, Q drops by 1e11
    deadline = time.monotonic() + 10
    while app.compare_md.content == before and time.monotonic() < deadline:
        time.sleep(0.05)
    ev = app.s.evaluation
    assert ev.worst.max_int < 0
    assert f"| {ev.worst.max_int:.3g} | {ev.c_safe:.3g} |" in app.compare_md.content
    assert f"| {ev.q:.3g} |" in app.compare_md.content


def test_save_rrd_and_session_downloads(app, tmp_path):
    import shutil
    import subprocess

    got = {}
    client = SimpleNamespace(send_file_download=lambda name, data: got.__setitem__(name, data))
    app._on_save_rrd(SimpleNamespace(client=client))
    ((name, data),) = got.items()
    assert name == "intersection_yield.rrd"
    path = tmp_path / name
    path.write_bytes(data)
    rerun = shutil.which("rerun")
    out = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    got.clear()
    app.ttc.value = 2.2
    app._on_save_session(SimpleNamespace(client=client))
    ((name, data),) = got.items()
    assert name.endswith(".session.json")
    restored = Session.open(DATA / "straight_road.json")
    restored.load_json(data.decode())
    assert restored.params.ttc_th == 2.2 and restored.scenario.name == "intersection_yield"


@needs_av2
def test_a_busy_scene_draws_gap_segments_to_the_nearest_opponents_only():
    a = DebuggerApp(Session.open(AV2_SCENARIO), host="127.0.0.1", port=0)
    try:
        a.time_slider.value = 5.0
        ev, k = a.s.evaluation, a.s.time_index
        separated = [p for p in ev.pairs if k in p.steps and not p.overlap[list(p.steps).index(k)]]
        assert len(separated) > 10  # dozens of opponents in view
        gaps = a.scene.handles["gaps"].points  # (segments, 2, 3): one segment per gap
        assert len(gaps) == NEAREST_GAPS
        nearest = min(p.interaction.distance[list(p.steps).index(k)] for p in separated)
        assert a.scene.handles["gap_label"].text.startswith(f"D = {nearest:.2f} m")
    finally:
        a.close()

"""trajeval-viz export: MP4 (decoded back with PyAV), GIF, bad input, every reader's
format. The pixel checks use the renderer's own world-to-pixel map, so they test
that what is red in the frame is where the zones overlap."""

from __future__ import annotations

import csv
from pathlib import Path

import av
import numpy as np
import pytest
from PIL import Image
from shared_data import AV2_SCENARIO, INTERACTION_CSV, SHARED
from trajeval_viz.data import DATA_DIR

import trajeval_viz as tv
from trajeval_viz.cli import main
from trajeval_viz.export import Cancelled, Clip, clip_times, describe, track_clip, write
from trajeval_viz.export.frames import FrameRenderer
from trajeval_viz.palette import OVERLAP

BUNDLED = DATA_DIR / "intersection_yield.json"


def decode(path) -> tuple[list[np.ndarray], dict]:
    """The frames (RGB) of a video and its stream's codec, pixel format, size and rate."""
    with av.open(str(path)) as c:
        stream = c.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(stream)]
        cc = stream.codec_context
        info = {"codec": cc.name, "pix_fmt": cc.pix_fmt, "width": stream.width,
                "height": stream.height, "rate": stream.average_rate}  # fmt: skip
        return frames, info


def red(img: np.ndarray) -> np.ndarray:
    """Pixels of the overlap red or its tints (the zone outlines and the polygon fill)."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r - g > 60) & (r - b > 50) & (abs(g - b) < 45)


@pytest.fixture(scope="module")
def bundled() -> Clip:
    return track_clip(tv.load_scenario(BUNDLED), "original")


def test_mp4_frames_size_and_change(bundled, tmp_path):
    out = write(bundled, tmp_path / "a.mp4", t_from=5.0, t_to=7.0, fps=10)
    frames, stream = decode(out)
    assert stream["codec"] == "h264" and stream["pix_fmt"] == "yuv420p"
    assert len(frames) == 21 and frames[0].shape == (720, 1280, 3)
    assert stream["rate"] == 10
    diffs = [np.abs(a.astype(int) - b).mean() for a, b in zip(frames, frames[1:], strict=False)]
    assert min(diffs) > 0.05  # every frame moves something
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mp4"]  # no temporary file left


def test_the_whole_bundled_track_is_133_frames_at_10_fps(bundled):
    ev = bundled.evaluation
    times = clip_times(ev.t, None, None, 10)
    assert len(times) == 133 and times[-1] == pytest.approx(13.2)
    assert len(clip_times(ev.t, 1.0, 2.0, 7)) == 8  # 1, 1 + 1/7, ..., 2


def test_overlap_is_red_where_the_zones_overlap(bundled, tmp_path):
    ev = bundled.evaluation
    worst = ev.worst
    t = float(worst.t_max_int)
    out = write(bundled, tmp_path / "o.mp4", t_from=0.0, t_to=t, fps=10)
    frames, _ = decode(out)
    renderer = FrameRenderer(ev, clip_times(ev.t, 0.0, t, 10))
    x0, y0, x1, y1 = renderer.layout.scene
    i = int(np.flatnonzero(worst.t == worst.t_max_int)[0])
    poly = worst.interaction.polygon(i)
    assert worst.overlap[i] and len(poly) >= 3
    u, v = np.round(renderer.to_frame(len(frames) - 1, poly.mean(axis=0))).astype(int)
    last = frames[-1]
    assert red(last[v - 2 : v + 3, u - 2 : u + 3]).all(), last[v, u]  # the polygon, filled
    assert red(last[y0:y1, x0:x1]).sum() > 500
    start = int(np.flatnonzero(ev.t == 0.0)[0])
    assert not any(p.overlap[p.steps == start].any() for p in ev.pairs)
    assert red(frames[0][y0:y1, x0:x1]).sum() < 20  # apart at t = 0: nothing red
    np.testing.assert_array_equal(OVERLAP, (220, 38, 38))


def test_frame_renderer_draws_the_palette_and_the_title(bundled):
    ev = bundled.evaluation
    title, subtitle = describe(ev, "original track")
    assert "intersection_yield" in title and "ego ego" in title
    assert tv.decision.decision(ev).sentence() in subtitle
    r = FrameRenderer(ev, clip_times(ev.t, 6.0, 7.0, 10), (640, 360), title=title)
    img = r.render(0)
    assert img.shape == (360, 640, 3) and img.dtype == np.uint8
    assert (img[: r.layout.title[3]] < 100).any()  # the title's ink


def test_gif_is_small_and_loops(bundled, tmp_path):
    out = write(bundled, tmp_path / "a.gif", fps=10)  # 133 frames, 800x450
    with Image.open(out) as g:
        assert g.size == (800, 450) and g.n_frames == 133 and g.info["loop"] == 0
        assert g.info["duration"] == 100
    per_15s = out.stat().st_size / 13.3 * 15
    assert per_15s < 10e6


def test_cancel_leaves_nothing(bundled, tmp_path):
    seen = []
    with pytest.raises(Cancelled):
        write(
            bundled,
            tmp_path / "c.mp4",
            progress=lambda done, total: seen.append(done),
            cancelled=lambda: len(seen) >= 3,
        )
    assert seen == [0, 1, 2] and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--out", "{d}/a.avi"], "unknown extension '.avi'"),
        (["--out", "{d}/a.mp4", "--fps", "0"], "--fps 0: must be > 0"),
        (["--out", "{d}/a.mp4", "--fps", "61"], "--fps 61: must be > 0 and at most 60"),
        (["--out", "{d}/a.mp4", "--size", "1281x720"], "must be even"),
        (["--out", "{d}/a.mp4", "--size", "100x60"], "too small"),
        (["--out", "{d}/a.mp4", "--size", "big"], "not WIDTHxHEIGHT"),
        (["--out", "{d}/a.mp4", "--from", "20"], "--from 20: outside the ego's track, 0..13.25"),
        (["--out", "{d}/a.mp4", "--from", "5", "--to", "4"], "the window is empty"),
        (["--out", "{d}/no/a.mp4"], "does not exist"),
        (["--out", "/proc/a.mp4"], "cannot write in /proc"),
        (["--out", "{d}/a.mp4", "--track", "best"], "--track best: not one of"),
        (["--out", "{d}/a.gif", "--fps", "55"], "a GIF plays at most 50"),
        (
            ["--out", "{d}/a.mp4", "--track", "closed-loop", "--set", "dt=0.3"],
            "--track closed-loop:",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_file(tmp_path, capsys, extra, message):
    argv = ["export", str(BUNDLED)] + [a.format(d=tmp_path) for a in extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_a_folder_is_not_an_output(tmp_path, capsys):
    (tmp_path / "x.mp4").mkdir()
    assert main(["export", str(BUNDLED), "--out", str(tmp_path / "x.mp4"), "--force"]) == 2
    assert "is a folder, not a file" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["x.mp4"]


def test_an_existing_file_is_kept_without_force(tmp_path, capsys):
    out = tmp_path / "a.mp4"
    out.write_bytes(b"mine")
    assert main(["export", str(BUNDLED), "--out", str(out), "--from", "6", "--to", "6.5"]) == 2
    assert "pass --force" in capsys.readouterr().err and out.read_bytes() == b"mine"
    argv = ["export", str(BUNDLED), "--out", str(out), "--from", "6", "--to", "6.5", "--force"]
    assert main(argv) == 0
    assert len(decode(out)[0]) == 6


def test_cli_names_the_changed_parameters(tmp_path):
    out = tmp_path / "a.mp4"
    argv = ["export", str(BUNDLED), "--out", str(out), "--from", "6", "--to", "6.2"]
    assert main(argv + ["--set", "ttc_th=2", "--size", "640x360"]) == 0
    frames, stream = decode(out)
    assert (stream["width"], stream["height"]) == (640, 360) and len(frames) == 3
    sc = tv.load_scenario(BUNDLED)
    ev = tv.evaluate(sc, ttc_th=2.0)
    assert "ttc_th 1.5 → 2" in describe(ev, "original track", sc.params)[1]


def test_optimized_track_has_the_recorded_one_as_ghost():
    sc = tv.load_scenario(BUNDLED)
    clip = track_clip(sc, "optimized", optimize=lambda s: tv.optimize(s, iterations=3, seed=1))
    assert "optimized track" in clip.title and clip.ghost.id == sc.ego
    assert clip.evaluation.scenario.agent(sc.ego) is not sc.agent(sc.ego)


def test_closed_loop_track_is_the_executed_one(tmp_path):
    sc = tv.load_scenario(BUNDLED)
    run = tv.replay(sc, tick=2.0)  # a plan every 2 s: a short loop
    clip = track_clip(sc, "closed-loop", closed_loop=lambda s: run)
    assert "closed-loop track (cv prediction, a plan every 2 s)" in clip.title
    assert clip.subtitle.startswith(
        "assumes perfect tracking, non-reactive opponents, noise-free observation · "
    )
    ego = clip.evaluation.scenario.agent(sc.ego)
    np.testing.assert_array_equal(ego.x, run.executed.x)
    assert clip.ghost is sc.agent(sc.ego)
    out = write(clip, tmp_path / "c.mp4", t_to=1.0, size=(640, 360))
    assert len(decode(out)[0]) == 11


READERS = {
    "av2": AV2_SCENARIO,
    "interaction": INTERACTION_CSV,
    "commonroad": SHARED / "commonroad" / "ZAM_Tjunction-1_97_T-1.xml",
    "waymo": SHARED / "waymo" / "motion_data_one_scenario.tfrecord",
    "scenarionet": SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl",
}


def _one_second_of_each_format(path, tmp_path) -> None:
    """MP4, GIF and HTML of the first second of ``path``'s ego track."""
    sc = tv.load_scenario(path)
    t0 = float(sc.agent(sc.ego).t[0])
    for suffix in (".mp4", ".gif", ".html"):
        out = tmp_path / f"a{suffix}"
        argv = ["export", str(path), "--out", str(out), "--to", f"{t0 + 1:.3f}"]
        assert main(argv + ["--size", "640x360"]) == 0, suffix
    frames, _ = decode(tmp_path / "a.mp4")
    assert len(frames) == 11 and frames[0].shape == (360, 640, 3)
    with Image.open(tmp_path / "a.gif") as g:
        assert g.n_frames == 11
    assert "__VISER_EMBED_DATA__" in (tmp_path / "a.html").read_text()


@pytest.mark.parametrize("name", ["straight_road.csv", "scenario_straight_road.parquet"])
def test_every_bundled_format(tmp_path, name):
    _one_second_of_each_format(DATA_DIR / "examples" / name, tmp_path)


@pytest.mark.parametrize(
    "name", [pytest.param(k, marks=pytest.mark.shared_data(v, k)) for k, v in READERS.items()]
)
def test_every_reference_format(tmp_path, name):
    _one_second_of_each_format(READERS[name], tmp_path)


def _results(tmp_path) -> Path:
    """A batch results file of two bundled scenarios (three pairs)."""

    from trajeval_viz.batch import COLUMNS, evaluate_file

    rows = [r for name in ("intersection_yield", "straight_road") for r in
            evaluate_file(str(DATA_DIR / f"{name}.json"))]  # fmt: skip
    path = tmp_path / "results.csv"
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return path


@pytest.mark.parametrize("cluster", [False, True])
def test_top_export_writes_one_clip_per_listed_interaction(tmp_path, capsys, cluster):
    results, clips = _results(tmp_path), tmp_path / "clips"
    clips.mkdir()
    argv = ["top", str(results), "-n", "2", "--export", str(clips), "--window", "0.5"]
    if cluster:
        from dask.distributed import LocalCluster

        with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as c:
            assert main(argv + ["--scheduler", c.scheduler_address]) == 0
    else:
        assert main(argv) == 0
    names = sorted(p.name for p in clips.iterdir())
    assert names == [
        "01_straight_road_ego-ego_vs-overtaker_t9.0s.mp4",
        "02_straight_road_ego-ego_vs-leader_t12.0s.mp4",
    ]
    frames, _ = decode(clips / names[0])
    assert len(frames) == 11  # 8.5 .. 9.5 s at 10 fps
    assert main(argv) == 2  # the clips exist: refused without --force
    assert "pass --force" in capsys.readouterr().err


def test_strip_draws_ttc_beside_int(bundled):
    ev = bundled.evaluation
    r = FrameRenderer(ev, clip_times(ev.t, 0.0, 13.2, 10))
    assert r.plot_ttc is not None and r.plot[2] < r.plot_ttc[0]
    other, _, t, ttc = r.ttc_series[0]
    assert other == ev.worst.other and np.array_equal(ttc, ev.worst.ttc)
    finite = np.isfinite(ttc)
    assert finite.any() and (~finite).any()  # a collision course before the overlap only
    k = int(np.flatnonzero(finite)[0])
    x, y = float(r._x(t[k], r.plot_ttc)), float(r._y_ttc(ttc[k]))
    img = r.render(0)
    patch = img[int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].astype(int)
    assert (np.abs(patch - r.colors[other]).sum(axis=-1) < 60).any()  # the curve is there

"""Recordings read back: rerun's verifier, the entities, Int(t) rows, the blueprint."""

import collections
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trajeval_viz.data
from rerun.chunk import RrdReader

import trajeval_viz as tv
from trajeval_viz.recording import record

SCENARIO = trajeval_viz.data.DATA_DIR / "intersection_yield.json"


def rerun_command() -> list[str]:
    """The rerun CLI: ``rerun`` on PATH, else the console script beside this Python
    (a venv whose bin is not on PATH), else ``python -m rerun``. Never ``python -m
    rerun_cli``: it exits 0 even when verification fails."""
    found = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    return [found] if found else [sys.executable, "-m", "rerun"]


RERUN = rerun_command()


def verify(path: Path) -> None:
    out = subprocess.run(RERUN + ["rrd", "verify", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def read(path: Path):
    reader = RrdReader(str(path))
    rows, chunks = collections.Counter(), collections.defaultdict(list)
    timelines = set()
    for ch in reader.stream():
        if not ch.is_static:
            rows[ch.entity_path] += ch.num_rows
        chunks[ch.entity_path].append(ch)
        timelines |= {
            f.name for f in ch.to_record_batch().schema if f.name in ("time", "pso_iteration")
        }
    return reader, rows, chunks, timelines


def scalars(chunks, entity: str) -> np.ndarray:
    """Every logged scalar of ``entity`` (one per row), in chunk order."""
    values = np.concatenate(
        [
            np.asarray(ch.to_record_batch().column(name).to_pylist(), dtype=object).ravel()
            for ch in chunks[entity]
            if not ch.is_static
            for name in ch.to_record_batch().schema.names
            if name.endswith("scalars")
        ]
    )
    return np.array([v[0] if isinstance(v, list) else v for v in values], dtype=float)


def view_kinds(reader) -> list[str]:
    """The class identifiers of the blueprint's views ("3D", "TimeSeries", ...)."""
    kinds = []
    for ch in reader.stream(store=reader.blueprints()[0]):
        batch = ch.to_record_batch()
        for name in batch.schema.names:
            if name.endswith("class_identifier"):
                kinds += [v[0] for v in batch.column(name).to_pylist()]
    return kinds


def test_evaluation_recording(tmp_path):
    ev = tv.evaluate(tv.load_scenario(SCENARIO))
    path = record(ev, tmp_path / "run.rrd")
    verify(path)
    reader, rows, chunks, timelines = read(path)
    assert "time" in timelines and "pso_iteration" not in timelines
    pair = ev.pair("opponent")
    assert rows["/int/opponent"] == pair.t.size  # one Int(t) row per step
    for entity in (
        "/world/zones/ego",
        "/world/zones/opponent",
        "/world/agents/ego/box",
        "/world/pairs/opponent/polygon",
        "/world/pairs/opponent/gap",
        "/jerk/j_long",
        "/jerk/j_lat",
        "/jerk/tau_plus",
        "/jerk/tau_minus",
        "/summary",
        "/world/map/lanes",
        "/world/agents/opponent/trajectory",
    ):
        assert entity in chunks, entity
    np.testing.assert_allclose(
        np.sort(scalars(chunks, "/int/opponent")), np.sort(pair.int), rtol=1e-12
    )
    # the TTC of every step where it is finite, as ssm/<id>/ttc (inf: never touching)
    finite = np.isfinite(pair.ttc)
    assert finite.any() and rows["/ssm/opponent/ttc"] == finite.sum()
    np.testing.assert_allclose(
        np.sort(scalars(chunks, "/ssm/opponent/ttc")), np.sort(pair.ttc[finite]), rtol=1e-12
    )
    kinds = view_kinds(reader)  # scene, Int(t), TTC(t), jerk, summary
    assert kinds.count("3D") == 1 and kinds.count("TimeSeries") == 3 and "TextDocument" in kinds


def test_a_recording_without_the_measures_has_no_ttc(tmp_path):
    ev = tv.evaluate(tv.load_scenario(SCENARIO), measures=False)
    reader, rows, chunks, _ = read(record(ev, tmp_path / "run.rrd"))
    assert not any(e.startswith("/ssm") for e in chunks)
    assert view_kinds(reader).count("TimeSeries") == 2


def test_optimization_recording_has_the_iteration_timeline(tmp_path):
    sc = tv.load_scenario(SCENARIO)
    res = tv.optimize(sc, seed=0, particles=12, iterations=8)
    path = record(res.after, tmp_path / "opt.rrd", optimization=res)
    verify(path)
    reader, rows, chunks, timelines = read(path)
    assert {"time", "pso_iteration"} <= timelines
    assert view_kinds(reader).count("TimeSeries") == 4  # Int, TTC, jerk, optimizer
    assert rows["/pso/best_q"] == len(res.history)
    assert rows["/world/pso/best_track"] == len(res.history)
    # the best particle's terms, per iteration, as log10 floored at 1e-3: 10^v gives the
    # term back where it is above the floor, and the floor is -3
    safety = res.best_terms.terms.safety_term
    logged = scalars(chunks, "/pso/terms/safety")
    above = safety >= 1e-3
    assert above.any()
    np.testing.assert_allclose(10 ** logged[above], safety[above], rtol=1e-12)
    np.testing.assert_array_equal(logged[~above], -3.0)
    for term in ("time", "comfort_long", "comfort_lat"):
        assert rows[f"/pso/terms/{term}"] == len(res.history)
    assert "/world/agents/original_ego/trajectory" in chunks
    summary = chunks["/summary"][0].to_record_batch().column("TextDocument:text").to_pylist()
    assert res.describe() in summary[0][0]  # the decision, in words


def test_never_overwrites_without_asking(tmp_path):
    target = tmp_path / "keep.rrd"
    target.write_bytes(b"precious")
    ev = tv.evaluate(tv.load_scenario(SCENARIO))
    with pytest.raises(FileExistsError):
        record(ev, target)
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "record", "-o", str(target)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and "--force" in out.stderr
    assert target.read_bytes() == b"precious"
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "record", "-o", str(target), "--force"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    verify(target)


def test_truncated_recording_fails_verification(tmp_path):
    ev = tv.evaluate(tv.load_scenario(SCENARIO))
    path = record(ev, tmp_path / "run.rrd")
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(path.read_bytes()[: path.stat().st_size // 3])
    out = subprocess.run(RERUN + ["rrd", "verify", str(bad)], capture_output=True, text=True)
    assert out.returncode != 0


@pytest.mark.parametrize("on_path", [True, False], ids=["rerun-on-path", "venv-bin-not-on-path"])
def test_the_rerun_cli_is_found_and_its_verdict_counts(tmp_path, monkeypatch, on_path):
    """Without the venv's bin on PATH the console script beside sys.executable (or
    python -m rerun) verifies; a truncated recording fails with either."""
    if not on_path:
        monkeypatch.setenv("PATH", "/nonexistent")
    command = rerun_command()
    assert command[0] != "rerun" and "rerun_cli" not in command
    ev = tv.evaluate(tv.load_scenario(SCENARIO))
    good = record(ev, tmp_path / "good.rrd")
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(good.read_bytes()[: good.stat().st_size // 3])
    for path, ok in ((good, True), (bad, False)):
        out = subprocess.run(command + ["rrd", "verify", str(path)], capture_output=True)
        assert (out.returncode == 0) == ok, (command, path, out.stderr)


def test_the_swarm_zones_have_the_footprint_the_metrics_use(tmp_path):
    """With a length override (params.length) the recorded swarm zones are the
    evaluated ones: the first zone of the last best track reaches rx = L/2 +
    TTC_th v along the heading, L the override, not the vehicle's own length."""
    sc = tv.load_scenario(SCENARIO).with_params(length=12.0)
    res = tv.optimize(sc, seed=0, particles=12, iterations=4)
    _, _, chunks, _ = read(record(res.after, tmp_path / "opt.rrd", optimization=res))
    strips = chunks["/world/pso/best_zones"][-1].to_record_batch().column("LineStrips3D:strips")
    first = np.asarray(strips.to_pylist()[-1][0], dtype=float)[:, :2]  # its first zone
    track, p = res.best_track(len(res.history) - 1), sc.params
    reach = np.hypot(*(first - (track.x[0], track.y[0])).T).max()
    rx = 12.0 / 2 + p.ttc_th * track.speed[0]
    ry = track.width / 2 + p.d_safe
    assert reach == pytest.approx(max(rx, ry), rel=1e-3)

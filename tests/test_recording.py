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
RERUN = (
    [shutil.which("rerun") or "rerun"] if shutil.which("rerun") else [sys.executable, "-m", "rerun"]
)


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
    kinds = view_kinds(reader)
    assert kinds.count("3D") == 1 and kinds.count("TimeSeries") == 2 and "TextDocument" in kinds


def test_optimization_recording_has_the_iteration_timeline(tmp_path):
    sc = tv.load_scenario(SCENARIO)
    res = tv.optimize(sc, seed=0, particles=12, iterations=8)
    path = record(res.after, tmp_path / "opt.rrd", optimization=res)
    verify(path)
    reader, rows, chunks, timelines = read(path)
    assert {"time", "pso_iteration"} <= timelines
    assert view_kinds(reader).count("TimeSeries") == 3
    assert rows["/pso/best_q"] == len(res.history)
    assert rows["/world/pso/best_track"] == len(res.history)
    safety = res.best_terms.terms.safety_term  # the best particle's terms, per iteration
    np.testing.assert_allclose(
        scalars(chunks, "/pso/terms/safety"), np.log10(np.maximum(safety, 1e-3)), rtol=1e-12
    )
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

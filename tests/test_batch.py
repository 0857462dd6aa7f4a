"""Batch evaluation on a real dask.distributed LocalCluster with 2 workers."""

import csv
import json
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.batch import COLUMNS, evaluate_file, read_results, run_batch, top

BASE = json.loads((trajeval_viz.data.DATA_DIR / "intersection_yield.json").read_text())


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Dozens of generated scenarios (the opponent shifted in time) and corrupt files."""
    root = tmp_path_factory.mktemp("scenarios")
    (root / "sub").mkdir()
    for k in range(30):
        d = json.loads(json.dumps(BASE))
        d["name"] = f"shift{k}"
        opp = d["agents"][1]
        opp["x"] = [x + 0.8 * (k - 15) for x in opp["x"]]
        (root / ("sub" if k % 3 == 0 else ".") / f"shift{k:02d}.json").write_text(json.dumps(d))
    (root / "malformed.json").write_text('{"name": ')
    (root / "unknown_field.json").write_text(json.dumps({**BASE, "colour": "red"}))
    (root / "truncated.csv").write_text(
        "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n1,1,100,car,1,0"
    )
    (root / "notes.txt").write_text("not a scenario")
    return root


def single_process(folder):
    rows = []
    for f in sorted(p for p in folder.rglob("*") if p.suffix in (".json", ".csv")):
        rows += evaluate_file(str(f))
    return rows


def key(r):
    return (r["scenario"], str(r["ego"] or ""), str(r["other"] or ""))


def test_cluster_rows_equal_single_process_and_resume(folder, tmp_path):
    out = tmp_path / "results.csv"
    counts = run_batch([folder], out, workers=2)
    assert counts["scenarios"] == 33 and counts["errors"] == 3 and counts["skipped"] == 0
    rows = read_results(out)
    expected = single_process(folder)
    assert len(rows) == len(expected) == 33
    by_key = {key(r): r for r in rows}
    for e in expected:
        r = by_key[key(e)]
        if e["error"]:
            assert r["error"] == e["error"]
            continue
        for col in ("max_int", "t_max_int", "c_safe", "c_longi", "c_lat", "t_global", "q"):
            assert r[col] == pytest.approx(e[col], rel=1e-12), col
    errors = {r["scenario"].rsplit("/", 1)[-1]: r["error"] for r in rows if r["error"]}
    assert set(errors) == {"malformed.json", "unknown_field.json", "truncated.csv"}
    assert "malformed JSON" in errors["malformed.json"]
    assert "colour: unknown field" in errors["unknown_field.json"]
    with out.open() as fh:
        assert tuple(next(csv.reader(fh))) == COLUMNS
    # resume: nothing left to do; a new scenario is picked up alone
    again = run_batch([folder], out, workers=2)
    assert again["skipped"] == 33 and again["rows"] == 0
    d = json.loads(json.dumps(BASE))
    (folder / "late.json").write_text(json.dumps(d))
    try:
        third = run_batch([folder], out, workers=2)
        assert third["skipped"] == 33 and third["rows"] == 1
        assert len(read_results(out)) == 34
    finally:
        (folder / "late.json").unlink()


def test_interrupted_csv_is_repaired_on_resume(folder, tmp_path):
    out = tmp_path / "r.csv"
    run_batch([folder / "sub"], out, workers=2)
    text = out.read_text()
    out.write_text(text + "/half/written.json,ego,opp,1.0")  # a kill in the middle of a write
    run_batch([folder / "sub"], out, workers=2)
    rows = read_results(out)
    assert len(rows) == 10 and all(r["scenario"] != "/half/written.json" for r in rows)


def test_parquet_output_and_top(folder, tmp_path):
    out = tmp_path / "results.parquet"
    counts = run_batch([folder / "sub"], out, workers=2)
    assert counts["rows"] == 10
    table = pq.read_table(out)
    assert tuple(table.schema.names) == COLUMNS and table.num_rows == 10
    best = top(out, by="max_int", n=3)
    assert [r["max_int"] for r in best] == sorted((r["max_int"] for r in best), reverse=True)
    assert best[0]["max_int"] == max(r["max_int"] for r in read_results(out))
    out2 = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "top", str(out), "--by", "max_int", "-n", "2"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out2.stdout.count("trajeval-viz app ") == 2 and "--time" in out2.stdout


def test_ego_all_and_cli(folder, tmp_path):
    rows = evaluate_file(
        str(folder / "shift00.json")
        if (folder / "shift00.json").exists()
        else str(folder / "sub" / "shift00.json"),
        ego="all",
    )
    assert {(r["ego"], r["other"]) for r in rows} == {("ego", "opponent"), ("opponent", "ego")}
    out = tmp_path / "cli.csv"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "trajeval_viz",
            "batch",
            str(folder / "sub"),
            "--out",
            str(out),
            "--workers",
            "2",
            "--method",
            "exact",
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    rows = read_results(out)
    assert len(rows) == 10 and {r["method"] for r in rows} == {"exact"}
    sc = tv.load_scenario(folder / "sub" / "shift00.json")
    ev = tv.evaluate(sc, method="exact")
    row = next(r for r in rows if r["scenario"].endswith("shift00.json"))
    assert row["max_int"] == pytest.approx(ev.pair("opponent").max_int, rel=1e-12)
    assert np.isfinite(row["q"])
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "trajeval_viz",
            "batch",
            str(folder),
            "--out",
            str(tmp_path / "x.txt"),
        ],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "must end in .csv or .parquet" in bad.stderr


def test_existing_scheduler(folder, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        counts = run_batch(
            [folder / "sub"], tmp_path / "s.csv", scheduler=cluster.scheduler_address
        )
    assert counts["rows"] == 10 and counts["errors"] == 0


@pytest.mark.parametrize("name", ["other.csv", "other.parquet"])
def test_never_appends_to_a_foreign_file(folder, tmp_path, name):
    target = tmp_path / name
    if name.endswith(".csv"):
        target.write_text("a,b\n1,2\n")
    else:
        import pyarrow as pa

        pq.write_table(pa.table({"x": [1.0]}), target)
    before = target.read_bytes()
    with pytest.raises(tv.ScenarioError, match="not a trajeval-viz results file"):
        run_batch([folder / "sub"], target, workers=1)
    assert target.read_bytes() == before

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
from trajeval_viz.batch import (
    COLUMNS,
    BatchError,
    app_command,
    connect,
    evaluate_file,
    read_results,
    run_batch,
    top,
)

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
    # resume: only the three failed files run again (and fail again, replacing their rows)
    again = run_batch([folder], out, workers=2)
    assert again["skipped"] == 30 and again["retried"] == 3 and again["rows"] == 3
    assert again["failed"] == 3 and len(read_results(out)) == 33
    d = json.loads(json.dumps(BASE))
    (folder / "late.json").write_text(json.dumps(d))
    try:
        third = run_batch([folder], out, workers=2)
        assert third["skipped"] == 30 and third["rows"] == 4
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


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_resume_retries_failed_files_and_replaces_their_rows(tmp_path, suffix):
    inputs = tmp_path / "in"
    inputs.mkdir()
    broken = inputs / "fixed_later.json"
    broken.write_text('{"name": ')
    (inputs / "good.json").write_text(json.dumps(BASE))
    out = tmp_path / f"r{suffix}"
    first = run_batch([inputs], out, workers=1)
    assert first["failed"] == 1 and first["errors"] == 1
    broken.write_text(json.dumps(BASE))  # the user fixes the file
    second = run_batch([inputs], out, workers=1)
    assert second["skipped"] == 1 and second["retried"] == 1 and second["errors"] == 0
    rows = read_results(out)
    assert len(rows) == 2 and not any(r["error"] for r in rows)
    assert {r["scenario"] for r in rows} == {str(broken), str(inputs / "good.json")}
    assert list(tmp_path.glob("*.tmp")) == [] and list(tmp_path.glob("*.parts")) == []


def test_nothing_to_evaluate_is_a_row_without_error(tmp_path):
    path = str(trajeval_viz.data.DATA_DIR / "left_turn_profiles.json")
    (row,) = evaluate_file(path)
    assert row["error"] == "" and row["other"] == "" and row["max_int"] is None
    assert row["ego"] == "balanced" and np.isfinite(row["q"])
    counts = run_batch([path], tmp_path / "r.csv", workers=1)
    assert counts["nothing"] == 1 and counts["errors"] == 0 and counts["failed"] == 0
    (best,) = top(tmp_path / "r.csv", by="q")
    assert "--against" not in app_command(best)


def test_all_inputs_failing_exits_2_with_one_line(folder, tmp_path, capsys):
    from trajeval_viz.cli import main

    out = tmp_path / "r.csv"
    assert main(["batch", str(folder / "sub"), "--out", str(out), "--ego", "nobody"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert (
        err[-1]
        == f"trajeval-viz: error: all 10 scenarios failed; the error column of {out} says why"
    )
    assert len(read_results(out)) == 10


def test_an_unreachable_scheduler_is_one_line_quickly_and_writes_nothing(folder, tmp_path, capsys):
    import socket
    import time

    from trajeval_viz.cli import main

    with socket.socket() as closed:  # a free loopback port nobody listens on
        closed.bind(("127.0.0.1", 0))
        port = closed.getsockname()[1]
    out = tmp_path / "r.csv"
    start = time.perf_counter()
    code = main(
        ["batch", str(folder / "sub"), "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"]
    )
    assert code == 2 and time.perf_counter() - start < 10
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--scheduler tcp://127.0.0.1:{port}: cannot connect" in err
    assert not out.exists()


def test_a_silent_server_is_not_a_scheduler(tmp_path):
    import socket
    import time

    with socket.socket() as silent:  # accepts connections and never answers
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        start = time.perf_counter()
        with pytest.raises(BatchError, match="no Dask scheduler answered within 1 s"):
            connect(f"127.0.0.1:{silent.getsockname()[1]}", timeout=1.0)
        assert time.perf_counter() - start < 5


def test_results_files_are_checked_and_dask_missing_names_the_extra(tmp_path, monkeypatch):
    import pyarrow as pa

    pq.write_table(pa.table({"x": [1.0]}), tmp_path / "notav2.parquet")
    with pytest.raises(tv.ScenarioError, match="not a trajeval-viz results file"):
        top(tmp_path / "notav2.parquet")
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    with pytest.raises(
        BatchError, match=r"optional 'batch' extra: pip install 'trajeval-viz\[batch\]'"
    ):
        run_batch([tmp_path], tmp_path / "r.csv")


def test_batch_ego_id_and_set_reach_every_row_with_the_params_column(tmp_path):
    """The hand-computed scenario of tests/hand.py with --ego b --set width=2.4 --set
    beta.M=3: every ry is 1.2 + 0.5 = 1.7, so b is 4 - 3.4 = 0.6 m from a and
    6 - 3.4 = 2.6 m from c, and C_safe(b, a) = 3 (1 + 5 * 0.6 / (3 * 0.5))^(-1/2) = sqrt 3."""
    from hand import side_by_side, write

    (tmp_path / "in").mkdir()
    write(tmp_path / "in", side_by_side())
    out = tmp_path / "r.csv"
    argv = ["batch", str(tmp_path / "in"), "--out", str(out), "--workers", "1", "--ego", "b"]
    res = subprocess.run(
        [sys.executable, "-m", "trajeval_viz"] + argv + ["--set", "width=2.4", "--set", "beta.M=3"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    rows = {r["other"]: r for r in read_results(out)}
    assert set(rows) == {"a", "c", "d"} and {r["ego"] for r in rows.values()} == {"b"}
    assert {r["params"] for r in rows.values()} == {'{"beta": {"M": 3}, "width": 2.4}'}
    assert {r["method"] for r in rows.values()} == {"exact"} and not any(
        r["error"] for r in rows.values()
    )
    assert rows["a"]["max_int"] == pytest.approx(-0.6, abs=1e-9)
    assert rows["a"]["min_gap"] == pytest.approx(0.6, abs=1e-9)
    assert rows["c"]["max_int"] == pytest.approx(-2.6, abs=1e-9)
    assert rows["a"]["c_safe"] == pytest.approx(3**0.5, rel=1e-9)
    assert rows["a"]["t_global"] == pytest.approx(4.0)


def test_batch_ego_focal_is_the_argoverse_focal_track():
    path = str(trajeval_viz.data.DATA_DIR / "examples" / "scenario_straight_road.parquet")
    focal = evaluate_file(path, ego="focal")
    assert [(r["ego"], r["other"]) for r in focal] == [("overtaker", "AV"), ("overtaker", "leader")]
    own = evaluate_file(path)
    assert [(r["ego"], r["other"]) for r in own] == [("AV", "leader"), ("AV", "overtaker")]
    by_id = evaluate_file(path, ego="leader", changes={"ttc_th": 0.0})
    assert [(r["ego"], r["other"]) for r in by_id] == [("leader", "AV"), ("leader", "overtaker")]
    assert {r["params"] for r in by_id} == {'{"ttc_th": 0.0}'}
    missing = evaluate_file(path, ego="nobody")
    assert len(missing) == 1 and "unknown agent id 'nobody'" in missing[0]["error"]


def test_csv_text_made_on_a_worker_is_what_the_csv_writer_wrote():
    # the worker formats a CSV output's lines (batch.unit_result); they must read
    # back as the rows did when the writing process formatted them with DictWriter
    import io

    from trajeval_viz.batch import csv_text

    rows = [
        {"scenario": 'a "quoted", name', "ego": "1", "max_int": float("inf"), "q": None},
        {"scenario": "b\nline", "min_gap": float("nan"), "c_safe": -float("inf"), "error": "é,x"},
        {"scenario": "c", "t_global": 9.000000000000002, "other": "", "params": '{"a": 1}'},
    ]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS)
    for r in rows:
        value = {k: r.get(k) for k in COLUMNS}
        value = {
            k: repr(v) if isinstance(v, float) and not np.isfinite(v) else v
            for k, v in value.items()
        }
        writer.writerow({k: "" if v is None else v for k, v in value.items()})
    assert csv_text(rows) == buf.getvalue()


def test_the_local_cluster_starts_with_its_quiet_config():
    import dask

    pytest.importorskip("dask.distributed")  # its defaults in dask.config

    import trajeval_viz.batch as batch

    seen = {}

    def fake_cluster(**kwargs):
        seen.update({key: dask.config.get(key) for key in batch.LOCAL_CONFIG}, **kwargs)
        return "cluster"

    assert batch._local_cluster(fake_cluster, 2) == "cluster"
    assert {k: seen[k] for k in batch.LOCAL_CONFIG} == batch.LOCAL_CONFIG
    assert seen["n_workers"] == 2 and seen["threads_per_worker"] == 1
    assert dask.config.get("distributed.worker.profile.enabled") is True  # only while starting


def test_units_go_to_the_workers_a_few_at_a_time_the_last_ones_alone():
    from trajeval_viz.batch import CHUNK, chunks

    for n, workers in ((120, 2), (120, 1), (33, 2), (4, 1), (1, 3), (0, 2), (1000, 4)):
        todo = list(range(n))
        sizes = [len(c) for c in chunks(todo, workers)]
        assert [u for c in chunks(todo, workers) for u in c] == todo  # each once, in order
        assert all(1 <= s <= CHUNK for s in sizes)
        assert sizes == sorted(sizes, reverse=True)  # smaller towards the end
        assert all(s == 1 for s in sizes[-4 * workers :])  # the last ones one by one
    assert max(len(c) for c in chunks(list(range(120)), 2)) == CHUNK


def test_a_parquet_output_is_rewritten_less_often_as_it_grows(tmp_path, monkeypatch):
    # each flush rewrites the whole output: its interval is at least 10 flushes long
    import trajeval_viz.batch as batch

    sink = batch.ParquetSink(tmp_path / "r.parquet", flush_every=5.0)
    clock = iter([100.0, 103.0])  # a flush that took 3 s
    sink.write([{"scenario": "a", "error": ""}])
    monkeypatch.setattr(batch.time, "monotonic", lambda: next(clock))
    sink.flush()
    monkeypatch.undo()
    assert sink.flush_every == 30.0
    sink.write([{"scenario": "b", "error": ""}])
    sink.close()
    assert [r["scenario"] for r in read_results(tmp_path / "r.parquet")] == ["a", "b"]

"""batch --pairs all --near M on a Waymo shard: the rows, resume, bad --near, and
top's command opening any listed pair in the debugger."""

import shlex

import pytest
from trajeval_viz.data.generate import tfrecord, traffic, waymo_scenario

from trajeval_viz.batch import near_rows, read_results, run_batch
from trajeval_viz.cli import main
from trajeval_viz.scenario import load_scenario


@pytest.fixture(scope="module")
def shard(tmp_path_factory):
    f = tmp_path_factory.mktemp("shard") / "s.tfrecord-00000-of-00001"
    recs = [waymo_scenario(traffic(24, seed=k), scenario_id=f"t{k}") for k in range(3)]
    f.write_bytes(tfrecord(recs))
    return f


def test_all_pairs_rows_resume_and_top_opens_each_pair(shard, tmp_path, capsys, monkeypatch):
    out = tmp_path / "r.csv"
    argv = ["batch", str(shard), "--out", str(out), "--pairs", "all", "--near", "4"]
    assert main([*argv, "--workers", "1"]) == 0
    rows = read_results(out)
    for k in range(3):
        name = f"{shard}#{k} (t{k})"
        sc = load_scenario(shard, scenario=k)
        want = near_rows(sc, 4.0, name, '{"near": 4.0, "pairs": "all"}')
        got = [r for r in rows if r["scenario"] == name]
        assert [(r["ego"], r["other"]) for r in got] == [(w["ego"], w["other"]) for w in want]
        assert [r["max_int"] for r in got] == pytest.approx([w["max_int"] for w in want])
        assert all(r["min_gap"] <= 4.0 for r in got)
    # resumed: nothing runs again; another --near is refused, naming both
    capsys.readouterr()
    assert main([*argv, "--workers", "1"]) == 0
    assert "3 scenarios (3 already in" in capsys.readouterr().out
    assert main([*argv[:-1], "6", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "--near 4 --pairs all" in err and "--near 6 --pairs all" in err and err.count("\n") == 1
    # top: each listed pair opens in the debugger, its record, ego, opponent and time
    assert main(["top", str(out), "-n", "50"]) == 0
    commands = [ln.strip() for ln in capsys.readouterr().out.splitlines() if "app " in ln]
    assert len(commands) == min(50, len(rows))
    opened = []
    import trajeval_viz_app

    monkeypatch.setattr(trajeval_viz_app, "run", lambda path, **kw: opened.append((path, kw)))
    for cmd in commands:
        words = shlex.split(cmd)
        assert words[:2] == ["trajeval-viz", "app"] and "--against" in words
        assert main([*words[1:], "--port", "0"]) == 0
    for (path, kw), cmd in zip(opened, commands, strict=True):
        words = shlex.split(cmd)
        assert str(path) == str(shard) and kw["options"]["scenario"] in ("0", "1", "2")
        assert kw["ego"] == words[words.index("--ego") + 1]
        assert kw["against"] == [words[words.index("--against") + 1]]
        assert kw["at"] == float(words[words.index("--time") + 1])


@pytest.mark.parametrize("near", ["0", "-1", "nan", "inf"])
def test_bad_near_exits_2_with_one_line(shard, tmp_path, capsys, near):
    out = tmp_path / "r.csv"
    assert main(["batch", str(shard), "--out", str(out), "--pairs", "all", "--near", near]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--near must be a finite number of metres > 0" in err
    assert not out.exists()


def test_near_and_ego_need_the_right_pairs(shard, tmp_path, capsys):
    out = tmp_path / "r.csv"
    assert main(["batch", str(shard), "--out", str(out), "--near", "3"]) == 2
    assert "--near goes with --pairs all" in capsys.readouterr().err
    assert main(["batch", str(shard), "--out", str(out), "--pairs", "all", "--ego", "3"]) == 2
    assert "--ego does not go with --pairs all" in capsys.readouterr().err
    assert not out.exists()


def test_all_pairs_counts_every_pair_considered(shard, tmp_path):
    counts = run_batch([shard], tmp_path / "r.parquet", pairs="all", workers=1)
    assert counts["pair_steps"] == 3 * 24 * 23 // 2 * 91

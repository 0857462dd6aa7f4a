import subprocess
import sys

import pytest

import trajeval_viz as tv
from trajeval_viz.cli import main


def test_module_version_and_help():
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "--version"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == f"trajeval-viz {tv.__version__}"
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "--help"], capture_output=True, text=True, check=True
    )
    assert "usage: trajeval-viz" in out.stdout


def test_readme_example_runs():
    from reference import reference_area

    e1, e2 = tv.Ellipse(0, 0, 5, 1.5, 0.0), tv.Ellipse(4, 1, 5, 1.5, 0.5)
    res = tv.interaction(e1, e2, method="exact")
    # against the 40-digit quadrature of the common chord (tests/reference.py); the
    # crossings are transversal here, so the area is well conditioned
    assert bool(res.overlap) and float(res.value) == float(res.area)
    assert float(res.area) == pytest.approx(reference_area(e1, e2), rel=1e-10)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["optimize", "--seed", "-1"], "--seed must be >= 0, got -1"),
        (["record", "--optimize", "--seed", "-2", "-o", "{tmp}/r.rrd"], "--seed must be >= 0"),
        (["optimize", "--set", "horizon=0.05"], "params.horizon: must be at least 2 dt = 0.2 s"),
        (["optimize", "--out", "{tmp}/no/such/o.json"], "--out {tmp}/no/such/o.json: the folder"),
        (["optimize", "--out", "{tmp}"], "is a folder, not a file"),
        (["record", "-o", "{tmp}/no/r.rrd"], "--output {tmp}/no/r.rrd: the folder {tmp}/no does"),
        (["batch", "{tmp}", "--out", "{tmp}/no/o.csv"], "--out {tmp}/no/o.csv: the folder"),
        (
            ["evaluate", "--against", "opponent", "nobody"],
            "--against[1]: unknown agent id 'nobody'",
        ),
        (["app", "--port", "99999"], "--port must be in 0..65535"),
        (["batch", "{tmp}", "--out", "{tmp}/r.csv", "--workers", "100000"], "--workers must be in"),
        (["app", "--host", "999.1.1.1"], "--host 999.1.1.1: not a valid IPv4 address"),
        (["app", "--host", "192.0.2.1"], "--host 192.0.2.1: cannot listen on it"),
        (["app", "--time", "nan"], "--time nan: not a finite time"),
        (["app", "--time", "1e9"], "--time 1e+09: outside the ego's track, 0..13.25 s"),
        (
            ["record", "-o", "{tmp}/x.txt"],
            "--output {tmp}/x.txt: a rerun recording must end in .rrd",
        ),
        (["optimize", "--particles", "1000000000"], "--particles must be in 2..1000"),
        (["optimize", "--iterations", "100000"], "--iterations must be in 1..5000"),
        (["optimize", "--particles", "1000", "--iterations", "1000"], "above the bound of 500,000"),
        (["evaluate", "--set", "samples=100000000"], "params.samples: must be in 3..4096"),
        (["evaluate", "nosuch"], "nosuch: no such file (bundled scenarios: intersection_yield"),
    ],
)
def test_bad_command_lines_are_one_line_errors_before_any_work(tmp_path, capsys, argv, message):
    code = main([a.format(tmp=tmp_path) for a in argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message.format(tmp=tmp_path) in err, err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_a_busy_port_is_refused_not_moved(capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["app", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert err == f"trajeval-viz: error: --port {port}: already in use on 127.0.0.1; " + (
        "choose another (0: any free port)\n"
    )


def test_a_host_that_does_not_resolve_is_one_line(monkeypatch, capsys):
    import socket

    def no_dns(*args, **kwargs):  # no lookup leaves the machine in a test
        raise socket.gaierror(socket.EAI_NONAME, "Name or service not known")

    monkeypatch.setattr(socket, "getaddrinfo", no_dns)
    assert main(["app", "--host", "nosuchhost.invalid"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--host nosuchhost.invalid: cannot resolve it" in err


def test_bundled_scenarios_open_by_name(capsys):
    assert main(["evaluate", "straight_road", "--format", "json"]) == 0
    assert '"ego": "ego"' in capsys.readouterr().out
    assert tv.load_scenario("intersection_yield").ego == "ego"


def test_every_option_has_a_help_text_with_its_default():
    from trajeval_viz.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        assert parser.description, name
        for action in parser._actions:
            if action.dest in ("help", "scenario", "inputs", "results"):
                continue
            text = action.help or ""
            assert "default" in text or "required" in text, (name, action.dest, text)


def test_csv_of_an_ego_without_opponents_is_one_row_without_error(capsys):
    import csv
    import io

    assert main(["evaluate", "left_turn_profiles", "--format", "csv"]) == 0
    (row,) = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert row["ego"] == "balanced" and row["other"] == "" and row["error"] == ""


# The hand-computed side-by-side scenario of tests/hand.py: ego a, b 1.0 m from a and
# 3.4 m from c, exact method; constant speed, so both comfort constraints are -tau,
# psi = 0, and Q = w1 * T_global + w2 * C_safe with T_global = 4 s.


def beta_gap(gap: float, M: float = 1.0, p: float = 5.0, alpha: float = 0.5) -> float:
    """The paper's beta for Int = -gap <= 0: M (1 + p gap / (M alpha))^(-alpha)."""
    return M * (1 + p * gap / (M * alpha)) ** -alpha


def test_evaluate_ego_and_nested_set_change_the_right_numbers(tmp_path, capsys):
    import json

    from hand import side_by_side, write

    path = str(write(tmp_path, side_by_side()))
    argv = ["evaluate", path, "--ego", "b", "--against", "a", "c", "--format", "json"]
    assert main(argv + ["--set", "beta.M=3", "--set", "beta.alpha=0.25", "--set", "w1=2"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["ego"] == "b" and [p["other"] for p in d["pairs"]] == ["a", "c"]
    assert d["params"]["beta"] == {"M": 3.0, "p": 5.0, "alpha": 0.25} and d["params"]["w1"] == 2
    assert d["pairs"][0]["max_int"] == pytest.approx(-1.0, abs=1e-9)
    assert d["pairs"][1]["max_int"] == pytest.approx(-3.4, abs=1e-9)
    c_safe = 3 * (1 + 5 * 1.0 / (3 * 0.25)) ** -0.25  # = 3 (23/3)^(-1/4) = 1.8014
    assert d["c_safe"] == pytest.approx(c_safe, rel=1e-9)
    assert d["pairs"][1]["c_safe"] == pytest.approx(3 * (1 + 5 * 3.4 / 0.75) ** -0.25, rel=1e-9)
    assert d["q"] == pytest.approx(2 * 4.0 + c_safe, rel=1e-9)
    # the defaults, and the table names the ego
    assert main(["evaluate", path, "--ego", "b", "--against", "a"]) == 0
    table = capsys.readouterr().out
    assert table.startswith("scenario hand  ego b  method exact")
    assert f"C_safe {beta_gap(1.0):.3f}" in table and f"Q {4.0 + beta_gap(1.0):.3f}" in table


def test_optimize_ego_optimizes_that_agent_only(tmp_path, capsys):
    import numpy as np
    from hand import T_HAND, side_by_side, write

    path = str(write(tmp_path, side_by_side()))
    out = tmp_path / "opt.json"
    argv = ["optimize", path, "--ego", "b", "--particles", "4", "--iterations", "2"]
    assert main(argv + ["--out", str(out)]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head == "scenario hand  ego b  seed 0  4 particles x 2 iterations"
    sc = tv.load_scenario(out)
    assert sc.ego == "b"
    b = sc.agent("b")
    assert not (b.t.size == T_HAND.size and np.allclose(b.x, 5 * T_HAND))  # re-planned
    np.testing.assert_allclose(b.y, 4.0, atol=1e-9)  # along its own (straight) path
    for other in "acd":  # the others are kept as they were
        np.testing.assert_allclose(sc.agent(other).x, 5 * T_HAND + (30 if other == "d" else 0))


def test_record_ego_and_record_optimize(tmp_path, capsys):
    import numpy as np
    from hand import T_HAND, side_by_side, write
    from test_recording import read, scalars, verify

    path = str(write(tmp_path, side_by_side()))
    plain = tmp_path / "plain.rrd"
    assert main(["record", path, "--ego", "b", "-o", str(plain)]) == 0
    capsys.readouterr()
    _, rows, chunks, timelines = read(plain)
    assert {"/int/a", "/int/c", "/int/d"} <= set(chunks) and "/int/b" not in chunks
    assert "pso_iteration" not in timelines
    np.testing.assert_allclose(scalars(chunks, "/int/a"), -1.0, atol=1e-9)  # b to a: 1.0 m
    np.testing.assert_allclose(scalars(chunks, "/int/c"), -3.4, atol=1e-9)  # b to c: 3.4 m

    opt = tmp_path / "opt.rrd"
    assert main(["record", path, "--ego", "b", "--optimize", "--seed", "3", "-o", str(opt)]) == 0
    said = capsys.readouterr().out.splitlines()
    assert said[0] == "optimizer ran all 60 iterations (the budget)", said
    verify(opt)
    _, rows, chunks, timelines = read(opt)
    assert {"time", "pso_iteration"} <= timelines
    assert rows["/pso/best_q"] == 61  # iterations 0..60
    best = scalars(chunks, "/pso/best_q")
    assert np.all(np.diff(best) <= 0)  # the best so far never worsens
    # the original ego is b: its recorded trajectory is b's input, 4 m north of a's
    original = chunks["/world/agents/original_ego/trajectory"][0].to_record_batch()
    strips = [c for c in original.schema.names if c.endswith("strips")]
    points = np.asarray(original.column(strips[0]).to_pylist()[0][0], dtype=float)
    np.testing.assert_allclose(points[:, 1], 4.0, atol=1e-6)
    np.testing.assert_allclose(points[:, 0], 5 * T_HAND, atol=1e-6)
    assert "/int/b" not in chunks and "/int/a" in chunks


def test_top_by_ranks_by_that_column_and_refuses_an_unknown_one(tmp_path, capsys):
    from trajeval_viz.batch import COLUMNS, NUMERIC

    rows = [  # scenario, ego, other, min_gap, q, t_max_int, error
        ("s1.json", "e", "x", 0.5, 9.0, 1.0, ""),
        ("s2.json", "e", "y", 3.0, 1.0, 2.0, ""),
        ("s3.json", "e", "z", 7.0, 5.0, 3.0, "boom"),  # an error row: never listed
        ("s4.json", "e", "w", 2.0, 4.0, 4.0, ""),
    ]
    results = tmp_path / "r.csv"
    lines = [",".join(COLUMNS)]
    for s, e, o, gap, q, t, err in rows:
        row = dict.fromkeys(COLUMNS, "")
        row.update(scenario=s, ego=e, other=o, min_gap=gap, q=q, t_max_int=t, max_int=-gap)
        row.update(error=err, method="exact", params="{}")
        lines.append(",".join(str(row[c]) for c in COLUMNS))
    results.write_text("\n".join(lines) + "\n")

    assert main(["top", str(results), "--by", "min_gap", "-n", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:2] == ["#", "min_gap"]
    assert out[1].split()[:5] == ["1", "3.000", "2.0", "e", "y"] and out[1].endswith("s2.json")
    assert out[2].strip() == "trajeval-viz app s2.json --ego e --against y --time 2.00"
    assert out[3].split()[:5] == ["2", "2.000", "4.0", "e", "w"] and len(out) == 5
    assert main(["top", str(results), "--by", "q", "-n", "5"]) == 0
    ranked = [line.split()[4] for line in capsys.readouterr().out.splitlines()[1::2]]
    assert ranked == ["x", "w", "y"]  # q 9, 4, 1; the error row (q 5) left out
    for bad in ("nosuch", "error", "ego"):
        assert main(["top", str(results), "--by", bad]) == 2
        out, err = capsys.readouterr()
        assert out == "" and err == (
            f"trajeval-viz: error: --by: {bad}: must be one of {', '.join(NUMERIC)}\n"
        )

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
    value = tv.interaction(
        tv.Ellipse(0, 0, 5, 1.5, 0.0), tv.Ellipse(4, 1, 5, 1.5, 0.5), method="exact"
    ).value
    assert value > 0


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

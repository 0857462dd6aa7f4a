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
    ],
)
def test_bad_command_lines_are_one_line_errors_before_any_work(tmp_path, capsys, argv, message):
    code = main([a.format(tmp=tmp_path) for a in argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message.format(tmp=tmp_path) in err, err
    assert list(tmp_path.iterdir()) == []  # nothing written

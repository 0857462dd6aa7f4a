"""Inputs too deep or too large are one-line errors, never a crash or a memory kill."""

import io
import json
import subprocess
import sys

import pytest
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.cli import SwarmProgress, main
from trajeval_viz.optimization.optimize import budget_problem
from trajeval_viz.optimization.pso import Iteration
from trajeval_viz.scenario import load

BASE = json.loads((trajeval_viz.data.DATA_DIR / "intersection_yield.json").read_text())


def test_deep_json_is_refused_on_the_command_line(tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "evaluate", str(deep)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == f"trajeval-viz: error: {deep}: nested too deeply (at most 32 levels)\n"


def test_json_deep_but_parsable_names_the_field(tmp_path):
    d = json.loads(json.dumps(BASE))
    d["description"] = json.loads("[" * 40 + "]" * 40)
    path = tmp_path / "deep.json"
    path.write_text(json.dumps(d))
    with pytest.raises(tv.ScenarioError, match=r"deep.json: description(\[0\]){31}: nested too"):
        tv.load_scenario(path)


@pytest.mark.parametrize("suffix", [".json", ".csv", ".parquet"])
def test_a_file_above_the_size_bound_is_refused_unread(tmp_path, monkeypatch, suffix):
    monkeypatch.setattr(load, "MAX_FILE_BYTES", 1000)
    path = tmp_path / f"big{suffix}"
    path.write_text("x" * 1001)
    with pytest.raises(tv.ScenarioError, match=r"big\.\w+: too large: 0 MiB \(scenario files up"):
        tv.load_scenario(path)


@pytest.mark.parametrize(
    "particles, iterations, message",
    [
        (1001, 10, "particles must be in 2..1000, got 1001"),
        (100_000, 10, "particles must be in 2..1000, got 100000"),
        (40, 5001, "iterations must be in 1..5000, got 5001"),
        (1000, 1000, "1,001,000 evaluations is above the bound of 500,000"),
    ],
)
def test_swarm_bounds(particles, iterations, message):
    assert message in budget_problem(particles, iterations)
    with pytest.raises(ValueError, match=message):
        tv.optimize(
            tv.load_scenario("intersection_yield"), particles=particles, iterations=iterations
        )


def test_the_default_and_largest_swarms_are_within_the_bounds():
    assert budget_problem(40, 60) is None and budget_problem(1000, 499) is None


def test_samples_bound():
    sc = tv.load_scenario("intersection_yield")
    assert tv.evaluate(sc, samples=4096).params.samples == 4096
    with pytest.raises(tv.ScenarioError, match=r"params.samples: must be in 3..4096"):
        tv.evaluate(sc, samples=4097)


def test_progress_goes_to_stderr_only_for_long_runs():
    stream = io.StringIO()
    it = Iteration(7, 18.25, None, None, None, 280)
    quiet = SwarmProgress(60, after=3600.0, stream=stream)
    quiet(it)
    assert stream.getvalue() == ""
    loud = SwarmProgress(60, after=0.0, every=0.0, stream=stream)
    loud(it)
    assert stream.getvalue() == "optimize: iteration 7/60, best Q 18.25, 0 s\n"


def test_main_prints_no_traceback_for_deep_json_in_process(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text('{"a":' * 5000 + "1" + "}" * 5000)
    assert main(["evaluate", str(deep)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_planning_grid_bounds():
    sc = tv.load_scenario("intersection_yield")
    with pytest.raises(
        tv.ScenarioError, match=r"params.horizon: horizon / dt = 10,000,001 planning"
    ):
        sc.with_params(horizon=1e6)
    long = sc.with_params(horizon=900.0)  # 9001 steps: allowed, but not with many particles
    with pytest.raises(ValueError, match=r"particles x planning steps = 40 x 9,001 is above"):
        tv.optimize(long)


def test_a_long_evaluation_says_it_is_still_working():
    import time

    from trajeval_viz.cli import still_working

    stream = io.StringIO()
    with still_working("evaluating ego against 3 agents", after=0.05, every=10.0, stream=stream):
        time.sleep(0.3)
    assert stream.getvalue() == "trajeval-viz: evaluating ego against 3 agents, 0 s\n"
    quiet = io.StringIO()
    with still_working("quick", after=5.0, stream=quiet):
        pass
    assert quiet.getvalue() == ""

"""The native JSON format: the documented minimal file, and every bad input."""

import copy
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.scenario import ScenarioError, load_scenario, save_native

MINIMAL = {
    "name": "demo",
    "ego": "ego",
    "agents": [
        {
            "id": "ego",
            "length": 4.5,
            "width": 1.8,
            "t": [0, 0.1, 0.2],
            "x": [0, 1, 2],
            "y": [0, 0, 0],
        },
        {
            "id": "opp",
            "length": 4.5,
            "width": 1.8,
            "t": [0, 0.1, 0.2],
            "x": [9, 9, 9],
            "y": [-3, -2, -1],
        },
    ],
    "params": {"ttc_th": 1.5},
}


def write(tmp_path: Path, data, name="s.json") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


def test_minimal_file_loads_and_derives_heading_and_speed(tmp_path):
    sc = load_scenario(write(tmp_path, MINIMAL))
    ego = sc.agent("ego")
    np.testing.assert_allclose(ego.speed, 10.0)
    np.testing.assert_allclose(ego.heading, 0.0)
    np.testing.assert_allclose(sc.agent("opp").heading, np.pi / 2)
    assert sc.params.ttc_th == 1.5 and sc.params.d_safe == 0.5


def mutate(path: str, value):
    """A copy of MINIMAL with the value at a dotted path (list indices as ints) replaced;
    value DELETE removes the key."""
    data = copy.deepcopy(MINIMAL)
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    target = data
    for k in keys[:-1]:
        target = target[k]
    if value is DELETE:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    return data


DELETE = object()
BAD = [
    ("unknown top field", mutate("colour", "red"), "colour: unknown field"),
    (
        "unknown agent field",
        mutate("agents.0.velocity", [1, 2, 3]),
        r"agents\[0\].velocity: unknown field",
    ),
    ("unknown param", mutate("params.ttc", 1.0), "params.ttc: unknown parameter"),
    ("missing ego", mutate("ego", DELETE), "ego: missing required field"),
    ("missing t", mutate("agents.1.t", DELETE), r"agents\[1\].t: missing required field"),
    (
        "string number",
        mutate("agents.0.x", [0, "1", 2]),
        r"agents\[0\].x\[1\]: expected a number, got str",
    ),
    ("string length", mutate("agents.0.length", "4.5"), r"agents\[0\].length: expected a number"),
    ("bool param", mutate("params.ttc_th", True), "params.ttc_th: expected a number"),
    (
        "NaN",
        '{"name": "d", "ego": "ego", "agents": [{"id": "ego", "length": 4.5, "width": 1.8, '
        '"t": [0, 0.1, 0.2], "x": [0, NaN, 2], "y": [0, 0, 0]}]}',
        r"agents\[0\].x\[1\]: NaN or inf",
    ),
    (
        "inf",
        '{"name": "d", "ego": "ego", "agents": [{"id": "ego", "length": 4.5, "width": 1.8, '
        '"t": [0, 0.1, 0.2], "x": [0, 1, 2], "y": [0, Infinity, 0]}]}',
        r"agents\[0\].y\[1\]: NaN or inf",
    ),
    ("unsorted", mutate("agents.1.t", [0, 0.2, 0.1]), r"agents\[1\].t\[2\]: timestamps not sorted"),
    ("duplicate", mutate("agents.1.t", [0, 0.1, 0.1]), r"agents\[1\].t\[2\]: duplicate timestamp"),
    ("lengths", mutate("agents.0.y", [0, 0]), r"agents\[0\].y: has 2 values but t has 3"),
    ("zero width", mutate("agents.0.width", 0), r"agents\[0\].width: must be > 0"),
    ("negative length", mutate("agents.1.length", -4), r"agents\[1\].length: must be > 0"),
    (
        "negative speed",
        mutate("agents.0.speed", [1, -1, 1]),
        r"agents\[0\].speed\[1\]: must be >= 0",
    ),
    (
        "empty track",
        mutate("agents.0", {"id": "ego", "length": 4.5, "width": 1.8, "t": [], "x": [], "y": []}),
        r"agents\[0\].t: empty track",
    ),
    ("unknown ego", mutate("ego", "nobody"), "ego.*unknown agent id 'nobody'"),
    ("duplicate id", mutate("agents.1.id", "ego"), r"agents\[1\]: duplicate agent id"),
    ("non-positive dt", mutate("params.dt", 0), "params.dt: must be > 0"),
    ("horizon below 2 dt", mutate("params.horizon", 0.1), "params.horizon: must be at least 2 dt"),
    ("bad method", mutate("params.method", "fast"), "params.method: must be one of"),
    ("malformed", '{"name": "demo", "ego": ', "malformed JSON"),
    ("truncated", json.dumps(MINIMAL)[:-40], "malformed JSON"),
    ("not an object", "[1, 2]", "expected a JSON object"),
]


@pytest.mark.parametrize("data, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_is_a_clear_error(tmp_path, data, message):
    p = write(tmp_path, data)
    with pytest.raises(ScenarioError, match=message) as info:
        load_scenario(p)
    assert str(info.value).startswith(str(p))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("data, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_cli_exits_2_with_one_line_naming_the_problem(tmp_path, capsys, data, message):
    from trajeval_viz.cli import main

    p = write(tmp_path, data)
    assert main(["evaluate", str(p)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert re.match(rf"trajeval-viz: error: {re.escape(str(p))}: .*{message}", err), err


@pytest.mark.parametrize("data, message", [b[1:] for b in BAD[::9]], ids=[b[0] for b in BAD[::9]])
def test_a_real_process_exits_2_without_a_traceback(tmp_path, data, message):
    p = write(tmp_path, data)
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "evaluate", str(p)], capture_output=True, text=True
    )
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(message, lines[0]), out.stderr
    assert "Traceback" not in out.stderr


def test_missing_file_and_unknown_format(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.json")
    (tmp_path / "x.txt").write_text("hi")
    with pytest.raises(ScenarioError, match="unknown format '.txt'"):
        load_scenario(tmp_path / "x.txt")
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


def test_round_trip_and_no_silent_overwrite(tmp_path):
    sc = load_scenario(Path(tv.data.DATA_DIR) / "intersection_yield.json")
    out = tmp_path / "copy.json"
    save_native(sc, out)
    again = load_scenario(out)
    assert again.ids == sc.ids and again.params == sc.params
    np.testing.assert_allclose(again.agent("ego").x, sc.agent("ego").x, atol=1e-6)
    np.testing.assert_allclose(again.path, sc.path, atol=1e-6)
    before = out.read_bytes()
    with pytest.raises(FileExistsError):
        save_native(sc, out)
    assert out.read_bytes() == before


def test_bundled_names_are_the_bundled_files_and_a_real_file_wins(tmp_path, monkeypatch):
    from trajeval_viz.scenario.load import BUNDLED

    assert set(BUNDLED) == {p.stem for p in trajeval_viz.data.DATA_DIR.glob("*.json")}
    for name in BUNDLED:
        assert load_scenario(name).source == str(trajeval_viz.data.DATA_DIR / f"{name}.json")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "straight_road").write_text("{}")  # a file of that name, without suffix
    with pytest.raises(ScenarioError, match=r"^straight_road: unknown format ''"):
        load_scenario("straight_road")


def test_median_equals_numpy_median():
    """model.median (per agent, without numpy's per-call overhead) is np.median,
    bit for bit, for odd and even counts, ties and negative values."""
    from trajeval_viz.scenario.model import median

    rng = np.random.default_rng(3)
    for n in range(1, 60):
        for values in (
            rng.normal(0, 100, n),
            rng.integers(-3, 3, n).astype(float),
            np.diff(np.cumsum(rng.uniform(0.09, 0.11, n + 1))),
        ):
            assert median(values) == float(np.median(values)), (n, values)

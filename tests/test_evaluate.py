"""evaluate(): time alignment, summaries, JSON, and the bundled scenarios."""

import json
import subprocess
import sys

import jsonschema
import numpy as np
import pyarrow.parquet as pq
import pytest
import trajeval_viz.data
from shared_data import AV2_SCENARIO, needs_av2

import trajeval_viz as tv
import trajeval_viz.path
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scenario import ScenarioError, load_scenario, scenario_from_dict

DATA = trajeval_viz.data.DATA_DIR


def agent(agent_id, t, x, y, **kw):
    return {
        "id": agent_id,
        "length": 4.5,
        "width": 1.8,
        "t": list(t),
        "x": list(x),
        "y": list(y),
        **kw,
    }


def test_alignment_across_clocks_rates_and_lifetimes():
    t_ego = np.arange(0, 10.0001, 0.1)
    t_opp = np.arange(2.05, 6.0, 0.25)  # another clock (offset), 4 Hz, appears late, leaves early
    sc = scenario_from_dict(
        {
            "name": "a",
            "ego": "ego",
            "agents": [
                agent("ego", t_ego, 5 * t_ego, 0 * t_ego),
                agent("opp", t_opp, 5 * t_opp, 3 + 0 * t_opp),
                agent("never", [20.0, 20.5, 21.0], [0, 1, 2], [50, 50, 50]),
            ],
        },
        "mem",
    )
    ev = evaluate(sc, method="exact")
    pair = ev.pair("opp")
    assert pair.span[0] >= 2.05 - 1e-9 and pair.span[1] <= t_opp[-1] + 1e-9
    np.testing.assert_allclose(pair.t, t_ego[(t_ego >= 2.05) & (t_ego <= t_opp[-1] + 1e-9)])
    # interpolated onto the ego grid: both drive side by side at 5 m/s, 3 m apart
    gap = 3 - 2 * (0.9 + 0.5)
    np.testing.assert_allclose(pair.int, -gap, atol=1e-9)
    never = ev.pair("never")
    assert never.t.size == 0 and never.max_int is None and never.c_safe is None
    d = ev.to_dict()
    assert d["pairs"][1]["max_int"] is None and d["pairs"][1]["span"] is None


def test_gaps_in_a_track_are_not_bridged():
    t_ego = np.arange(0, 6.0001, 0.1)
    t_opp = np.r_[np.arange(0, 2.0001, 0.1), np.arange(4.0, 6.0001, 0.1)]
    sc = scenario_from_dict(
        {
            "name": "g",
            "ego": "ego",
            "agents": [
                agent("ego", t_ego, t_ego, 0 * t_ego),
                agent("opp", t_opp, t_opp, 10 + 0 * t_opp),
            ],
        },
        "mem",
    )
    t = evaluate(sc).pair("opp").t
    assert not ((t > 2.05) & (t < 3.95)).any()
    assert t.size == 21 + 21


def test_summaries_and_json_equal_cli(tmp_path):
    sc = load_scenario(DATA / "intersection_yield.json")
    ev = evaluate(sc)
    pair = ev.pair("opponent")
    assert pair.max_int > 0 and pair.overlap_s > 0 and pair.min_gap == 0
    assert pair.t_max_int == pytest.approx(pair.t[np.argmax(pair.int)])
    assert ev.c_safe == pytest.approx(float(tv.beta(pair.max_int)))
    assert ev.q == pytest.approx(
        float(
            ev.objective.time_term
            + ev.objective.safety_term
            + ev.objective.longi_penalty
            + ev.objective.lat_penalty
        )
    )
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "evaluate", "--format", "json"],
        capture_output=True,
        text=True,
        check=True,
    )
    cli = json.loads(out.stdout)
    assert set(cli) == {"scenario", "ego", "params", "pairs", "comfort", "t_global", "c_safe", "q"}
    assert set(cli["comfort"]) == {"j_long_max", "j_lat_max", "c_longi", "c_lat"}
    assert {"other", "t", "int", "max_int", "t_max_int", "overlap"} <= set(cli["pairs"][0])
    assert cli == json.loads(json.dumps(ev.to_dict()))


def test_explain_says_why_q_is_what_it_is():
    ev = evaluate(load_scenario(DATA / "intersection_yield.json"))
    pair = ev.pair("opponent")
    assert ev.explain() == (
        "Safety (w2·C_safe) dominates Q (100%). The worst interaction is with opponent at "
        f"t = {pair.t_max_int:.2f} s: their zones overlap by {pair.max_int:.4g} m², "
        f"overlapping for {pair.overlap_s:.2f} s."
    )
    jerky = evaluate(load_scenario(DATA / "intersection_yield.json"), tau_lat=0.1, ttc_th=0.1)
    assert jerky.worst.max_int < 0 and "stay" in jerky.explain()
    assert f"lateral jerk exceeds its threshold by {jerky.c_lat:.4g} m/s³" in jerky.explain()
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "evaluate"], capture_output=True, text=True
    )
    assert "why: Safety (w2·C_safe) dominates Q (100%)" in out.stdout


def test_overrides_change_the_result():
    sc = load_scenario(DATA / "intersection_yield.json")
    base = evaluate(sc).pair("opponent").max_int
    bigger = evaluate(sc, ttc_th=3.0).pair("opponent").max_int
    assert bigger > base
    exact = evaluate(sc, method="exact", beta={"M": 2.0})
    assert exact.params.beta.M == 2.0 and exact.params.beta.p == 5.0
    with pytest.raises(ScenarioError, match="unknown parameter"):
        evaluate(sc, ttc=1.0)
    with pytest.raises(ScenarioError, match="own opponent"):
        evaluate(sc, others=["ego"])


def test_candidates_are_never_opponents():
    sc = load_scenario(DATA / "left_turn_profiles.json")
    assert evaluate(sc).pairs == ()
    comfort = {a: evaluate(sc, ego=a).c_lat + 0.9 for a in sc.ids}
    assert comfort["conservative"] < 0.9 and comfort["balanced"] < 0.9 < comfort["assertive"]


@needs_av2
def test_savgol_smoothing_on_recorded_data():
    sc = load_scenario(AV2_SCENARIO)
    raw = evaluate(sc, smoothing="none")
    smooth = evaluate(sc)
    assert sc.params.smoothing == "savgol"
    assert np.median(np.abs(raw.j_long)) > 10
    assert np.median(np.abs(smooth.j_long)) < 2


def test_bundled_scenarios_are_reproducible(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "trajeval_viz.data.generate", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    schema = json.loads((DATA.parent / "docs" / "scenario.schema.json").read_text())
    names = sorted(p.name for p in tmp_path.glob("*.json"))
    assert names == sorted(p.name for p in DATA.glob("*.json"))
    for name in names:
        assert (tmp_path / name).read_text() == (DATA / name).read_text(), name
        jsonschema.validate(json.loads((DATA / name).read_text()), schema)
    examples = tmp_path / "examples"
    csv_name, parquet_name = "straight_road.csv", "scenario_straight_road.parquet"
    assert sorted(p.name for p in examples.iterdir()) == sorted([csv_name, parquet_name])
    assert (examples / csv_name).read_text() == (DATA / "examples" / csv_name).read_text()
    new, committed = examples / parquet_name, DATA / "examples" / parquet_name
    assert pq.read_table(new).equals(pq.read_table(committed))  # bytes name pyarrow's version


def test_the_dataset_layout_examples_read_as_their_source():
    native = load_scenario(DATA / "straight_road.json")
    tracks = load_scenario(DATA / "examples" / "straight_road.csv", smoothing="none")
    av2 = load_scenario(DATA / "examples" / "scenario_straight_road.parquet", smoothing="none")
    assert [a.id for a in tracks.agents] == ["1", "2", "3"] and tracks.ego == "1"
    assert av2.ego == "AV" and load_scenario(av2.source, ego="focal").ego == "overtaker"
    expected = evaluate(native)
    for sc, other in ((tracks, "3"), (av2, "overtaker")):
        ev = evaluate(sc)
        assert ev.pair(other).max_int == pytest.approx(expected.pair("overtaker").max_int, rel=1e-3)
        assert ev.t_global == pytest.approx(expected.t_global)


def test_default_scenario_is_the_papers_case():
    sc = load_scenario(DATA / "intersection_yield.json")
    assert sc.path is not None and sc.params.horizon == 30.0
    ev = evaluate(sc)
    assert ev.c_longi <= 0 and ev.c_lat <= 0  # comfortable at constant speed: only safety fails
    # the path's curvature is continuous (no jumps between samples)
    path = tv.path.ReferencePath(sc.path)
    k = path.curvature(np.linspace(0, path.length, 4000))
    assert np.abs(np.diff(k)).max() < 5e-3 and np.abs(k).max() == pytest.approx(0.1, abs=0.01)

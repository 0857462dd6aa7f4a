"""evaluate(): time alignment, summaries, JSON, and the bundled scenarios."""

import json
import subprocess
import sys

import jsonschema
import numpy as np
import pyarrow.parquet as pq
import pytest
import trajeval_viz.data
from hand import T_HAND, side_by_side
from shared_data import AV2_SCENARIO, needs_av2

import trajeval_viz as tv
import trajeval_viz.path
from trajeval_viz.evaluation import evaluate, overlap_seconds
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
    # the paper's shaping for an overlap A > 0, C_safe = M exp(p A / M) (M 1, p 5), and
    # Q = w1 T_global + w2 C_safe + psi(C_longi) + psi(C_lat) with both comfort
    # constraints met (psi = 0 below 0) and T_global the ego track's duration, read
    # from the file
    raw = json.loads((DATA / "intersection_yield.json").read_text())
    t_ego = next(a["t"] for a in raw["agents"] if a["id"] == raw["ego"])
    assert ev.c_longi < 0 and ev.c_lat < 0 and ev.params.w1 == ev.params.w2 == 1.0
    assert ev.c_safe == pytest.approx(np.exp(5 * pair.max_int), rel=1e-12)
    assert ev.q == pytest.approx(t_ego[-1] - t_ego[0] + np.exp(5 * pair.max_int), rel=1e-12)
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "evaluate", "--format", "json"],
        capture_output=True,
        text=True,
        check=True,
    )
    cli = json.loads(out.stdout)
    assert set(cli) == {
        "scenario",
        "file",
        "ego",
        "params",
        "pairs",
        "comfort",
        "t_global",
        "c_safe",
        "q",
    } | {"jerk_noise_warning"}
    assert set(cli["comfort"]) == {"j_long_max", "j_lat_max", "c_longi", "c_lat"} | {
        "course_from",
        "smoothing",
    }
    assert {"other", "type", "t", "int", "max_int", "t_max_int", "overlap"} <= set(cli["pairs"][0])
    assert cli == json.loads(json.dumps(ev.to_dict() | {"jerk_noise_warning": None}))
    assert cli["file"] == str(ev.scenario.source)
    assert cli["file"].endswith("intersection_yield.json")


def test_explain_says_why_q_is_what_it_is():
    ev = evaluate(load_scenario(DATA / "intersection_yield.json"))
    pair = ev.pair("opponent")
    assert ev.explain() == (
        "Safety (w2·C_safe) dominates Q (100%). The worst interaction is with opponent at "
        f"t = {pair.t_max_int:.2f} s: their zones overlap by {pair.max_int:.4g} m² (paper "
        f"method), overlapping for {pair.overlap_s:.2f} s."
    )
    jerky = evaluate(load_scenario(DATA / "intersection_yield.json"), tau_lat=0.1, ttc_th=0.1)
    assert jerky.worst.max_int < 0 and "stay" in jerky.explain()
    # a sampled method's value is said to be that method's; the exact method's is not
    assert "apart at the closest (paper method)" in jerky.explain()
    exact = evaluate(load_scenario(DATA / "intersection_yield.json"), method="exact")
    assert "(exact method)" not in exact.explain() and "m² (" not in exact.explain()
    assert f"|j_lat| exceeds τ by {jerky.c_lat:.4g} m/s³" in jerky.explain()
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


def test_the_footprint_override_replaces_every_agents_length_and_width():
    sc = scenario_from_dict(side_by_side(), "mem")
    ev = evaluate(sc)
    gaps = {o: -ev.pair(o).int for o in "bcd"}
    for o, gap in {"b": 1.0, "c": 7.6, "d": 10.0}.items():
        np.testing.assert_allclose(gaps[o], gap, atol=1e-9)  # exact method, well separated
    # width 2.4 for all: ry = 1.7, a-b 4 - 3.4 = 0.6, a-c 10 - 3.4 = 6.6; rx unchanged
    wide = evaluate(sc, width=2.4)
    for o, gap in {"b": 0.6, "c": 6.6, "d": 10.0}.items():
        np.testing.assert_allclose(-wide.pair(o).int, gap, atol=1e-9)
    # length 2 for all: rx = 8.5, a-d 30 - 17 = 13; ry unchanged
    short = evaluate(sc, length=2.0)
    for o, gap in {"b": 1.0, "c": 7.6, "d": 13.0}.items():
        np.testing.assert_allclose(-short.pair(o).int, gap, atol=1e-9)
    np.testing.assert_allclose(short.ego_zone.rx, 8.5, rtol=1e-12)
    np.testing.assert_allclose(wide.ego_zone.ry, 1.7, rtol=1e-12)


def test_overlap_s_counts_overlapping_steps_times_the_tracks_dt():
    """dt 0.2 s (not the planner's 0.1): a in its lane at 5 m/s (rx 2 + 7.5 = 9.5),
    e 40 m behind it at 10 m/s (rx 2 + 15 = 17), dx = 5 t - 40. The zones overlap
    while |dx| < 26.5, for 2.7 < t < 13.3: the samples 2.8 ... 13.2, 53 of them, 10.6 s."""
    t = np.round(np.arange(0, 16.0001, 0.2), 10)
    sc = scenario_from_dict(
        {
            "name": "o",
            "ego": "a",
            "agents": [
                {**agent("a", t, 5 * t, 0 * t), "length": 4.0},
                {**agent("e", t, 10 * t - 40, 0 * t), "length": 4.0},
            ],
            "params": {"method": "exact"},
        },
        "mem",
    )
    pair = evaluate(sc).pair("e")
    np.testing.assert_array_equal(pair.t[pair.overlap], t[14:67])  # 2.8 ... 13.2
    assert pair.overlap_s == pytest.approx(53 * 0.2, rel=1e-12)
    assert pair.to_dict()["overlap_s"] == pytest.approx(10.6, rel=1e-12)


def test_overlap_s_never_exceeds_the_time_the_pair_is_sampled():
    """Zones overlapping at every one of 21 samples over 0 ... 2 s overlap for the
    2.00 s the track lasts (not 21 x 0.1 s); one interior overlapping sample stands
    for one step; a gap in the data (two samples 1 s apart) adds at most one step."""
    t = np.round(np.arange(0, 2.0001, 0.1), 10)
    sc = scenario_from_dict(
        {
            "name": "o",
            "ego": "a",
            "agents": [agent("a", t, 5 * t, 0 * t), agent("e", t, 5 * t + 3, 0 * t)],
        },
        "mem",
    )
    pair = evaluate(sc).pair("e")
    assert pair.overlap.all()
    assert pair.overlap_s == pytest.approx(2.0, rel=1e-12)
    one = np.zeros(t.size, bool)
    one[7] = True
    assert overlap_seconds(t, one, 0.1) == pytest.approx(0.1, rel=1e-9)
    gappy = np.array([0.0, 0.1, 0.2, 1.2, 1.3])
    assert overlap_seconds(gappy, np.ones(5, bool), 0.1) == pytest.approx(0.4, rel=1e-9)
    assert overlap_seconds(gappy, np.ones(5, bool), 0.1) <= gappy[-1] - gappy[0]


def test_a_single_missing_sample_is_bridged_two_are_not():
    """The usual step is 0.1 s; a gap of 0.2 s (one sample missing) is within 2.5
    steps and interpolated, 0.3 s (two missing) is not. Linear motion, so the
    interpolated opponent is exactly where it would have been: gap 4 - 2.8 = 1.2 m."""
    t = T_HAND
    one = np.delete(t, 20)  # 2.0 s missing
    two = np.delete(t, [20, 21])  # 2.0 and 2.1 s missing
    sc = scenario_from_dict(
        {
            "name": "m",
            "ego": "a",
            "agents": [
                agent("a", t, 5 * t, 0 * t),
                agent("one", one, 5 * one, 0 * one + 4),
                agent("two", two, 5 * two, 0 * two - 4),
            ],
            "params": {"method": "exact"},
        },
        "mem",
    )
    ev = evaluate(sc)
    bridged = ev.pair("one")
    np.testing.assert_allclose(bridged.t, t, atol=1e-12)  # 2.0 s included
    np.testing.assert_allclose(bridged.int, -1.2, atol=1e-9)
    unbridged = ev.pair("two").t
    assert not np.isclose(unbridged, 2.0).any() and not np.isclose(unbridged, 2.1).any()
    assert unbridged.size == t.size - 2


@pytest.mark.parametrize("given_heading", [False, True], ids=["from-positions", "recorded"])
def test_an_ego_starting_from_standstill_keeps_its_first_moving_course(given_heading):
    """Standing for 1 s, then driving north with v = (t - 1)^2 (for t >= 1): the course
    is north (pi/2) throughout, also on the standing samples (whatever heading is
    recorded there), so j_lat = 2 v' psi' + v psi'' = 0. j_long = v'' = 2 m/s^3 where
    the three-point stencil sees only the parabola (t >= 1.1 s)."""
    t = T_HAND
    s = np.where(t >= 1.0, (t - 1.0) ** 3 / 3, 0.0)  # ds/dt = v
    v = np.where(t >= 1.0, (t - 1.0) ** 2, 0.0)
    ego = agent("ego", t, 0 * t + 3.0, s, speed=list(v))
    if given_heading:
        ego["heading"] = list(np.where(v < 0.1, 0.3, np.pi / 2))  # parked askew
    sc = scenario_from_dict({"name": "s", "ego": "ego", "agents": [ego]}, "mem")
    ev = evaluate(sc)
    if not given_heading:  # the standing zone points where the ego will drive
        np.testing.assert_allclose(sc.agent("ego").heading, np.pi / 2, atol=1e-12)
        np.testing.assert_allclose(ev.ego_zone.theta, np.pi / 2, atol=1e-12)
    np.testing.assert_allclose(ev.course, np.pi / 2, atol=1e-12)
    np.testing.assert_allclose(ev.j_lat, 0.0, atol=1e-9)
    np.testing.assert_allclose(ev.j_long[t >= 1.15], 2.0, rtol=1e-9)
    assert ev.c_lat == pytest.approx(-0.9, abs=1e-9)


def test_savgol_smoothing_is_a_local_least_squares_fit():
    """Savitzky-Golay is, by definition, a least-squares polynomial of savgol_order
    fitted to each savgol_window samples, evaluated at the centre (mode interp: the
    first and last windows' fits evaluated at the edge samples). Built here from
    np.linalg.lstsq on a speed ramp with +-0.05 m/s alternating noise: raw, the
    noise's second difference is 4 * 0.05 / dt^2 = 20 m/s^3; smoothed, a ramp is
    reproduced exactly and the noise shrinks."""
    t = np.round(np.arange(0, 6.0001, 0.1), 10)
    noise = 0.05 * (-1.0) ** np.arange(t.size)
    v = 4.0 + 0.5 * t + noise
    ego = agent("ego", t, np.cumsum(v) * 0.1, 0 * t, speed=list(v), heading=list(0 * t))
    sc = scenario_from_dict({"name": "n", "ego": "ego", "agents": [ego]}, "mem")
    window, order = 11, 2
    smooth = evaluate(sc, smoothing="savgol", savgol_window=window, savgol_order=order)
    raw = evaluate(sc, smoothing="none")
    half = window // 2
    offsets = np.arange(-half, half + 1) * 0.1
    vander = np.vander(offsets, order + 1, increasing=True)
    expected = np.empty_like(v)
    for i in range(t.size):
        centre = min(max(i, half), t.size - 1 - half)
        coef = np.linalg.lstsq(vander, v[centre - half : centre + half + 1], rcond=None)[0]
        expected[i] = np.polyval(coef[::-1], (i - centre) * 0.1)
    # an 11 x 3 least-squares problem with condition number ~20: 1e-12 is ample
    np.testing.assert_allclose(smooth.speed, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(raw.speed, v, rtol=0, atol=0)
    assert np.abs(raw.j_long[2:-2]).min() == pytest.approx(20.0, rel=1e-9)
    assert np.abs(smooth.j_long).max() < 0.2 * np.abs(raw.j_long).max()

"""The table of surrogate safety measures on every evaluated pair: the API, the
JSON, the CLI, the batch columns, ``top --by``, the moments and the switch."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from shared_data import SHARED
from trajeval_viz.data import DEFAULT_SCENARIO

import trajeval_viz as tv
from trajeval_viz.batch import COLUMNS, NUMERIC, pair_rows, top
from trajeval_viz.cli import main
from trajeval_viz.measures import MEASURES, SERIES, SUMMARY_KEYS
from trajeval_viz.moments import named_moments
from trajeval_viz.safety.encroachment import pet
from trajeval_viz.safety.steps import AgentStates as Track


@pytest.fixture(scope="module")
def ev():
    return tv.evaluate(tv.load_scenario(DEFAULT_SCENARIO))


def test_every_pair_carries_the_ttc_of_each_ego_step(ev):
    sc = ev.scenario
    ego = sc.agent(ev.ego)
    for pr in ev.pairs:
        other = sc.agent(pr.other)
        assert pr.ttc.shape == pr.t.shape
        # the per-step TTC is tv.ttc of the two states at that step, recomputed here
        x, y, h, v = (
            np.interp(pr.t, other.t, a) for a in (other.x, other.y, other.heading, other.speed)
        )
        s = pr.steps
        want = tv.ttc(
            ego.x[s], ego.y[s], ego.heading[s], ego.speed[s], ego.length, ego.width,
            x, y, h, v, other.length, other.width,
        )  # fmt: skip
        np.testing.assert_array_equal(pr.ttc, want)
        k = int(np.argmin(pr.ttc))
        assert pr.min_ttc == pr.ttc[k] and pr.t_min_ttc == pr.t[k]
        assert pr.drac_max == pytest.approx(float(np.max(pr.drac)))


def test_the_summaries_and_series_follow_the_table(ev):
    d = ev.to_dict()
    for pr, pd in zip(ev.pairs, d["pairs"], strict=True):
        for m in MEASURES:
            assert pd[m.key] == getattr(pr, m.key)
            if m.series:
                assert len(pd[m.series]) == len(pd["t"])
    assert set(SUMMARY_KEYS) <= set(d["pairs"][0])
    assert d["pairs"][0]["max_int"] == ev.pairs[0].max_int  # the existing keys are kept
    rows = pair_rows(ev, "s")
    assert all(k in COLUMNS and k in NUMERIC for k in SUMMARY_KEYS)
    assert rows[0]["min_ttc"] == ev.pairs[0].min_ttc


def test_the_pet_of_a_pair_is_that_of_the_two_whole_tracks(ev):
    sc = ev.scenario
    pr = ev.pairs[0]

    def track(a):
        return Track(a.t, a.x, a.y, a.heading, a.speed, np.float64(a.length), np.float64(a.width))

    want = pet(track(sc.agent(ev.ego)), track(sc.agent(pr.other)))
    assert pr.pet == want.value and pr.t_pet == want.t
    assert 0 < pr.pet < math.inf  # the bundled scenario: the ego crosses ahead of the opponent


def test_measures_off_leaves_the_json_as_it_was(ev):
    off = tv.evaluate(tv.load_scenario(DEFAULT_SCENARIO), measures=False)
    d = off.to_dict()
    assert not (set(SUMMARY_KEYS) | set(SERIES)) & set(d["pairs"][0])
    assert "measures" not in ev.to_dict()["params"] and d["params"]["measures"] is False
    assert off.pairs[0].ttc is None and off.pairs[0].min_ttc is None
    assert off.q == ev.q and off.pairs[0].max_int == ev.pairs[0].max_int
    row = pair_rows(off, "s")[0]
    assert row["min_ttc"] is None and row["max_int"] == ev.pairs[0].max_int


def test_cli_json_table_and_switch(capsys):
    assert main(["evaluate", "--format", "json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["pairs"][0]["min_ttc"] > 0 and len(d["pairs"][0]["ttc"]) == len(d["pairs"][0]["t"])
    assert main(["evaluate"]) == 0
    table = capsys.readouterr().out
    for m in MEASURES:
        assert f"{m.label} ({m.unit})" in table
    assert main(["evaluate", "--set", "measures=false"]) == 0
    assert "min TTC" not in capsys.readouterr().out
    assert main(["evaluate", "--set", "measures=maybe"]) == 2
    assert "measures" in capsys.readouterr().err


def test_top_ranks_a_measure_worst_first(tmp_path, capsys):
    results = tmp_path / "r.csv"
    lines = [",".join(COLUMNS)]
    for name, ttc, t in (("a", 4.0, 1.0), ("b", 0.5, 2.0), ("c", "inf", ""), ("d", 2.0, 3.0)):
        row = dict.fromkeys(COLUMNS, "")
        row.update(scenario=f"{name}.json", ego="e", other=name, min_ttc=ttc, t_min_ttc=t)
        row.update(method="paper", params="{}", max_int=-1.0, t_max_int=9.0)
        lines.append(",".join(str(row[c]) for c in COLUMNS))
    results.write_text("\n".join(lines) + "\n")
    ranked = [r["other"] for r in top(results, by="min_ttc", n=4)]
    assert ranked == ["b", "d", "a", "c"]  # smallest TTC first, inf last
    assert main(["top", str(results), "--by", "min_ttc", "-n", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[2].strip().endswith("--against b --time 2.00")  # at the time of the min TTC
    assert main(["top", str(results), "--by", "pet"]) == 0


def test_the_min_ttc_and_min_pet_are_named_moments(ev):
    moments = {m.key: m for m in named_moments(ev)}
    worst = min(ev.pairs, key=lambda p: p.min_ttc)
    assert moments["min_ttc"].t == worst.t_min_ttc and moments["min_ttc"].label == "min TTC"
    assert moments["pet"].t == ev.pairs[0].t_pet and moments["pet"].label == "min PET"


def test_headway_to_a_vehicle_ahead_on_the_egos_path():
    # the ego at 10 m/s behind a leader at 8 m/s, 30 m ahead centre to centre, both 4 m long
    t = np.arange(0.0, 5.01, 0.1)
    data = {
        "name": "follow",
        "ego": "ego",
        "agents": [
            {"id": "ego", "length": 4.0, "width": 2.0, "t": t.tolist(), "x": (10 * t).tolist(),
             "y": [0.0] * t.size, "heading": [0.0] * t.size, "speed": [10.0] * t.size},
            {"id": "lead", "length": 4.0, "width": 2.0, "t": t.tolist(),
             "x": (30 + 8 * t).tolist(), "y": [0.5] * t.size, "heading": [0.0] * t.size,
             "speed": [8.0] * t.size},
            {"id": "side", "length": 4.0, "width": 2.0, "t": t.tolist(),
             "x": (20 + 8 * t).tolist(), "y": [3.5] * t.size, "heading": [0.0] * t.size,
             "speed": [8.0] * t.size},
        ],
    }  # fmt: skip
    from trajeval_viz.scenario.native import scenario_from_dict

    ev = tv.evaluate(scenario_from_dict(data, "follow.json"))
    lead, side = ev.pair("lead"), ev.pair("side")
    gap = 30 + 8 * t - 10 * t - 4  # bumper to bumper
    np.testing.assert_allclose(lead.headway, gap, atol=1e-9)
    np.testing.assert_allclose(lead.time_headway, gap / 10, atol=1e-9)
    assert lead.min_headway == pytest.approx(gap[-1]) and lead.t_min_headway == pytest.approx(5.0)
    assert lead.min_ttc == pytest.approx(gap[-1] / 2)  # closing at 2 m/s, least at the end
    assert np.isinf(side.headway).all() and side.min_headway == math.inf  # the next lane
    assert side.t_min_headway is None and side.pet == math.inf


def brute_headway(px, py, heading, s_ego, el, ew, x, y, length, width):
    """Headway by brute force: every point against every segment of the path
    continued 100 m straight along the last heading, the nearest one (least arc
    length on a tie)."""
    u = np.array([math.cos(heading), math.sin(heading)])
    px, py = np.append(px, px[-1] + 100 * u[0]), np.append(py, py[-1] + 100 * u[1])
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))])
    out = np.full(len(x), math.inf)
    for k in range(len(x)):
        best = None
        for j in range(px.size - 1):
            d = np.array([px[j + 1] - px[j], py[j + 1] - py[j]])
            if d @ d == 0:
                continue
            f = min(max(((x[k] - px[j]) * d[0] + (y[k] - py[j]) * d[1]) / (d @ d), 0.0), 1.0)
            dist = math.hypot(x[k] - px[j] - f * d[0], y[k] - py[j] - f * d[1])
            if best is None or dist < best[0]:
                best = (dist, arc[j] + f * math.sqrt(d @ d))
        dist, s = best
        if s > s_ego[k] and dist <= (ew + width[k]) / 2:
            out[k] = max(s - s_ego[k] - (el + length[k]) / 2, 0.0)
    return out


def test_headway_matches_a_brute_force_nearest_point_on_random_paths():
    from trajeval_viz.safety.headway import agent_path, headway

    rng = np.random.default_rng(3)
    for _ in range(30):
        n = int(rng.integers(2, 40))
        heading = rng.uniform(-np.pi, np.pi) + np.cumsum(rng.normal(0, 0.3, n))
        step = rng.uniform(0.0, 3.0, n) * (rng.uniform(0, 1, n) > 0.2)  # standing steps too
        step[1] = max(step[1], 0.5)  # it moves at least once
        px = np.cumsum(step * np.cos(heading))
        py = np.cumsum(step * np.sin(heading))
        m = 200
        at = rng.integers(0, n, m)
        x = px[at] + rng.normal(0, 4, m) + rng.uniform(0, 30) * rng.integers(0, 2, m)
        y = py[at] + rng.normal(0, 4, m)
        length, width = rng.uniform(0.5, 15, m), rng.uniform(0.5, 3.5, m)
        path = agent_path(px, py, heading)
        s_ego = path.sample_arc[rng.integers(0, n, m)]
        got = headway(path, s_ego, 4.5, 1.8, x, y, length, width)
        want = brute_headway(px, py, heading[-1], s_ego, 4.5, 1.8, x, y, length, width)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_headway_on_a_path_that_doubles_back_takes_the_first_pass():
    """A vehicle as near to the path's way out as to its way back is on the way out
    (the least arc length of its nearest points)."""
    from trajeval_viz.safety.headway import agent_path, headway

    path = agent_path(np.array([0.0, 10.0, 0.0]), np.zeros(3), np.zeros(3))  # out and back
    got = headway(path, np.array([0.0, 7.0]), 2.0, 2.0, [5.0, 5.0], [0.0, 0.0], 2.0, 2.0)
    assert got[0] == 3.0  # s = 5 on the way out, less the half lengths
    assert got[1] == math.inf  # behind the ego at s = 7, though it meets it again at s = 15


def test_a_path_that_ends_standing_or_never_moves_goes_on_along_its_heading():
    """An ego that stops (its last steps of zero length, or a jitter of 1 mm
    sideways) or stands throughout still sees the vehicle standing ahead of it:
    the path goes on along its last heading."""
    from trajeval_viz.safety.headway import agent_path, headway

    stops = agent_path(np.array([0.0, 5.0, 10.0, 10.0, 10.0]), np.zeros(5), np.zeros(5))
    assert headway(stops, [10.0], 4.0, 2.0, [30.0], [0.0], [4.0], [2.0])[0] == 16.0
    y = np.array([0.0, 0.0, 0.0, 0.001, 0.0])
    jitters = agent_path(np.array([0.0, 5.0, 10.0, 10.0, 10.0]), y, np.zeros(5))
    at_end = jitters.sample_arc[-1:]  # 10.002 m: the jitter counts in the arc length
    assert headway(jitters, at_end, 4.0, 2.0, [30.0], [0.0], [4.0], [2.0])[0] == pytest.approx(16.0)
    stands = agent_path(np.full(4, 3.0), np.full(4, 1.0), np.full(4, np.pi / 2))  # faces north
    assert headway(stands, [0.0], 4.0, 2.0, [3.0], [11.0], [4.0], [2.0])[0] == pytest.approx(6.0)
    assert headway(stands, [0.0], 4.0, 2.0, [13.0], [1.0], [4.0], [2.0])[0] == math.inf


GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"


@pytest.mark.shared_data(GAR, f"CommonRoad reference file {GAR}")
def test_the_crime_figures_of_deu_gar_ego_200_against_202():
    """CommonRoad-CriMe's published values at t = 0: headway 22.16 m (along the lane)
    and TTC 3.7 s (its lane-based constant-acceleration TTC). Both vehicles keep
    their speed here (16 and 10 m/s), so the lane-based TTC is the headway over the
    closing speed; the 2-D TTC of the boxes and the headway along the ego's own
    path differ from them only by the lane's curvature (docs/metrics.md)."""
    ev = tv.evaluate(tv.load_scenario(GAR), ego="200")
    pr = ev.pair("202")
    assert pr.t[0] == 0.0
    assert pr.headway[0] == pytest.approx(22.16, abs=0.2)  # ours 22.31 m
    assert pr.ttc[0] == pytest.approx(3.7, abs=0.05)  # ours 3.712 s
    assert pr.time_headway[0] == pytest.approx(pr.headway[0] / 16.0)


def test_the_spatial_hash_misses_no_segment_within_reach():
    """near_segments and near_polyline (headway's and PET's cheap first pass) keep
    every (point, segment) pair and every point within reach of the polyline, on
    random polylines (short, long and zero-length segments) and points near the
    edge of the reach, against brute-force point-to-segment distances."""
    from trajeval_viz.safety.headway import near_polyline, near_segments

    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(2, 30))
        step = rng.choice([0.0, 0.3, 2.0, 40.0], n - 1) * rng.uniform(0.5, 1.0, n - 1)
        turn = np.cumsum(rng.normal(0, 1.0, n - 1))
        px = np.concatenate([[0.0], np.cumsum(step * np.cos(turn))]) + rng.uniform(-1e4, 1e4)
        py = np.concatenate([[0.0], np.cumsum(step * np.sin(turn))]) + rng.uniform(-1e4, 1e4)
        reach = float(rng.uniform(0.05, 5.0))
        m = 400  # about a reach from a point along a segment, in any direction
        at, f = rng.integers(0, n - 1, m), rng.uniform(0, 1, m)
        angle = rng.uniform(-np.pi, np.pi, m)
        r = reach * rng.uniform(0.9, 1.1, m)
        x = px[at] + f * (px[at + 1] - px[at]) + r * np.cos(angle)
        y = py[at] + f * (py[at + 1] - py[at]) + r * np.sin(angle)
        ax, ay = px[:-1], py[:-1]
        dx, dy = np.diff(px), np.diff(py)
        seg2 = np.maximum(dx * dx + dy * dy, 1e-300)
        u = np.clip(((x[:, None] - ax) * dx + (y[:, None] - ay) * dy) / seg2, 0, 1)
        d = np.hypot(x[:, None] - ax - u * dx, y[:, None] - ay - u * dy)  # (m, n - 1)
        q, j = near_segments(px, py, x, y, reach)
        found = np.zeros(d.shape, bool)
        found[q, j] = True
        assert not (d <= reach)[~found].any()
        assert near_polyline(px, py, x, y, reach)[(d <= reach).any(axis=1)].all()

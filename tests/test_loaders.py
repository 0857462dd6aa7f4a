"""INTERACTION and Argoverse 2 readers, on the real files and on files the tests write."""

import csv
import io
import json
import shutil
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from reference import reference_area
from shared_data import (
    AV2_MAP,
    AV2_SCENARIO,
    INTERACTION_CSV,
    needs_av2,
    needs_interaction,
)

import trajeval_viz as tv
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scenario import ScenarioError, load_scenario

HEADER = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n"


@needs_interaction
def test_interaction_real_file_and_map():
    sc = load_scenario(INTERACTION_CSV)
    assert sc.format == "interaction" and sc.ids == ["1", "2"] and sc.ego == "1"
    one = sc.agent("1")
    assert one.t.size == 100 and one.length == 4.0 and one.width == 1.8
    np.testing.assert_allclose(one.t[:2], [0.1, 0.2])
    np.testing.assert_allclose(one.speed[:3], 10.0)
    assert sc.params.smoothing == "savgol"
    assert sc.map is not None and len(sc.map.lanes) == 2
    # lat/lon projected to local metres: the road spans x ~ 1 ... 101 m
    left = sc.map.lanes[0].left
    assert 0.9 < left[:, 0].min() < 1.1 and 100 < left[:, 0].max() < 102
    ev = evaluate(sc)
    assert [p.other for p in ev.pairs] == ["2"]


def test_interaction_small_files(tmp_path):
    rows = "".join(f"7,{k},{100 * k},car,{k},0,10,0,0,4.5,1.8\n" for k in range(1, 21))
    rows += "".join(f"8,{k},{100 * k},car,30,{k - 10},0,10,1.5708,4.5,1.8\n" for k in range(5, 15))
    (tmp_path / "tracks.csv").write_text(HEADER + rows)
    sc = load_scenario(tmp_path / "tracks.csv", ego="8")
    assert sc.ego == "8" and sc.map is None
    pair = evaluate(sc).pairs[0]
    assert pair.other == "7" and pair.span == (0.5, 1.4)
    ped = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy\n" + "".join(
        f"P1,{k},{100 * k},pedestrian/bicycle,{0.1 * k},5,1,0\n" for k in range(1, 11)
    )
    (tmp_path / "pedestrian_tracks.csv").write_text(ped)
    p = load_scenario(tmp_path / "pedestrian_tracks.csv").agent("P1")
    assert (p.length, p.width) == (0.6, 0.6)


@pytest.mark.parametrize(
    "body, message",
    [
        ("7,1,100,car,1,0,10,0,0,4.5,1.8\n7,2,200,car,2,0", "line 3 has 6 fields.*truncated"),
        (
            "7,1,100,car,1,0,10,0,0,4.5,1.8\n7,2,200,car,abc,0,10,0,0,4.5,1.8\n",
            "x: expected a number, got 'abc' \\(line 3\\)",
        ),
        (
            "7,1,100,car,1,0,10,0,0,4.5,1.8\n7,2,100,car,2,0,10,0,0,4.5,1.8\n",
            r"track 7.t\[1, line 3\]: duplicate timestamp",
        ),
        (
            "7,1,100,car,1,0,10,0,0,4.5,1.8\n7,2,200,car,nan,0,10,0,0,4.5,1.8\n",
            "x: NaN or inf \\(line 3\\)",
        ),
        ("7,1,100,car,1,0,10,0,0,0,1.8\n", "track 7.length: must be > 0"),
        ("", "no track rows"),
    ],
)
def test_interaction_bad_input(tmp_path, body, message):
    (tmp_path / "t.csv").write_text(HEADER + body)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(tmp_path / "t.csv")


def test_interaction_wrong_header(tmp_path):
    (tmp_path / "t.csv").write_text("a,b,c\n1,2,3\n")
    with pytest.raises(ScenarioError, match="not an INTERACTION track file"):
        load_scenario(tmp_path / "t.csv")


@needs_av2
def test_av2_real_file_with_map():
    sc = load_scenario(AV2_SCENARIO)
    assert sc.format == "av2" and sc.ego == "AV" and len(sc.agents) == 58
    av = sc.agent("AV")
    assert av.t.size == 110 and av.t[-1] == pytest.approx(10.9)
    assert (av.length, av.width) == (4.5, 1.8)
    assert len(sc.map.lanes) == 71 and len(sc.map.areas) == 2
    assert load_scenario(AV2_SCENARIO, ego="focal").ego == "138951"
    ev = evaluate(sc)
    assert len(ev.pairs) == 57
    assert all(p.t.size <= 110 for p in ev.pairs)
    assert (
        np.isfinite(ev.q)
        and np.isfinite([p.max_int for p in ev.pairs if p.max_int is not None]).all()
    )


@needs_av2
def test_av2_map_beside_is_optional(tmp_path):
    shutil.copy(AV2_SCENARIO, tmp_path / AV2_SCENARIO.name)
    assert load_scenario(tmp_path / AV2_SCENARIO.name).map is None
    with pytest.raises(ScenarioError, match="Argoverse 2 map"):
        load_scenario(AV2_MAP)


def _av2_table(n: int = 30) -> pa.Table:
    t = np.arange(n)
    return pa.table(
        {
            "observed": [True] * 2 * n,
            "track_id": ["AV"] * n + ["42"] * n,
            "object_type": ["vehicle"] * n + ["bus"] * n,
            "object_category": [0] * 2 * n,
            "timestep": np.r_[t, t],
            "position_x": np.r_[1.0 * t, 20 - 0.5 * t],
            "position_y": np.r_[0 * t, 3 + 0 * t],
            "heading": np.r_[0 * t, np.pi + 0 * t],
            "velocity_x": np.r_[10 + 0 * t, -5 + 0 * t],
            "velocity_y": np.zeros(2 * n),
            "focal_track_id": ["42"] * 2 * n,
        }
    )


def test_av2_small_file_and_damage(tmp_path):
    f = tmp_path / "scenario_x.parquet"
    pq.write_table(_av2_table(), f)
    sc = load_scenario(f)
    assert sc.agent("42").length == 12.0
    np.testing.assert_allclose(sc.agent("AV").speed, 10.0)
    data = f.read_bytes()
    (tmp_path / "scenario_trunc.parquet").write_bytes(data[: len(data) // 2])
    with pytest.raises(ScenarioError, match="malformed parquet"):
        load_scenario(tmp_path / "scenario_trunc.parquet")
    pq.write_table(_av2_table().drop(["heading"]), tmp_path / "scenario_nohead.parquet")
    with pytest.raises(ScenarioError, match="heading: missing column"):
        load_scenario(tmp_path / "scenario_nohead.parquet")
    with pytest.raises(ScenarioError, match="unknown agent id 'nobody'"):
        load_scenario(f, ego="nobody")


@pytest.mark.parametrize("which", ["av2", "interaction", "native"])
def test_cli_on_every_format(which, tmp_path):
    if which == "av2":
        f = tmp_path / "scenario_x.parquet"
        pq.write_table(_av2_table(), f)
    elif which == "interaction":
        f = tmp_path / "tracks.csv"
        f.write_text(
            HEADER
            + "".join(
                f"7,{k},{100 * k},car,{k},0,10,0,0,4.5,1.8\n"
                f"8,{k},{100 * k},car,{20 - k},3,-10,0,3.14,4.5,1.8\n"
                for k in range(1, 21)
            )
        )
    else:
        f = None
    # the expected pair, by hand: two cars passing on parallel lines 3 m apart, their
    # zones aligned with the lines, so the gap is smallest when the centres are abreast:
    # D = 3 - (W1/2 + d_safe) - (W2/2 + d_safe) (the native one overlaps: ego yields late)
    runs = {}
    for fmt in ("table", "json", "csv"):
        cmd = (
            [sys.executable, "-m", "trajeval_viz", "evaluate"]
            + ([str(f)] if f else [])
            + ["--format", fmt]
        )
        out = subprocess.run(cmd, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        runs[fmt] = out.stdout
    got = json.loads(runs["json"])
    (pair,) = got["pairs"]
    if f is None:
        assert (got["ego"], pair["other"]) == ("ego", "opponent") and pair["max_int"] > 0
    else:
        sc = load_scenario(f)
        ego, other = {"av2": ("AV", "42"), "interaction": ("7", "8")}[which]
        assert (got["ego"], pair["other"]) == (ego, other)
        p = got["params"]
        ry = [sc.agent(a).width / 2 + p["d_safe"] for a in (ego, other)]
        abreast = {"av2": 1.3, "interaction": 1.0}[which]  # s: x1(t) = x2(t), to a step
        if which == "interaction":  # 1.8 m wide cars: a gap of 3 - 2 (0.9 + 0.5) = 0.2 m
            assert pair["max_int"] == pytest.approx(-(3.0 - sum(ry)), abs=0.01)
            assert pair["t_max_int"] == pytest.approx(abreast, abs=0.051)
        else:  # a 2.5 m wide bus: the zones overlap; the paper's polygon is inscribed
            car = tv.Ellipse(13.0, 0.0, 4.5 / 2 + p["ttc_th"] * 10, ry[0], 0.0)
            bus = tv.Ellipse(13.5, 3.0, 12.0 / 2 + p["ttc_th"] * 5, ry[1], np.pi)
            area = reference_area(car, bus)
            assert 0.9 * area < pair["max_int"] <= area * (1 + 1e-9)
            assert pair["t_max_int"] == pytest.approx(abreast, abs=0.11)
    rows = list(csv.DictReader(io.StringIO(runs["csv"])))
    assert [(r["ego"], r["other"]) for r in rows] == [(got["ego"], pair["other"])]
    assert float(rows[0]["max_int"]) == pytest.approx(pair["max_int"], rel=1e-6)
    assert pair["other"] in runs["table"]

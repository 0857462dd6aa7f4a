"""Static obstacles of every format are agents standing still for the whole
scenario, their type kept (issue 23)."""

import json

import numpy as np
import pytest
from shared_data import SHARED, WAYMO, needs_av2
from trajeval_viz.data.generate import commonroad_xml, straight_road, tfrecord, waymo_scenario

import trajeval_viz as tv
from trajeval_viz.scenario.model import STILL_RADIUS, hold_still, make_agent

COMMONROAD = SHARED / "commonroad"
TUTORIAL = COMMONROAD / "ZAM_Tutorial-1_2_T-1.xml"
SCENARIONET = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"
PARKED = (60.0, 0.4, 0.05)  # x, y (m), orientation (rad): in the ego's lane, ahead


def _agent(aid, t, x, y, kind="car"):
    return make_agent("mem", aid, aid, t, x, y, 4.0, 2.0, agent_type=kind)


def test_hold_still_extends_only_what_never_moves_and_keeps_the_ego():
    t = np.arange(0.0, 5.01, 0.5)
    part = t[2:5]
    agents = [
        _agent("ego", part, np.zeros(3), np.zeros(3)),  # the ego stands, yet keeps its track
        _agent("mover", t, 2.0 * t, np.zeros(t.size)),
        _agent("parked", part, 3 + np.array([0, 0.4, 0.1]), np.full(3, 7.0)),
        _agent("jitter", part, np.array([0, STILL_RADIUS + 0.2, 0]), np.zeros(3)),
        _agent("cone", part, np.array([0, 2.0, 4.0]), np.zeros(3), kind="construction"),
    ]
    out = {a.id: a for a in hold_still(agents, t, "ego", ("construction",))}
    assert out["ego"] is agents[0] and out["mover"] is agents[1] and out["jitter"] is agents[3]
    for name, x in (("parked", 3.1), ("cone", 2.0)):  # at the median position
        a = out[name]
        np.testing.assert_array_equal(a.t, t)
        np.testing.assert_allclose(a.x, x)
        assert (a.speed == 0).all() and a.type == agents[[2, 4][name == "cone"]].type


STATIC_2020A = """  <staticObstacle id="77">
    <type>parkedVehicle</type>
    <shape><rectangle><length>4.5</length><width>2.0</width></rectangle></shape>
    <initialState>
      <position><point><x>{x}</x><y>{y}</y></point></position>
      <orientation><exact>{h}</exact></orientation>
      <time><exact>0</exact></time>
    </initialState>
  </staticObstacle>
"""
STATIC_2018B = STATIC_2020A.replace(
    '<staticObstacle id="77">', '<obstacle id="77">\n    <role>static</role>'
).replace("</staticObstacle>", "</obstacle>")


def _native_with_parked(tmp_path, raw):
    """The reference: the same scenario in native JSON, the parked car given as a
    standing track over the ego's time steps."""
    t = np.asarray(raw["agents"][0]["t"])
    x, y, h = PARKED
    parked = {"id": "77", "type": "parkedVehicle", "length": 4.5, "width": 2.0, "t": list(t)}
    parked |= {"x": [x] * t.size, "y": [y] * t.size, "heading": [h] * t.size}
    parked["speed"] = [0.0] * t.size
    ref = dict(raw, agents=raw["agents"] + [parked])
    f = tmp_path / "ref.json"
    f.write_text(json.dumps(ref))
    return tv.load_scenario(f)


@pytest.mark.parametrize("version, block", [("2020a", STATIC_2020A), ("2018b", STATIC_2018B)])
def test_a_commonroad_static_obstacle_stands_for_the_whole_scenario(tmp_path, version, block):
    raw = straight_road()
    x, y, h = PARKED
    xml = commonroad_xml(raw, version).replace(
        "</commonRoad>", block.format(x=x, y=y, h=h) + "</commonRoad>"
    )
    f = tmp_path / f"parked_{version}.xml"
    f.write_text(xml)
    sc = tv.load_scenario(f)
    parked = sc.agent("77")
    assert parked.type == "parkedVehicle" and (parked.length, parked.width) == (4.5, 2.0)
    ego = sc.agent(sc.ego)
    np.testing.assert_allclose(parked.t, ego.t)
    assert (parked.x == x).all() and (parked.y == y).all() and (parked.speed == 0).all()
    ev = tv.evaluate(sc)
    pair = ev.pair("77")
    assert pair.max_int > 0  # the ego drives through the parked car's zone
    ref = tv.evaluate(_native_with_parked(tmp_path, raw)).pair("77")
    np.testing.assert_allclose(pair.int, ref.int, rtol=1e-9, atol=1e-9)


@pytest.mark.shared_data(TUTORIAL, "CommonRoad reference files")
def test_the_parked_vehicle_of_the_tutorial_forms_a_pair_with_the_ego():
    sc = tv.load_scenario(TUTORIAL)
    parked = sc.agent("43")
    assert parked.type == "parkedVehicle" and parked.span == sc.agent("42").span
    assert (parked.x == 30.0).all() and (parked.y == 3.5).all()
    ev = tv.evaluate(sc)
    assert sorted(p.other for p in ev.pairs) == ["43", "44"]
    assert ev.pair("43").max_int > 0


def test_a_waymo_track_that_never_moves_stands_for_the_whole_scenario(tmp_path):
    raw = straight_road()
    t = np.asarray(raw["agents"][0]["t"])
    parked = dict(raw["agents"][1], id="parked", x=[60.0] * t.size, y=[3.5] * t.size)
    parked["speed"] = [0.0] * t.size
    raw["agents"].append(parked)
    seen = list(range(40, 60))  # seen only between steps 40 and 59
    hidden = [k for k in range(t.size) if k not in seen]
    f = tmp_path / "w.tfrecord"
    f.write_bytes(tfrecord([waymo_scenario(raw, invalid={"parked": hidden})]))
    sc = tv.load_scenario(f)
    standing = [a for a in sc.agents if np.allclose(a.x, 60.0)]
    assert len(standing) == 1 and standing[0].type == "vehicle"
    np.testing.assert_allclose(standing[0].t, sc.agent(sc.ego).t)
    assert (standing[0].speed == 0).all()


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(WAYMO, marks=pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")),
        pytest.param(SCENARIONET, marks=pytest.mark.shared_data(SCENARIONET, "ScenarioNet sample")),
    ],
)
def test_recorded_objects_that_never_move_span_the_whole_scenario(path):
    sc = tv.load_scenario(path)
    whole = max(a.t.size for a in sc.agents)
    still = [
        a
        for a in sc.agents
        if a.id != sc.ego and np.hypot(a.x - np.median(a.x), a.y - np.median(a.y)).max() == 0
    ]
    assert still and all(a.t.size == whole and (a.speed == 0).all() for a in still)


@needs_av2
def test_av2_static_object_types_stand_for_the_whole_scenario():
    from shared_data import AV2_SCENARIO

    sc = tv.load_scenario(AV2_SCENARIO)
    static = [a for a in sc.agents if a.type in ("static", "background", "construction")]
    assert len(static) == 10
    assert all(a.t.size == 110 and (a.speed == 0).all() for a in static)
    assert sc.agent("AV").t.size == 110

"""CommonRoad XML: the reference files, files written from the bundled scenarios, bad input."""

from pathlib import Path

import numpy as np
import pytest
from shared_data import SHARED
from trajeval_viz.data.generate import commonroad_xml, straight_road

from trajeval_viz.cli import main
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scenario import ScenarioError, load_scenario

COMMONROAD = SHARED / "commonroad"
needs_commonroad = pytest.mark.shared_data(
    COMMONROAD / "DEU_Gar-1_1_T-1.xml", f"CommonRoad reference files (in {COMMONROAD})"
)

# file: (version, ego, ids, states of the ego, time step, lanelets)
REFERENCE = {
    "DEU_Gar-1_1_T-1.xml": ("2018b", "200", ["200", "201", "202", "203"], 21, 0.1, 5),
    "ZAM_Tjunction-1_97_T-1.xml": ("2020a", "1", ["1", "2", "4", "5", "7"], 148, 0.1, 12),
    "ZAM_Tutorial-1_2_T-1.xml": ("2020a", "42", ["42", "43", "44"], 41, 0.1, 3),
    "ZAM_Urban-7_1_S-2.xml": ("2020a", "100", ["99", "100"], 31, 0.25, 3),
    # obstacle 1 moves in an occupancy set: its initial state and 3 shapes after it
    "test_reading_obstacles.xml": ("2020a", "1", ["1", "2", "3"], 4, 0.1, 0),
}


@needs_commonroad
@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_reference_files(name):
    version, ego, ids, n, dt, lanelets = REFERENCE[name]
    sc = load_scenario(COMMONROAD / name)
    assert sc.format == "commonroad" and version in sc.description
    assert f"time step {dt:g} s" in sc.description
    # the name shown is the benchmark id: where it is not the file's, the description says so
    renamed = sc.name != Path(name).stem
    assert (f"(its benchmarkID; the file is {name})" in sc.description) == renamed
    assert sc.ids == ids and sc.ego == ego
    e = sc.agent(ego)
    assert e.t.size == n
    if n > 1:
        np.testing.assert_allclose(np.diff(e.t), dt)
    assert (len(sc.map.lanes) if sc.map else 0) == lanelets
    assert all(a.type in ("car", "unknown", "parkedVehicle") for a in sc.agents)


@needs_commonroad
def test_reference_values_and_evaluation():
    gar = load_scenario(COMMONROAD / "DEU_Gar-1_1_T-1.xml")
    ego = gar.agent("200")
    assert (ego.length, ego.width) == (4.508, 1.610)
    assert (ego.x[0], ego.y[0], ego.speed[0]) == (-1.0214, -3.0013, 16.0)
    np.testing.assert_allclose(ego.heading[1], 0.03948)
    # the published headway 200 -> 202 at step 0 is 22.16 m, bumper to bumper along
    # the lanelet; the straight line between the boxes is 0.15 m longer
    other = gar.agent("202")
    gap = np.hypot(other.x[0] - ego.x[0], other.y[0] - ego.y[0]) - (ego.length + other.length) / 2
    assert gap == pytest.approx(22.16, abs=0.2)
    ev = evaluate(gar)
    assert [p.other for p in ev.pairs] == ["201", "202", "203"] and np.isfinite(ev.q)
    # the planning problem's initial state is obstacle 100's (not the lowest id, 99)
    urban = load_scenario(COMMONROAD / "ZAM_Urban-7_1_S-2.xml")
    assert urban.ego == "100" and urban.agent("99").t.size == 31  # its occupancy set, per step
    lane = load_scenario(COMMONROAD / "ZAM_Tjunction-1_97_T-1.xml").map.lanes[0]
    np.testing.assert_allclose(lane.centerline, 0.5 * (lane.left + lane.right))


@pytest.mark.parametrize("version", ["2018b", "2020a"])
def test_written_from_a_bundled_scenario_reads_back(tmp_path, version):
    raw = straight_road()
    f = tmp_path / "straight.xml"
    f.write_text(commonroad_xml(raw, version))
    sc = load_scenario(f)
    native = load_scenario("straight_road")
    # others 1, 2 in order, the ego the highest id: found through the planning problem
    assert sc.ids == ["1", "2", "3"] and sc.ego == "3"
    np.testing.assert_allclose(sc.agent("3").x, native.agent("ego").x, atol=1e-4)
    a, b = evaluate(sc), evaluate(native)
    assert a.worst.max_int == pytest.approx(b.worst.max_int, rel=1e-3)
    assert a.t_global == pytest.approx(b.t_global)
    assert len(sc.map.lanes) == 2
    np.testing.assert_allclose(sc.map.lanes[0].centerline[:, 1], 0.0, atol=1e-9)
    assert load_scenario(f, ego="1").ego == "1"
    (tmp_path / "np.xml").write_text(commonroad_xml(raw, version, planning_problem=False))
    assert load_scenario(tmp_path / "np.xml").ego == "1"  # no planning problem: lowest id


@needs_commonroad
def test_a_reference_file_too_short_to_evaluate_is_one_line(capsys):
    f = COMMONROAD / "test_reading_obstacles.xml"
    assert main(["evaluate", str(f), "--ego", "2"]) == 2
    err = capsys.readouterr().err
    assert "the ego needs at least 3 time steps" in err and err.count("\n") == 1


def test_circles_and_intervals(tmp_path):
    xml = commonroad_xml(straight_road())
    xml = xml.replace(
        "<rectangle>\n        <length>4.5</length>\n        <width>1.8</width>\n      </rectangle>",
        "<circle>\n        <radius>1.25</radius>\n      </circle>",
        1,
    )
    xml = xml.replace(
        "<exact>0</exact>", "<intervalStart>-0.5</intervalStart><intervalEnd>0.5</intervalEnd>", 1
    )
    (tmp_path / "c.xml").write_text(xml)
    sc = load_scenario(tmp_path / "c.xml")
    assert (sc.agent("1").length, sc.agent("1").width) == (2.5, 2.5)


def _bad(tmp_path, text: str, name: str = "bad.xml"):
    f = tmp_path / name
    f.write_text(text)
    return f


BAD = [
    ("<commonRoad timeStepSize='0.1'>\n<dynamicObstacle id='1'>\n</commonRoad>\n", "line 3"),
    ("<osm version='0.6'/>", "not a CommonRoad scenario \\(root element <osm>"),
    (
        "<commonRoad timeStepSize='0.1'><lanelet id='1'/></commonRoad>",
        "dynamicObstacle: no dynamic obstacles",
    ),
    (
        "<commonRoad timeStepSize='x'><dynamicObstacle id='1'/></commonRoad>",
        "commonRoad@timeStepSize: expected a number, got 'x'",
    ),
    (
        "<commonRoad timeStepSize='0.1'><dynamicObstacle id='1'><shape><polygon/></shape>"
        "</dynamicObstacle></commonRoad>",
        "dynamicObstacle 1.shape: expected a rectangle or a circle",
    ),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_input_is_one_line(tmp_path, text, message):
    f = _bad(tmp_path, text)
    with pytest.raises(ScenarioError, match=message) as err:
        load_scenario(f)
    assert str(f) in str(err.value) and "\n" not in str(err.value)


def test_entities_are_neither_fetched_nor_expanded(tmp_path):
    bomb = "".join(
        f'<!ENTITY a{i + 1} "{f"&a{i};" * 10}">' for i in range(8)
    )  # 10**8 copies of "ha" if expanded
    bomb = (
        f'<!DOCTYPE c [<!ENTITY a0 "ha">{bomb}]>\n<commonRoad timeStepSize="0.1">&a8;</commonRoad>'
    )
    with pytest.raises(ScenarioError, match="malformed XML at line 2"):
        load_scenario(_bad(tmp_path, bomb, "bomb.xml"))
    secret = tmp_path / "secret.txt"
    secret.write_text("the-secret-content-7f3a")  # text no temporary path can contain
    ext = (
        f'<!DOCTYPE c [<!ENTITY e SYSTEM "{secret.as_uri()}">]>\n'
        '<commonRoad timeStepSize="0.1"><dynamicObstacle id="1"><type>&e;</type>'
        "</dynamicObstacle></commonRoad>"
    )
    with pytest.raises(ScenarioError, match="malformed XML at line 2") as err:
        load_scenario(_bad(tmp_path, ext, "ext.xml"))
    assert "the-secret-content-7f3a" not in str(err.value)


def test_bad_state_names_the_obstacle_and_state(tmp_path):
    xml = commonroad_xml(straight_road()).replace("<x>1.3</x>", "<x>a lot</x>", 1)
    with pytest.raises(
        ScenarioError,
        match=r"dynamicObstacle 3.trajectory.state\[0\].position.x: expected a number",
    ):
        load_scenario(_bad(tmp_path, xml))


@pytest.mark.parametrize(
    "text, argv, message",
    [
        (BAD[0][0], [], "malformed XML at line 3"),
        (BAD[1][0], [], "not a CommonRoad scenario"),
        (BAD[2][0], [], "no dynamic obstacles"),
        (None, ["--ego", "9"], "ego: unknown agent id '9'"),
        (None, ["--scenario", "2"], "scenario: only Waymo tfrecords hold several"),
    ],
)
def test_cli_exit_2_one_line(tmp_path, capsys, text, argv, message):
    f = _bad(tmp_path, text if text is not None else commonroad_xml(straight_road()))
    assert main(["evaluate", str(f), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and str(f) in err and err.count("\n") == 1


def test_cli_evaluate_and_record(tmp_path, capsys):
    f = _bad(tmp_path, commonroad_xml(straight_road()), "road.xml")
    assert main(["evaluate", str(f), "--format", "json"]) == 0
    assert '"ego": "3"' in capsys.readouterr().out
    assert main(["record", str(f), "-o", str(tmp_path / "r.rrd")]) == 0
    assert (tmp_path / "r.rrd").stat().st_size > 0

"""Agent types shown in the table, the JSON and the batch rows, and the --types filter."""

import csv
import io
import json

import pytest
from trajeval_viz.data.generate import commonroad_xml, straight_road

from trajeval_viz.cli import build_parser, main
from trajeval_viz.scenario.footprints import KNOWN_TYPES

PARKED = """  <staticObstacle id="77">
    <type>parkedVehicle</type>
    <shape><rectangle><length>4.5</length><width>2.0</width></rectangle></shape>
    <initialState>
      <position><point><x>60</x><y>0.4</y></point></position>
      <orientation><exact>0</exact></orientation>
      <time><exact>0</exact></time>
    </initialState>
  </staticObstacle>
"""


@pytest.fixture
def road(tmp_path):
    """The bundled straight road as CommonRoad (cars 1 and 2, the ego 3) with a
    parked vehicle 77."""
    f = tmp_path / "road.xml"
    f.write_text(commonroad_xml(straight_road()).replace("</commonRoad>", PARKED + "</commonRoad>"))
    return f


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


def test_types_in_the_json_the_table_and_the_csv(road, capsys):
    d = json.loads(run(capsys, "evaluate", road, "--format", "json"))
    assert {p["other"]: p["type"] for p in d["pairs"]} == {
        "1": "car",
        "2": "car",
        "77": "parkedVehicle",
    }
    table = run(capsys, "evaluate", road).splitlines()
    assert table[2].split()[:3] == ["other", "type", "max"]
    rows = {line.split()[0]: line.split()[1] for line in table[4:7]}
    assert rows == {"1": "car", "2": "car", "77": "parkedVehicle"}
    rows = list(csv.DictReader(io.StringIO(run(capsys, "evaluate", road, "--format", "csv"))))
    assert {r["other"]: r["other_type"] for r in rows} == {
        "1": "car",
        "2": "car",
        "77": "parkedVehicle",
    }


@pytest.mark.parametrize(
    "types, others",
    [("car", ["1", "2"]), ("PARKEDVEHICLE", ["77"]), ("car,parkedVehicle", ["1", "2", "77"])],
)
def test_types_filters_the_opponents(road, capsys, types, others):
    d = json.loads(run(capsys, "evaluate", road, "--types", types, "--format", "json"))
    assert sorted(p["other"] for p in d["pairs"]) == others and d["ego"] == "3"


def test_a_type_neither_known_nor_in_the_file_is_one_line(road, capsys):
    assert main(["evaluate", str(road), "--types", "car,vehicel"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--types[1]: unknown agent type 'vehicel' (here: car, parkedVehicle; known: " in err
    # a known type absent from the file: no opponent, no error
    d = json.loads(run(capsys, "evaluate", road, "--types", "pedestrian", "--format", "json"))
    assert d["pairs"] == []


def test_the_help_lists_the_known_types():
    for command in ("evaluate", "optimize", "record", "batch"):
        sub = build_parser()._subparsers._group_actions[0].choices[command]
        text = " ".join(sub.format_help().split())
        assert "--types TYPE,..." in text and "default: every type" in text
        assert "known: " + ", ".join(KNOWN_TYPES) in text


def test_batch_rows_carry_the_type_and_the_filter(road, tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "r.csv"
    run(capsys, "batch", road, "--out", out, "--types", "parkedVehicle", "--workers", "1")
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [(r["other"], r["other_type"]) for r in rows] == [("77", "parkedVehicle")]


def test_the_header_names_the_file_beside_a_benchmark_id_that_differs(road, tmp_path, capsys):
    out = run(capsys, "evaluate", road)
    assert out.startswith("scenario straight_following_overtaking (road.xml)  ego 3 ")
    assert run(capsys, "evaluate", "intersection_yield").startswith(
        "scenario intersection_yield  ego"
    )


def test_the_legend_explains_int_min_gap_and_huge_c_safe(road, capsys):
    import numpy as np

    import trajeval_viz as tv

    out = run(capsys, "evaluate", road)
    ev = tv.evaluate(tv.load_scenario(road))
    worst = ev.worst
    assert worst.max_int > 0
    assert "Int: the zones' overlap in m^2 when > 0, minus their gap in m when < 0" in out
    assert "min gap: the gap at the closest, 0 once the zones overlap" in out
    assert "exponential by design:" in out
    # the numbers it quotes are the shaping's: beta(1) = exp(5), beta(10) = exp(50) and
    # the saturation M exp(650) = 1.95e282 (limits.MAX_EXPONENT)
    assert f"1 m^2 gives {np.exp(5):.0f}, 10 m^2 {np.exp(50):.3e}, saturating at 2.0e+282" in out
    assert f"= 1 exp(5 x {worst.max_int:.4g} / 1): {worst.other}'s overlap of" in out
    assert worst.c_safe == pytest.approx(np.exp(5 * worst.max_int), rel=1e-12)


def test_candidate_tracks_are_no_actors_and_never_opponents():
    import trajeval_viz as tv

    sc = tv.load_scenario("left_turn_profiles")  # three candidate tracks, the ego one of them
    assert sc.actors == [] and sc.opponents() == []
    assert [a.id for a in sc.candidate_tracks()] == ["conservative", "assertive"]
    assert [a.id for a in sc.candidate_tracks("assertive")] == ["conservative", "balanced"]
    yielding = tv.load_scenario("intersection_yield")
    assert yielding.actors == list(yielding.agents) and yielding.candidate_tracks() == []
    assert [a.id for a in yielding.opponents()] == ["opponent"]

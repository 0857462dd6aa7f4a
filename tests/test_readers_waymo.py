"""Waymo Open Motion tfrecords: the reference file, files written from the bundled
scenarios (framing, CRCs, several scenarios, gaps), bad input."""

import struct

import numpy as np
import pytest
from shared_data import WAYMO, needs_waymo
from trajeval_viz.data.generate import straight_road, tfrecord, waymo_scenario

from trajeval_viz.batch import discover
from trajeval_viz.cli import main
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scenario import ScenarioError, load_scenario


@needs_waymo
def test_reference_file():
    sc = load_scenario(WAYMO)
    assert sc.format == "waymo" and sc.name == "637f20cafde22ff8"
    assert len(sc.agents) == 83 and sc.ego == "2406"  # sdc_track_index 82
    assert {a.type for a in sc.agents} == {"vehicle", "pedestrian", "cyclist"}
    ego = sc.agent(sc.ego)
    assert ego.t.size == 91 and ego.t[0] == 0 and ego.t[-1] == pytest.approx(9.0, abs=1e-3)
    assert 4 < ego.length < 6 and 1.8 < ego.width < 2.5
    # only valid states: a track seen for 17 of the 91 steps has 17 samples
    assert sc.agent("1603").t.size == 17
    lanes = [lane for lane in sc.map.lanes if lane.left is None]
    lines = [lane for lane in sc.map.lanes if lane.left is not None]
    assert len(lanes) > 100 and len(lines) > 50 and len(sc.map.areas) == 4  # crosswalks
    ev = evaluate(sc)
    assert len(ev.pairs) == 82 and np.isfinite(ev.q)
    assert load_scenario(WAYMO, scenario="637f20cafde22ff8").name == sc.name
    assert load_scenario(WAYMO, scenario=0, ego="1603").ego == "1603"


def _file(tmp_path, records, name="s.tfrecord"):
    f = tmp_path / name
    f.write_bytes(tfrecord(records))
    return f


def test_written_from_a_bundled_scenario_reads_back(tmp_path):
    raw = straight_road()
    f = _file(tmp_path, [waymo_scenario(raw)])
    sc = load_scenario(f)
    native = load_scenario("straight_road")
    assert sc.ids == ["1", "2", "3"] and sc.ego == "3"  # the SDC, not the lowest id
    a, b = evaluate(sc, smoothing="none"), evaluate(native)
    assert a.worst.max_int == pytest.approx(b.worst.max_int, rel=1e-4)
    assert a.t_global == pytest.approx(b.t_global)
    assert [lane.id for lane in sc.map.lanes] == ["0", "1"] and len(sc.map.areas) == 1


def test_invalid_states_are_left_out_and_gaps_stay_gaps(tmp_path):
    raw = straight_road()
    gap = set(range(30, 60))
    f = _file(tmp_path, [waymo_scenario(raw, invalid={"leader": gap})])
    sc = load_scenario(f)
    leader = sc.agent("1")
    assert leader.t.size == 121 - len(gap)
    assert np.diff(leader.t).max() == pytest.approx(3.1)
    pair = next(p for p in evaluate(sc, smoothing="none").pairs if p.other == "1")
    assert not ((pair.t > 3.0) & (pair.t < 6.0)).any()  # nothing made up inside the gap


def test_several_scenarios_choose_by_id_or_index(tmp_path, capsys):
    raw = straight_road()
    f = _file(
        tmp_path, [waymo_scenario(raw, scenario_id=s) for s in ("aaa", "bbb", "ccc")], "x.tfrecord"
    )
    assert load_scenario(f).name == "aaa"
    assert load_scenario(f, scenario="bbb").name == "bbb"
    assert load_scenario(f, scenario=2).name == "ccc"
    assert load_scenario(f, scenario="1").name == "bbb"
    with pytest.raises(ScenarioError, match="scenario: no scenario 'zzz'.*0: aaa, 1: bbb, 2: ccc"):
        load_scenario(f, scenario="zzz")
    assert main(["evaluate", str(f), "--scenario", "ccc", "--format", "json"]) == 0
    assert '"scenario": "ccc"' in capsys.readouterr().out
    assert main(["evaluate", str(f), "--scenario", "zzz"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "aaa" in err and str(f) in err


def test_shard_names_are_detected_and_discovered(tmp_path):
    name = "training.tfrecord-00012-of-01000"
    f = _file(tmp_path, [waymo_scenario(straight_road())], name)
    assert load_scenario(f).ego == "3"
    (tmp_path / "notes.xml").write_text("<notes/>")  # not CommonRoad: not a scenario
    assert discover([tmp_path]) == [f]


def _corrupt(tmp_path):
    good = tfrecord([waymo_scenario(straight_road())])
    length = struct.unpack("<Q", good[:8])[0]
    flipped = bytearray(good)
    flipped[100] ^= 0xFF
    bad_length = bytearray(good)
    bad_length[0] ^= 0x01
    two = tfrecord([waymo_scenario(straight_road())] * 2)
    return {
        "truncated": (good[: 12 + length // 2], r"record\[0\]: truncated"),
        "truncated header": (two[: len(good) + 5], r"record\[1\]: truncated: 5 bytes"),
        "crc data": (bytes(flipped), r"record\[0\]: CRC mismatch in the data"),
        "crc length": (bytes(bad_length), r"record\[0\]: CRC mismatch in the length"),
        "not a scenario": (tfrecord([b"\x0a\x03abc"]), r"record\[0\]: not a Waymo Scenario"),
        "garbage": (tfrecord([b"\xff\xff\xff"]), r"record\[0\]: not a Waymo Scenario"),
        "empty": (b"", "empty tfrecord"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "truncated",
        "truncated header",
        "crc data",
        "crc length",
        "not a scenario",
        "garbage",
        "empty",
    ],
)
def test_bad_input_exit_2_one_line(tmp_path, capsys, case):
    data, message = _corrupt(tmp_path)[case]
    f = tmp_path / "bad.tfrecord"
    f.write_bytes(data)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(f)
    assert main(["evaluate", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err


def test_unknown_ego_and_sdc(tmp_path, capsys):
    f = _file(tmp_path, [waymo_scenario(straight_road())])
    assert main(["evaluate", str(f), "--ego", "77"]) == 2
    assert "ego: unknown agent id '77'" in capsys.readouterr().err


def test_missing_extra_names_it(tmp_path, monkeypatch):
    import builtins

    f = _file(tmp_path, [waymo_scenario(straight_road())])
    real = builtins.__import__

    def no_protobuf(name, *args, **kwargs):
        if name.startswith("google"):
            raise ImportError(f"No module named {name!r}", name=name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_protobuf)
    with pytest.raises(ScenarioError, match=r"needs the 'waymo' extra.*trajeval-viz\[waymo\]"):
        load_scenario(f)


def test_records_are_read_one_at_a_time(tmp_path, monkeypatch):
    import trajeval_viz.scenario.load as load

    one = waymo_scenario(straight_road(), scenario_id="s0")
    records = [waymo_scenario(straight_road(), scenario_id=f"s{i}") for i in range(5)]
    f = _file(tmp_path, records)
    # a file larger than the bound opens: the bound is per record
    monkeypatch.setattr(load, "MAX_FILE_BYTES", 2 * len(one))
    assert load_scenario(f, scenario="s4").name == "s4"
    monkeypatch.setattr(load, "MAX_FILE_BYTES", len(one) // 2)
    with pytest.raises(ScenarioError, match=r"record\[0\]: too large"):
        load_scenario(f)
    # a damaged record is found when it is read, and named
    data = bytearray(f.read_bytes())
    data[3 * (len(one) + 16) + 200] ^= 0xFF
    f.write_bytes(bytes(data))
    monkeypatch.undo()
    assert load_scenario(f).name == "s0"
    with pytest.raises(ScenarioError, match=r"record\[3\]: CRC mismatch in the data"):
        load_scenario(f, scenario=3)
    with pytest.raises(ScenarioError, match=r"record\[3\]: CRC mismatch"):
        load_scenario(f, scenario="nope")  # listing the ids reads every record


def test_inconsistent_scenarios_name_the_field(tmp_path):
    from trajeval_viz.scenario.waymo_protos import scenario_pb2

    msg = scenario_pb2.Scenario.FromString(waymo_scenario(straight_road()))
    msg.sdc_track_index = 99
    f = _file(tmp_path, [msg.SerializeToString()])
    with pytest.raises(ScenarioError, match=r"record\[0\].sdc_track_index: 99 is not a track"):
        load_scenario(f)
    assert load_scenario(f, ego="2").ego == "2"
    del msg.tracks[1].states[-1]
    f = _file(tmp_path, [msg.SerializeToString()])
    with pytest.raises(ScenarioError, match=r"tracks\[1\] \(id 2\).states: has 120 states for 121"):
        load_scenario(f, ego="2")


@needs_waymo
def test_every_near_pair_of_the_sample_gets_a_row_its_gaps_smoothed_run_by_run():
    """The sample's tracks with invalid states (gaps) can be egos under the default
    savgol smoothing, filtered run by run: --pairs all gives no error rows (26 of
    its near pairs were 'savgol smoothing needs uniform time steps' before), and
    each row equals evaluate() with that ego."""
    from trajeval_viz.batch import near_rows, pair_rows

    sc = load_scenario(WAYMO)
    rows = near_rows(sc, 5.0, "w", "{}")
    assert len(rows) > 150 and not [r["error"] for r in rows if r["error"]]
    gappy = [r for r in rows if np.diff(sc.agent(r["ego"]).t).max() > 0.15]
    assert gappy, "some row egos have gaps in their tracks"
    r = gappy[0]
    (want,) = [w for w in pair_rows(evaluate(sc, ego=r["ego"]), "w") if w["other"] == r["other"]]
    assert {k: r[k] for k in want} == want

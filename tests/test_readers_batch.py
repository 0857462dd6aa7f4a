"""Batch discovery and evaluation of CommonRoad, Waymo and ScenarioNet files."""

import pickle

from trajeval_viz.data.generate import (
    commonroad_xml,
    scenarionet_dict,
    straight_road,
    tfrecord,
    waymo_scenario,
)

from trajeval_viz.batch import discover, evaluate_file


def test_discovery_and_rows(tmp_path):
    raw = straight_road()
    (tmp_path / "sub").mkdir()
    files = {
        "road.xml": commonroad_xml(raw).encode(),
        "road.tfrecord": tfrecord([waymo_scenario(raw)]),
        "sub/train.tfrecord-00001-of-00002": tfrecord([waymo_scenario(raw)]),
        "sd_road.pkl": pickle.dumps(scenarionet_dict(raw)),
        "map.xml": b"<?xml version='1.0'?><osm/>",  # not CommonRoad: left out of a folder
        "bad.pkl": b"not a pickle",
        "notes.tfrecord.txt": b"",
    }
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    found = discover([tmp_path])
    assert [f.relative_to(tmp_path).as_posix() for f in found] == [
        "bad.pkl",
        "road.tfrecord",
        "road.xml",
        "sd_road.pkl",
        "sub/train.tfrecord-00001-of-00002",
    ]
    assert discover([tmp_path / "map.xml"]) == [tmp_path / "map.xml"]  # named: read, refused
    for f in found:
        rows = evaluate_file(str(f))
        if f.name == "bad.pkl":
            assert len(rows) == 1 and "not a readable pickle" in rows[0]["error"]
            continue
        assert [r["other"] for r in rows] == ["1", "2"] and all(not r["error"] for r in rows)
        assert {r["ego"] for r in rows} == {"3"}
    (row,) = evaluate_file(str(tmp_path / "map.xml"))
    assert "not a CommonRoad scenario" in row["error"]

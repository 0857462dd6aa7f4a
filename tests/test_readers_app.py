"""The debugger opens and uploads the CommonRoad, Waymo and ScenarioNet files
(written from a bundled scenario, and the reference files when present)."""

import pickle
from types import SimpleNamespace

import pytest
from shared_data import WAYMO, needs_waymo
from trajeval_viz.data.generate import (
    commonroad_xml,
    scenarionet_dict,
    straight_road,
    tfrecord,
    waymo_scenario,
)
from trajeval_viz_app import Session
from trajeval_viz_app.panels.scenario import UPLOAD_SUFFIX
from viser import UploadedFile


def _contents() -> dict[str, bytes]:
    raw = straight_road()
    return {
        "road.xml": commonroad_xml(raw).encode(),
        "road.tfrecord": tfrecord([waymo_scenario(raw)]),
        "road.tfrecord-00003-of-00010": tfrecord([waymo_scenario(raw)]),
        "sd_road.pkl": pickle.dumps(scenarionet_dict(raw)),
    }


def test_upload_filter_takes_the_new_names():
    for name in list(_contents()) + ["A.XML", "x.TFRecord"]:
        assert UPLOAD_SUFFIX.search(name), name
    for name in ("x.tfrecord-1-of-2", "x.xml.gz", "x.pickle"):
        assert not UPLOAD_SUFFIX.search(name), name


@pytest.mark.parametrize("name", sorted(_contents()))
def test_open_and_upload(tmp_path, name, open_app):
    content = _contents()[name]
    (tmp_path / name).write_bytes(content)
    opened = Session.open(tmp_path / name)
    assert opened.ego == "3" and opened.evaluation.worst is not None
    app = open_app("intersection_yield")
    seen = []
    app.notify = lambda title, body, color="blue", client=None: seen.append((title, body))
    value = UploadedFile(name, content)
    app.guarded(app.scenario.on_upload)(SimpleNamespace(target=SimpleNamespace(value=value)))
    assert not [t for t, _ in seen if t == "Invalid input"], seen
    assert app.s.scenario.name == "straight_following_overtaking"
    assert app.s.scenario.source.endswith(name.split(".", 1)[1].lower())


@needs_waymo
def test_open_the_waymo_sample(open_app):
    app = open_app(WAYMO)
    assert app.s.ego == "2406" and len(app.s.scenario.agents) == 83


def test_app_opens_the_chosen_scenario_of_a_tfrecord(tmp_path):
    import subprocess
    import sys

    raw = straight_road()
    path = tmp_path / "two.tfrecord"
    path.write_bytes(tfrecord([waymo_scenario(raw, "first"), waymo_scenario(raw, "second")]))
    assert Session.open(path, scenario="second").scenario.name == "second"
    assert Session.open(path).scenario.name == "first"
    bad = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "app", str(path), "--scenario", "nope"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and "nope" in bad.stderr and "second" in bad.stderr


def test_the_upload_hint_names_every_reader_and_the_limit():
    from trajeval_viz_app.uploads import UPLOAD_HINT, UPLOAD_LIMIT

    from trajeval_viz.scenario.readers import READERS

    assert all(f"{r.name} {r.suffix}" in UPLOAD_HINT for r in READERS)
    assert f" or {READERS[-1].name} " in UPLOAD_HINT
    assert UPLOAD_HINT.endswith(f", up to {UPLOAD_LIMIT >> 20} MB")

"""ScenarioNet pickles: the reference file, dicts written from the bundled scenarios,
the restricted unpickler, bad input."""

import collections
import os
import pickle

import numpy as np
import pytest
from shared_data import SHARED
from trajeval_viz.data.generate import scenarionet_dict, straight_road

from trajeval_viz.cli import main
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scenario import ScenarioError, load_scenario

PKL = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"
needs_scenarionet = pytest.mark.shared_data(PKL, "ScenarioNet sample")


@needs_scenarionet
def test_reference_file():
    sc = load_scenario(PKL)
    assert sc.format == "scenarionet" and sc.name == "eb4b91b10ca94ff2"
    assert len(sc.agents) == 45 and sc.ego == "51"  # metadata.sdc_id
    assert {a.type for a in sc.agents} == {"vehicle"}
    ego = sc.agent("51")
    assert ego.t.size == 199 and ego.t[-1] == pytest.approx(19.8, abs=0.01)  # metadata.ts
    lanes = [lane for lane in sc.map.lanes if lane.left is None]
    assert len(lanes) == 107 - 5  # LANE_SURFACE_STREET 83, LANE_FREEWAY 24; 5 of one point
    assert len(sc.map.lanes) - len(lanes) == 30 + 3 + 25 + 20 + 5 + 2 + 1  # edges and lines
    assert len(sc.map.areas) == 5  # crosswalks
    ev = evaluate(sc)
    assert len(ev.pairs) == 44 and ev.worst is not None


def _write(tmp_path, obj, name="sd.pkl", protocol=4):
    f = tmp_path / name
    f.write_bytes(pickle.dumps(obj, protocol=protocol))
    return f


@pytest.mark.parametrize("protocol", [2, 4, 5])
def test_written_from_a_bundled_scenario_reads_back(tmp_path, protocol):
    d = scenarionet_dict(straight_road())
    d["metadata"]["extra"] = collections.OrderedDict(a=collections.defaultdict(int, b=1))
    f = _write(tmp_path, d, protocol=protocol)
    sc = load_scenario(f)
    native = load_scenario("straight_road")
    assert sc.ids == ["1", "2", "3"] and sc.ego == "3"
    a, b = evaluate(sc, smoothing="none"), evaluate(native)
    assert a.worst.max_int == pytest.approx(b.worst.max_int, rel=1e-4)
    assert len(sc.map.lanes) == 2 and len(sc.map.areas) == 1
    assert load_scenario(f, ego="2").ego == "2"


def test_valid_mask_and_timestep(tmp_path):
    d = scenarionet_dict(straight_road())
    d["tracks"]["1"]["state"]["valid"][40:70] = False
    del d["metadata"]["ts"]
    d["metadata"]["timestep"] = 0.1
    sc = load_scenario(_write(tmp_path, d))
    assert sc.agent("1").t.size == 91 and np.diff(sc.agent("1").t).max() == pytest.approx(3.1)


class Payload:
    """Unpickling this runs ``os.system`` (a shell command that creates a file)."""

    def __init__(self, target):
        self.target = target

    def __reduce__(self):
        return (os.system, (f"touch {self.target}",))


def test_a_pickle_that_would_run_code_is_refused_and_runs_nothing(tmp_path, capsys):
    target = tmp_path / "pwned"
    d = scenarionet_dict(straight_road())
    d["metadata"]["note"] = Payload(target)
    f = _write(tmp_path, d)
    # the payload works with a plain pickle.load (so the test shows what is refused) ...
    pickle.loads(pickle.dumps(Payload(tmp_path / "control")))
    assert (tmp_path / "control").exists()
    # ... and the reader refuses it by name, before calling anything
    with pytest.raises(ScenarioError, match=r"refused pickle global (posix|os)\.system"):
        load_scenario(f)
    assert not target.exists()
    assert main(["evaluate", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "refused pickle global" in err and not target.exists()


@pytest.mark.parametrize(
    "module, name",
    [
        ("builtins", "eval"),
        ("builtins", "getattr"),
        ("builtins", "bytes"),  # bytes(10**12): a size the file names
        ("numpy", "load"),
        ("os", "system"),
    ],
)
def test_other_globals_are_refused(tmp_path, module, name):
    data = b"\x80\x04c" + f"{module}\n{name}\n".encode() + b"\x85."
    f = tmp_path / "g.pkl"
    f.write_bytes(data)
    with pytest.raises(ScenarioError, match=f"refused pickle global {module}.{name}"):
        load_scenario(f)


def test_an_array_of_a_size_the_file_merely_names_is_refused(tmp_path):
    # _reconstruct(ndarray, (2**40,), b"b"): numpy's pickles always pass shape (0,)
    data = (
        b"\x80\x04cnumpy._core.multiarray\n_reconstruct\ncnumpy\nndarray\n"
        b"\x8a\x06\x00\x00\x00\x00\x00\x01\x85C\x01b\x87R."
    )
    f = tmp_path / "big.pkl"
    f.write_bytes(data)
    with pytest.raises(ScenarioError, match="array reconstruction of shape"):
        load_scenario(f)


@pytest.mark.parametrize(
    "obj, message",
    [
        ([1, 2, 3], "not a ScenarioNet scenario dict .*got list"),
        ({"id": "x"}, "not a ScenarioNet scenario dict .*got \\['id'\\]"),
        ({"tracks": {}, "metadata": {}}, "tracks: expected a non-empty dict"),
    ],
)
def test_not_a_scenarionet_dict(tmp_path, capsys, obj, message):
    f = _write(tmp_path, obj)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(f)
    assert main(["evaluate", str(f)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_damaged_fields_name_the_track(tmp_path):
    d = scenarionet_dict(straight_road())
    d["tracks"]["2"]["state"]["heading"] = d["tracks"]["2"]["state"]["heading"][:50]
    with pytest.raises(ScenarioError, match=r"tracks\['2'\].state.heading: has shape \(50,\)"):
        load_scenario(_write(tmp_path, d))
    (tmp_path / "t.pkl").write_bytes(pickle.dumps(scenarionet_dict(straight_road()))[:500])
    with pytest.raises(ScenarioError, match="not a readable pickle"):
        load_scenario(tmp_path / "t.pkl")
    d = scenarionet_dict(straight_road())
    with pytest.raises(ScenarioError, match="ego: unknown agent id 'nobody'"):
        load_scenario(_write(tmp_path, d), ego="nobody")

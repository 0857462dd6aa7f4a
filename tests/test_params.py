"""Parameter errors name where the value came from: a file, --set, or the user."""

import json

import pytest

import trajeval_viz as tv
from trajeval_viz.scenario import ParamError, ScenarioError
from trajeval_viz.scenario.params import Params


def test_a_value_given_directly_is_not_blamed_on_the_scenario_file():
    sc = tv.load_scenario("intersection_yield")
    assert sc.source.endswith("intersection_yield.json")
    for call in (lambda: sc.with_params(ttc_th=-3), lambda: tv.evaluate(sc, ttc_th=-3)):
        with pytest.raises(ParamError) as err:
            call()
        e = err.value
        assert str(e) == "params.ttc_th: must be >= 0, got -3.0"
        assert "intersection_yield" not in str(e) and e.file == ""
        assert (e.parameter, e.problem) == ("ttc_th", "must be >= 0, got -3.0")
        assert isinstance(e, ScenarioError)  # every caller catching ScenarioError still does


@pytest.mark.parametrize(
    ("changes", "parameter", "problem"),
    [
        ({"w2": float("nan")}, "w2", "must be finite, got nan"),
        ({"beta": {"M": -1.0}}, "beta.M", "must be a finite number > 0, got -1.0"),
        ({"beta": {"q": 1.0}}, "beta.q", "unknown parameter (known: M, p, alpha)"),
        ({"samples": 2.5}, "samples", "expected int, got float 2.5"),
        ({"continuous": "yes"}, "continuous", "expected true or false, got str 'yes'"),
        ({"d_safe": "1"}, "d_safe", "expected a number, got str '1'"),
        ({"horizon": 0.05}, "horizon", "must be at least 2 dt = 0.2 s (three planning steps"),
    ],
)
def test_every_refused_change_names_its_parameter(changes, parameter, problem):
    with pytest.raises(ParamError) as err:
        Params().updated(**changes)
    assert err.value.parameter == parameter and err.value.problem.startswith(problem)
    assert str(err.value) == f"params.{parameter}: {err.value.problem}"


def test_values_read_from_a_file_or_set_keep_their_origin(tmp_path):
    sc = tv.load_scenario("intersection_yield")
    raw = json.loads(open(sc.source).read())
    raw["params"] = {"ttc_th": -3}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(raw))
    with pytest.raises(ParamError) as err:
        tv.load_scenario(bad)
    assert str(err.value) == f"{bad}: params.ttc_th: must be >= 0, got -3.0"
    assert err.value.file == str(bad) and err.value.parameter == "ttc_th"
    with pytest.raises(ParamError, match=r"^--set: params\.d_safe: must be >= 0, got -1\.0$"):
        Params().updated("--set", d_safe=-1)

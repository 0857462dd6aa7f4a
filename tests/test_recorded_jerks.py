"""Recorded jerks (issue 23): the course from the positions where the heading
field is coarser than they are, smoothing by default for recorded formats, and
the jerk-noise warning on stderr and in the JSON."""

import json

import numpy as np
import pytest
from shared_data import SHARED
from trajeval_viz.data import DATA_DIR
from trajeval_viz.data.generate import commonroad_xml, straight_road

import trajeval_viz as tv
from trajeval_viz.cli import main
from trajeval_viz.comfort import hold_course, jerks
from trajeval_viz.evaluation import comfort_course
from trajeval_viz.moments import jerk_noise_warning
from trajeval_viz.scenario.model import Scenario, make_agent
from trajeval_viz.scenario.params import Params

DEU_GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"
V, C = 10.0, 0.004  # m/s; 1/(m s): a clothoid at constant speed, curvature C * v * t


def clothoid(quantum: float | None) -> Scenario:
    """The ego on a clothoid at constant speed V: course psi = V C t^2 / 2, so
    j_lat = 2 v' psi' + v psi'' = V^2 C exactly. Positions integrated on a grid
    1000 times finer than the 0.1 s samples; the heading field rounded to
    ``quantum`` rad (None: exact)."""
    fine = np.linspace(0.0, 10.0, 100_001)
    psi = V * C * fine**2 / 2

    def integral(f):
        return np.r_[0.0, np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(fine))]

    x, y = integral(V * np.cos(psi)), integral(V * np.sin(psi))
    k = slice(None, None, 1000)
    heading = psi[k] if quantum is None else np.round(psi[k] / quantum) * quantum
    ego = make_agent("mem", "ego", "ego", fine[k], x[k], y[k], 4.5, 1.8, heading, np.full(101, V))
    return Scenario("clothoid", "ego", (ego,), Params(smoothing="none"))


def test_a_quantized_heading_gives_way_to_the_course_of_the_positions():
    coarse = tv.evaluate(clothoid(0.05))
    assert coarse.course_from == "positions"
    assert np.abs(coarse.j_lat).max() == pytest.approx(V**2 * C, rel=1e-6)
    fine = tv.evaluate(clothoid(None))
    assert fine.course_from == "heading"
    assert np.abs(fine.j_lat).max() == pytest.approx(V**2 * C, rel=1e-9)
    # the heading field it no longer differentiates: its 0.05 rad steps give > 10 m/s^3
    q = clothoid(0.05).agent("ego")
    _, from_heading = jerks(q.t, q.speed, hold_course(q.speed, q.heading))
    assert np.abs(from_heading).max() > 10.0


@pytest.mark.parametrize("name", ["intersection_yield", "straight_road", "left_turn_profiles"])
def test_the_bundled_scenarios_keep_their_heading(name):
    sc = tv.load_scenario(name)
    for a in sc.agents:
        if a.t.size >= 3:
            assert comfort_course(a)[1] == "heading", a.id


def test_commonroad_is_smoothed_by_default(tmp_path):
    f = tmp_path / "road.xml"
    f.write_text(commonroad_xml(straight_road()))
    sc = tv.load_scenario(f)
    assert sc.params.smoothing == "savgol"
    assert tv.evaluate(sc).to_dict()["comfort"]["smoothing"] == "savgol"


@pytest.mark.shared_data(DEU_GAR, "CommonRoad reference files")
def test_deu_gar_jerks_reflect_the_motion_not_the_quantized_orientation():
    sc = tv.load_scenario(DEU_GAR)
    ev = tv.evaluate(sc)
    assert ev.course_from == "positions" and ev.params.smoothing == "savgol"
    assert np.abs(ev.j_lat).max() < 3.0  # was 63.2 m/s^3 from the orientation's steps
    assert jerk_noise_warning(ev) is None
    raw = tv.evaluate(sc, smoothing="none")
    assert raw.course_from == "positions"


@pytest.fixture
def noisy(tmp_path):
    """The bundled straight road with 5 cm of noise on the ego's recorded positions
    and speed (native JSON: not smoothed)."""
    d = json.loads((DATA_DIR / "straight_road.json").read_text())
    rng = np.random.default_rng(0)
    ego = next(a for a in d["agents"] if a["id"] == d["ego"])
    for key in ("x", "y", "speed"):
        ego[key] = list(np.asarray(ego[key]) + rng.normal(0.0, 0.05, len(ego[key])))
    ego["speed"] = list(np.abs(ego["speed"]))
    f = tmp_path / "noisy.json"
    f.write_text(json.dumps(d))
    return f


def test_the_noise_warning_goes_to_stderr_and_into_the_json(noisy, tmp_path, capsys):
    sentence = jerk_noise_warning(tv.evaluate(tv.load_scenario(noisy)))
    assert sentence and "sign changes/s" in sentence
    line = f"trajeval-viz: warning: the ego's recorded jerks look like noise: {sentence}\n"
    assert main(["evaluate", str(noisy), "--format", "json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["jerk_noise_warning"] == sentence and line in err
    assert main(["evaluate", str(noisy)]) == 0
    assert line in capsys.readouterr().err
    argv = ["optimize", str(noisy), "--particles", "6", "--iterations", "2", "--format", "json"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["jerk_noise_warning"] == sentence and line in err
    assert main(["record", str(noisy), "-o", str(tmp_path / "r.rrd")]) == 0
    assert line in capsys.readouterr().err
    # a clean track: no warning, and null in the JSON
    assert main(["evaluate", "straight_road", "--format", "json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["jerk_noise_warning"] is None and "warning" not in err


def test_uniform_runs_split_a_track_at_its_gaps():
    from trajeval_viz.evaluation import uniform_runs

    t = np.round(np.arange(20) * 0.1, 10)
    assert uniform_runs(t) == [(0, 20)]
    gappy = np.delete(t, [5, 6, 12])  # samples missing: steps of 0.3 and 0.2 s
    assert uniform_runs(gappy) == [(0, 5), (5, 10), (10, 17)]
    assert uniform_runs(np.array([0.0, 0.1, 0.2051, 0.3])) is None  # jitter is no gap
    assert uniform_runs(np.array([2.0])) == [(0, 1)]


def test_a_track_with_gaps_is_smoothed_run_by_run():
    """A Waymo-like track whose invalid states are dropped: savgol smoothing takes
    each run of equal steps alone (the reference: scipy's filter on each run),
    instead of refusing the track as an ego."""
    from scipy.signal import savgol_filter

    rng = np.random.default_rng(4)
    t = np.delete(np.round(np.arange(91) * 0.1, 10), np.r_[30:34, 60])
    speed = 10 + np.sin(t) + rng.normal(0, 0.05, t.size)
    ego = make_agent("w", "ego", "ego", t, 10 * t, 0 * t, 4.5, 2.0, 0 * t, speed)
    other = make_agent("w", "o", "o", t, 10 * t, 0 * t + 30, 4.5, 2.0, 0 * t, 0 * t + 10)
    ev = tv.evaluate(Scenario("gaps", "ego", (ego, other), params=Params(smoothing="savgol")))
    want = np.concatenate(
        [np.maximum(savgol_filter(speed[a:b], 15, 3, mode="interp"), 0) for a, b in
         ((0, 30), (30, 56), (56, 86))]
    )  # fmt: skip
    np.testing.assert_allclose(ev.speed, want, rtol=0, atol=1e-9)
    assert np.isfinite(ev.j_long).all() and np.isfinite(ev.q)

"""Where the paper's sampled Int and the exact one disagree, the explain line and
the decision name both; the exact closest points are there to draw."""

from dataclasses import replace

import numpy as np
import pytest
from shared_data import SHARED

import trajeval_viz as tv
from trajeval_viz.decision import decision
from trajeval_viz.evaluation import DISAGREE_RATIO
from trajeval_viz.scenario.model import Agent

URBAN = SHARED / "commonroad" / "ZAM_Urban-7_1_S-2.xml"
GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"


@pytest.mark.shared_data(URBAN, "CommonRoad reference files")
def test_zam_urban_explain_names_the_paper_d_and_the_exact_gap():
    sc = tv.load_scenario(URBAN)
    full = tv.evaluate(sc).pair("99")
    # at t = 0 (the initial states): the published D 16.37 m, the exact gap 0.78 m
    assert full.t[0] == 0.0 and full.int[0] == pytest.approx(-16.37, abs=0.01)
    assert full.exact.value[0] == pytest.approx(-0.78, abs=0.01)
    # obstacle 99 at its initial state alone (as the issue saw it, before its
    # occupancy set was read): that moment is the worst, and the methods disagree
    a = sc.agent("99")
    first = replace(a, t=a.t[:1], x=a.x[:1], y=a.y[:1], heading=a.heading[:1],
                    speed=a.speed[:1], sizes=a.sizes[:1])  # fmt: skip
    ev = tv.evaluate(replace(sc, agents=(first, sc.agent("100"))))
    w = ev.worst
    assert w.other == "99" and ev.params.method == "paper" and w.t.size == 1
    assert w.methods_disagree
    text = ev.explain()
    paper, (exact, t_exact) = w.max_int, w.exact_max
    assert f"the paper method's sampled D puts the zones {-paper:.4g} m apart" in text
    assert f"the exact gap is {-exact:.4g} m (t = {t_exact:.2f} s)" in text
    # the biased value is never stated as the truth
    assert f"the zones stay {-paper:.4g} m apart" not in text
    assert "C_safe uses the paper method's" in text


def test_exact_closest_points_are_the_exact_gap_and_lie_on_both_zones():
    ev = tv.evaluate(tv.load_scenario("intersection_yield"), ttc_th=0.5)
    w = ev.worst
    ex = w.exact
    apart = ~ex.overlap
    assert apart.sum() > 10 and np.isnan(ex.n_v[~apart]).all()
    d = np.hypot(*(ex.n_o[apart] - ex.n_v[apart]).T)
    np.testing.assert_allclose(d, -ex.value[apart], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(w.ego_zone[np.flatnonzero(apart)].level(ex.n_v[apart]), 1, atol=1e-9)
    np.testing.assert_allclose(
        w.other_zone[np.flatnonzero(apart)].level(ex.n_o[apart]), 1, atol=1e-9
    )
    # against brute force: the nearest of 4,000 boundary points of each zone
    i = int(np.flatnonzero(apart)[0])
    a, b = w.ego_zone[i : i + 1].boundary(4000)[0], w.other_zone[i : i + 1].boundary(4000)[0]
    brute = np.min(np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1)))
    assert -ex.value[i] == pytest.approx(brute, abs=1e-3) and -ex.value[i] <= brute
    # the method's own points stay where they were (the paper's N_v, N_o)
    assert w.interaction.method == "paper" and w.exact is not w.interaction
    exact_ev = tv.evaluate(tv.load_scenario("intersection_yield"), method="exact", ttc_th=0.5)
    assert exact_ev.worst.exact is exact_ev.worst.interaction


def _nested(method):
    """A slow narrow ego whose zone lies inside a fast car's long zone beside it."""
    t = np.array([0.0, 0.1, 0.2, 0.3])
    ego = Agent("ego", "car", 4.0, 1.0, t, 1.0 * t, 0 * t, 0 * t, np.ones(4))
    opp = Agent("o", "car", 4.0, 2.0, t, 5 + 20 * t, 0 * t, 0 * t, np.full(4, 20.0))
    return tv.evaluate(tv.Scenario("n", "ego", (ego, opp), tv.Params(method=method), source="h"))


def test_a_sign_disagreement_is_said_in_the_explain_line_and_the_decision():
    ev = _nested("paper-literal")  # its one-way test misses the nested zones
    w = ev.worst
    exact, _ = w.exact_max
    assert w.max_int < 0 < exact and w.methods_disagree
    text = ev.explain()
    assert f"the paper-literal method's sampled D puts the zones {-w.max_int:.4g} m apart" in text
    assert f"the exact overlap is {exact:.4g} m²" in text
    d = decision(ev)
    assert d.exact_max_int == exact
    assert (
        f"; the zones overlap by {exact:.3g} m² exactly "
        f"(the paper-literal method's sampled D: {-w.max_int:.3g} m apart)."
    ) in d.sentence()
    # the corrected test sees the overlap; exact and corrected agree within 2x: one value
    agreeing = _nested("paper")
    assert agreeing.worst.max_int > 0 and not agreeing.worst.methods_disagree
    assert decision(agreeing).exact_max_int is None
    assert "exact" not in agreeing.explain() and "exact" not in decision(agreeing).sentence()


def test_the_disagreement_rule():
    ev = tv.evaluate(tv.load_scenario("intersection_yield"))
    w = ev.worst
    ratio = max(w.max_int, w.exact_max[0]) / min(w.max_int, w.exact_max[0])
    assert 1 < ratio < DISAGREE_RATIO and not w.methods_disagree  # 5.22 vs 5.42 m²
    assert not tv.evaluate(
        tv.load_scenario("intersection_yield"), method="exact"
    ).worst.methods_disagree


def test_a_standing_ego_is_not_said_to_travel():
    """A recorded ego that never moves (the Waymo sample's 2406): Q's time term is
    the record's length, and the explain line says so."""
    t = np.arange(0.0, 9.01, 0.1)
    still = Agent("ego", "car", 4.5, 2.0, t, 0 * t, 0 * t, 0 * t, 0 * t)
    moving = Agent("o", "car", 4.5, 2.0, t, 8 * t, 0 * t + 30, 0 * t, 0 * t + 8)
    ev = tv.evaluate(tv.Scenario("still", "ego", (still, moving)))
    assert ev.dominant_term == "time"
    assert "The ego stands the whole track: T_global = 9.00 s is the length of its record" in (
        ev.explain()
    )
    going = tv.evaluate(tv.Scenario("going", "ego", (replace(still, x=5 * t, speed=0 * t + 5),
                                                      moving)))  # fmt: skip
    assert "stands" not in going.explain()


@pytest.mark.parametrize("smoothing", ["none", "savgol"])
def test_a_peak_is_called_an_edge_value_exactly_where_its_stencil_is_not_centred(smoothing):
    """The jerk at sample k rests on a centred fit (savgol: the operator's row k
    is the window centred on k) or centred differences (none: the end values
    repeat their neighbours'); the words name exactly the other samples."""
    from trajeval_viz.comfort import jerks
    from trajeval_viz.evaluation import edge_words, savgol_operator

    n, p = 21, tv.Params(smoothing=smoothing)
    t = np.arange(n) * 0.1
    if smoothing == "savgol":
        op = savgol_operator(n, p.savgol_window, p.savgol_order)
        half = p.savgol_window // 2
        middle = op[n // 2, n // 2 - half : n // 2 + half + 1]  # a centred row's weights
        centred = [half <= k < n - half and np.allclose(op[k, k - half : k + half + 1], middle)
                   and np.isclose(op[k].sum(), middle.sum()) for k in range(n)]  # fmt: skip
    else:
        rng = np.random.default_rng(3)
        jl, _ = jerks(t, rng.uniform(5, 10, n), np.zeros(n))
        centred = [0 < k < n - 1 for k in range(n)]
        assert jl[0] == jl[1] and jl[-1] == jl[-2]  # the ends repeat their neighbours
    for k in range(n):
        words = edge_words(k, n, p)
        assert (words == "") == centred[k], k
        if words:
            assert words == "an edge value, less certain"


@pytest.mark.shared_data(GAR, "CommonRoad reference files")
def test_deu_gar_lateral_peak_at_the_first_sample_is_called_an_edge_value():
    ev = tv.evaluate(tv.load_scenario(GAR))
    assert ev.c_lat > 0 and int(np.argmax(np.abs(ev.j_lat))) == 0
    assert "(peak at t = 0.00 s, an edge value, less certain)" in ev.explain()


def test_both_jerks_beyond_their_thresholds_are_one_sentence_with_each_peak():
    """Both over: one sentence (the readout's text stays short), each margin and
    peak time in order, an edge note beside the peak it concerns."""
    t = np.arange(0.0, 10.01, 0.1)
    speed = 8.0 + 2.0 * np.sin(t)  # j_long about -2 sin t
    heading = 0.05 * np.sin(2.0 * t)  # j_lat about v psi'' = 8 * 0.2 sin 2t
    step = np.diff(t, prepend=0.0)
    x, y = np.cumsum(speed * np.cos(heading) * step), np.cumsum(speed * np.sin(heading) * step)
    ego = Agent("ego", "car", 4.5, 1.8, t, x, y, heading, speed)
    ev = tv.evaluate(tv.Scenario("s", "ego", (ego,)))
    assert ev.c_longi > 0 and ev.c_lat > 0
    kl, kt = (int(np.argmax(np.abs(j))) for j in (ev.j_long, ev.j_lat))
    text = ev.explain()
    assert text.count("exceed") == 1 and "|j_long| and |j_lat| exceed τ by" in text
    assert f"by {ev.c_longi:.4g} and {ev.c_lat:.4g} m/s³" in text
    assert f"peaks at t = {ev.t[kl]:.2f} s" in text and f"{ev.t[kt]:.2f} s" in text

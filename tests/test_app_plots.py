"""The side-panel plot data: uPlot draws a straight line across NaN, so gaps in the
data must never be next to a finite value that does not belong there."""

from dataclasses import replace

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import SHARED
from trajeval_viz_app import plots
from trajeval_viz_app.controls import PARAM_LABELS

import trajeval_viz as tv


def test_the_cursor_sample_is_nan_outside_a_series_and_in_its_gaps():
    x = np.arange(6.0)
    y = np.array([np.nan, np.nan, 1.0, 2.0, np.nan, 4.0])
    for t in (0.5, -1.0, 9.0, 3.5):  # before the series, outside x, beside the NaN at 4
        xs, got, _ = plots.with_cursor(x, [y], t)
        k = int(np.searchsorted(x, t))
        assert xs[k] == xs[k + 1] == t and np.isnan(got[k]) and np.isnan(got[k + 1]), t
    for t, expected in ((2.5, 1.5), (3.0, 2.0), (2.0, 1.0)):
        xs, got, cursor = plots.with_cursor(x, [y], t)
        k = int(np.searchsorted(x, t))
        assert got[k] == got[k + 1] == pytest.approx(expected)
        assert np.nanmin(cursor) == 0.0 and np.nanmax(cursor) == 4.0  # the range, with 0
        np.testing.assert_array_equal(np.delete(got, [k, k + 1]), y)  # the rest untouched


def test_an_opponent_track_with_a_gap_is_drawn_as_separate_runs():
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    opp = sc.agent("opponent")
    keep = np.r_[0:40, 70 : opp.t.size]  # 3 s of the track missing
    gappy = replace(opp, **{f: getattr(opp, f)[keep] for f in ("t", "x", "y", "heading", "speed")})
    sc = replace(sc, agents=tuple(gappy if a.id == "opponent" else a for a in sc.agents))
    ev = tv.evaluate(sc)
    pair = ev.pair("opponent")
    assert np.diff(pair.steps).max() > 1  # the evaluation knows the gap
    labels, colors, ys = plots.int_series(ev, {"opponent": (1, 2, 3)})
    assert labels == ["opponent", "opponent"] and colors == [(1, 2, 3)] * 2
    first, second = (np.flatnonzero(np.isfinite(y)) for y in ys)
    assert first.max() < second.min() - 1  # nothing drawn across the gap
    np.testing.assert_array_equal(np.r_[first, second], pair.steps)
    spec = plots.int_plot(ev, float(ev.t[first.max() + 2]), {})  # the cursor in the gap
    assert len(spec["series"]) == len(spec["data"]) == 1 + 2 + 4  # + zero, moments, missed, now
    legend = plots.int_legend(ev, float(ev.t[first.max() + 2]), {})
    assert legend.count('title="opponent"') == 1 and "<b>absent</b>" in legend  # in the gap


def test_int_axis_ticks_are_labelled_with_their_units():
    ticks, names = plots.int_ticks(-69.0, 7.8)  # the bundled scenario at TTC 3
    assert ticks == (-50, -10, -2, 0, 5)  # thinned: no two labels closer than 1/7 of the axis
    assert names == ("−50 m", "−10 m", "−2 m", "0", "5 m²")
    assert plots.int_ticks(-1.15, 1.15)[0] == (-1, 0, 1)  # a small range keeps ±1


def test_the_legend_states_values_at_the_cursor_and_leaves_helpers_out():
    ev = tv.evaluate(tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO))
    t = float(ev.worst.t_max_int)
    legend = plots.jerk_legend(ev, t)
    k = int(np.argmin(np.abs(ev.t - t)))
    assert f"{ev.j_long[k]:+.4f}".replace("-", "−") in legend
    assert "now" not in legend and "τ" in legend
    assert "5.218 m²" in plots.int_legend(ev, t, {})


def _fake_sweep(values, firsts, t_global, stop, max_int):
    from types import SimpleNamespace

    from trajeval_viz.decision import Decision
    from trajeval_viz.optimization.sweep import Sweep

    decisions = tuple(
        Decision(0.0, s, t, "o", f, None, None)
        for f, t, s in zip(firsts, t_global, stop, strict=True)
    )
    results = tuple(
        SimpleNamespace(after=SimpleNamespace(t_global=t, worst=SimpleNamespace(max_int=m)))
        for t, m in zip(t_global, max_int, strict=True)
    )
    return Sweep("w1", np.asarray(values, float), results, decisions)


def test_the_sweep_strip_draws_log_values_with_their_names_and_marks_the_flips():
    values = np.geomspace(0.1, 100, 4)
    sw = _fake_sweep(values, ["o", "o", "ego", "ego"], [18.0, 17.5, 12.0, 11.0],
                     [1.0, 0.5, 0.0, 0.0], [-0.5, -0.3, 0.2, 0.4])  # fmt: skip
    props = plots.sweep_plot(sw, current=1.0)
    x, t_global, stand, flips, max_int, overlaps, cursor = props["data"]
    k = int(np.searchsorted(np.log10(values), 0.0))  # the cursor at w1 = 1 (log10 0)
    assert x[k] == x[k + 1] == 0.0
    np.testing.assert_allclose(np.delete(x, [k, k + 1]), np.log10(values))
    np.testing.assert_array_equal(np.delete(t_global, [k, k + 1]), sw.t_global)
    marked = np.delete(flips, [k, k + 1])
    assert np.isnan(marked[[0, 1, 3]]).all() and marked[2] == 12.0  # the flip at index 2
    assert sw.flips == [2]
    axis = props["axes"][0]
    assert axis["splits"] == (-1.0, 0.0, 1.0, 2.0) and axis["values"] == ("0.1", "1", "10", "100")
    named = plots.sweep_plot(sw, 1.0, PARAM_LABELS)["axes"][0]
    assert named["label"] == "w1 (time), log scale"
    assert props["series"][4]["scale"] == "int" and "int" in props["scales"]
    assert "Flips between w1 1 and 10 (yields → goes first)" in plots.sweep_legend(sw)
    marked = np.delete(overlaps, [k, k + 1])  # red where the zones overlap (max Int > 0)
    assert np.isnan(marked[:2]).all() and list(marked[2:]) == [0.2, 0.4]
    # before any sweep: an empty strip, still valid for uPlot (two x samples)
    empty = plots.sweep_plot(None, None)
    assert len(empty["data"][0]) == 4 and np.isnan(empty["data"][1]).all()


def test_a_tick_axis_labels_its_ticks_and_never_minus_zero():
    axis = plots.tick_axis("arrival t (s)", (-0.0, 2.0, 4.5), plots.SECONDS_AXIS)
    assert axis["values"] == ("0", "2", "4.5") and axis["splits"] == (-0.0, 2.0, 4.5)
    assert axis["size"] == plots.SECONDS_AXIS and axis["label"] == "arrival t (s)"


def test_no_line_draws_sample_dots_that_read_as_moments():
    """DEU_Gar's 21 samples: uPlot dotted every sample of the sparse lines (the 0
    line, ±tau, the opponents), hollow dots like the legend's moments. Only the
    moment series show points."""
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    ev = tv.evaluate(sc)
    for spec in (
        plots.int_plot(ev, 1.0, {}),
        plots.ttc_plot(ev, 1.0, {}),
        plots.jerk_plot(ev, 1.0),
    ):
        for series in spec["series"][1:]:
            dots = series["label"] in ("moments", "missed contact", "min TTC", "peaks")
            assert series["points"]["show"] is dots, series["label"]


SCENARIONET = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"


def test_an_opponent_sharing_a_drawn_opponents_colour_is_dashed():
    """The palette repeats after eight opponents: two drawn opponents of one colour
    are told apart by a dashed line (the second), in the plot and in its legend."""
    assert plots.shared_colour(
        ["a", "b", "a", "c"], [(1, 1, 1), (2, 2, 2), (1, 1, 1), (1, 1, 1)]
    ) == [
        False,
        False,
        False,  # a's second run: the same opponent
        True,
    ]


@pytest.mark.shared_data(SCENARIONET, "ScenarioNet")
def test_scenarionets_two_orange_opponents_are_told_apart():
    """ScenarioNet's 2 (nearest) and 11 (ninth nearest) were both solid orange
    lines in Int(t), with identical legend swatches."""
    from trajeval_viz.palette import opponent_colors

    sc = tv.load_scenario(SCENARIONET)
    ev = tv.evaluate(sc)
    colors = opponent_colors(sc, sc.ego)
    assert colors["2"] == colors["11"]
    spec = plots.int_plot(ev, 19.7, colors)
    dash = {s["label"]: s.get("dash") for s in spec["series"][1:]}
    assert dash["2"] is None and tuple(dash["11"]) == plots.SHARED_DASH
    legend = plots.int_legend(ev, 19.7, colors)
    eleven = legend[legend.index('title="11"') :]
    assert eleven.split("</span>")[0].count("dashed") == 1 and "3px solid" in legend

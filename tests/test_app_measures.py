"""The surrogate measures in the debugger: the TTC(t) plot under Int(t) (same time
cursor), its legend, and the min-TTC and min-PET moments to jump to; from Python
and in a real headless Chromium at 1400x900 and 1920x1080."""

import numpy as np
import pytest
from chromium import needs_chromium
from shared_data import SHARED
from test_app_browser import SIZES, open_page, wait_until
from trajeval_viz_app import plots
from trajeval_viz_app.fmt import num


def test_the_ttc_plot_draws_the_pairs_ttc_with_the_int_plots_cursor(app):
    s, ev = app.s, app.s.evaluation
    pair = ev.pair("opponent")
    ttc = plots.ttc_plot(ev, s.time, s.colors, s.moments)
    cur = plots.int_plot(ev, s.time, s.colors, s.moments)
    np.testing.assert_array_equal(ttc["data"][0], cur["data"][0])  # one time axis
    k = int(np.searchsorted(ev.t, s.time))
    line = np.delete(ttc["data"][1], [k, k + 1])
    want = np.where(pair.ttc <= plots.TTC_CAP, pair.ttc, np.nan)  # inf: never, not drawn
    np.testing.assert_array_equal(line, want)
    cursor = ttc["data"][-1]  # the cursor: at the time, over the whole axis
    assert ttc["data"][0][k] == ttc["data"][0][k + 1] == s.time
    assert (cursor[k], cursor[k + 1]) == (0.0, plots.TTC_CAP)
    assert np.isnan(np.delete(cursor, [k, k + 1])).all()


def test_the_min_ttc_and_min_pet_moments_are_jumped_to(app):
    pair = app.s.evaluation.pair("opponent")
    for prefix, t in (("min TTC", pair.t_min_ttc), ("min PET", pair.t_pet)):
        label = next(k for k in app.readout.jump.options if k.startswith(prefix))
        app.readout.jump.value = label
        app.readout._on_jump(None)
        assert app.s.time == pytest.approx(t, abs=0.051)  # snapped to the 0.1 s steps


def test_the_legend_says_the_ttc_now_and_the_least_values(app):
    ev = app.s.evaluation
    pair = ev.pair("opponent")
    app.readout.go_to(pair.t_min_ttc)
    legend = app.readout.int_legend.content
    assert f"opponent <b>{num(pair.min_ttc, 's')}</b>" in legend
    assert f"min TTC <b>{num(pair.min_ttc, 's')}</b>" in legend
    assert f"min PET <b>{num(pair.pet, 's')}</b>" in legend
    app.readout.go_to(float(ev.t[-1]))  # past the crossing: the boxes never meet
    assert np.isinf(pair.ttc[-1]) and "opponent <b>never</b>" in app.readout.int_legend.content


@needs_chromium
@pytest.mark.parametrize("size", SIZES)
def test_ttc_plot_and_jumps_in_the_browser_without_scrolling(browser, app, size):
    page = open_page(browser, app, size)
    pair = app.s.evaluation.pair("opponent")
    legend = page.locator(".tv-plot-legend", has_text="min TTC").first
    assert wait_until(lambda: legend.is_visible(), 20)
    shown = page.locator(".uplot >> visible=true")
    assert wait_until(lambda: shown.count() == 3, 20)  # Int(t), TTC(t) under it, jerk
    int_box, ttc_box, jerk_box = (p.bounding_box() for p in shown.all())
    assert int_box["y"] + int_box["height"] <= ttc_box["y"] < jerk_box["y"]
    assert abs(ttc_box["x"] - int_box["x"]) < 1 and abs(ttc_box["width"] - int_box["width"]) < 1
    page.get_by_role("button", name="min PET").first.click()
    assert wait_until(lambda: abs(app.s.time - pair.t_pet) < 0.051)
    page.get_by_role("button", name="min TTC").first.click()
    assert wait_until(lambda: abs(app.s.time - pair.t_min_ttc) < 1e-9)
    text = f"opponent {num(pair.min_ttc, 's')}"
    assert wait_until(lambda: text in legend.inner_text())
    for p in page.locator(".uplot >> visible=true").all():  # every plot in view
        b = p.bounding_box()
        assert b["y"] >= 0 and b["y"] + b["height"] <= size[1]
    b = legend.bounding_box()
    assert b["y"] + b["height"] <= size[1]
    assert page.evaluate("() => [window.scrollX, window.scrollY]") == [0, 0]
    scrolled = page.evaluate(
        "() => [...document.querySelectorAll('.mantine-ScrollArea-viewport')]"
        ".filter(e => e.scrollHeight > e.clientHeight + 2).length"
    )
    assert scrolled == 0  # no side panel needs scrolling
    page.close()


URBAN = SHARED / "commonroad" / "ZAM_Urban-7_1_S-2.xml"


@pytest.mark.shared_data(URBAN, "CommonRoad")
def test_a_negative_min_pet_is_explained_beside_it():
    """ZAM_Urban's min PET of −0.60 s stood in the legend unexplained: a negative
    PET is SSAM's 'both occupied one spot at once'; a positive one gets no note."""
    import trajeval_viz as tv

    ev = tv.evaluate(tv.load_scenario(URBAN))
    assert ev.pair("99").pet < 0
    legend = plots.ttc_legend(ev, 4.25, {"99": (255, 128, 0)})
    assert f"min PET <b>{num(ev.pair('99').pet, 's')}</b>" in legend
    assert "(&lt; 0: both on one spot at once)" in legend


def test_a_positive_min_pet_has_no_note(app):
    pair = app.s.evaluation.pair("opponent")
    assert pair.pet > 0 and "&lt; 0" not in app.readout.int_legend.content

"""The debugger in a real headless Chromium: a refused value leaves the session
working, typed numbers are taken as typed, and the live status never calls an
unsafe plan settled."""

import re

import pytest
from shared_data import AV2_SCENARIO, SHARED, WAYMO, needs_av2
from test_app_browser import (  # noqa: F401
    after_first_round,
    number_box,
    open_page,
    pytestmark,
    readout,
    type_into,
    wait_for_round,
    wait_until,
)
from trajeval_viz_app.fmt import interaction


def toasts(page) -> list[str]:
    return page.locator(".mantine-Notification-root").all_inner_texts()


def refused(page) -> list[str]:
    return [t for t in toasts(page) if "Value refused" in t]


def test_a_refused_ttc_leaves_the_session_working(browser, app):
    sent, notify = [], app.notify
    app.notify = lambda title, body, *a, **k: (sent.append(title), notify(title, body, *a, **k))
    page = open_page(browser, app)
    page.get_by_role("tab", name="Params").click()
    type_into(page, "TTC threshold", "-3")
    assert wait_until(lambda: refused(page))
    assert "TTC threshold: must be >= 0" in refused(page)[0]
    assert wait_until(lambda: number_box(page, "TTC threshold").input_value() == "1.5")
    before = readout(page, "max Int")
    type_into(page, "TTC threshold", "2")
    assert wait_until(lambda: app.s.evaluation.params.ttc_th == 2.0)
    assert wait_until(lambda: readout(page, "max Int") != before)
    assert readout(page, "max Int").startswith(interaction(app.s.evaluation.worst.max_int))
    type_into(page, "d_safe", "1")
    assert wait_until(lambda: app.s.evaluation.params.d_safe == 1.0)
    page.wait_for_timeout(500)
    assert sent == ["Value refused"]  # one message, not one per later change
    page.close()


@pytest.mark.parametrize(
    ("label", "text", "key", "value"),
    [
        ("w2 (safety)", "0.05", "w2", 0.05),
        ("w2 (safety)", "0.01", "w2", 0.01),
        ("w1 (time)", "0.25", "w1", 0.25),
        ("w1 (time)", "1e12", "w1", 1e12),
    ],
)
def test_typed_weights_are_taken_as_typed(browser, app, label, text, key, value):
    page = open_page(browser, app)
    page.get_by_role("tab", name="Params").click()
    type_into(page, label, text)
    assert wait_until(lambda: getattr(app.s.evaluation.params, key) == value)
    page.wait_for_timeout(300)
    assert number_box(page, label).input_value() == text  # the field still says what was typed
    assert not refused(page)
    changed = page.locator(".tv-state").inner_text()
    assert re.search(rf"\b{key} {re.escape(f'{value:g}')}", changed)
    page.close()


def test_ttc_and_d_safe_take_what_is_typed_and_refuse_what_is_beyond_their_bounds(browser, app):
    sent, notify = [], app.notify
    app.notify = lambda title, body, *a, **k: (sent.append(title), notify(title, body, *a, **k))
    page = open_page(browser, app)
    page.get_by_role("tab", name="Params").click()
    box = number_box(page, "d_safe")
    type_into(page, "d_safe", "1e9")
    assert wait_until(lambda: refused(page))
    (message,) = refused(page)
    assert "d_safe: must be at most 100 m (a margin wider than a road scene), got 1e+09" in message
    assert "(kept 0.5)" in message and app.s.params.d_safe == 0.5
    assert wait_until(lambda: box.input_value() == "0.5")  # back to the last accepted value
    for label, text, key, value in (
        ("TTC threshold", "1.2345678", "ttc_th", 1.2345678),
        ("d_safe", "2.5e-1", "d_safe", 0.25),
    ):
        type_into(page, label, text)
        assert wait_until(lambda: getattr(app.s.evaluation.params, key) == value)  # noqa: B023
        page.wait_for_timeout(300)
        assert number_box(page, label).input_value() == text  # never rounded nor rewritten
    assert sent == ["Value refused"]  # the valid values refused nothing (a toast may have closed)
    page.close()


def test_the_live_status_never_calls_an_overlapping_plan_settled(browser, open_app):
    app = open_app(auto=True)
    page, status = after_first_round(browser, app)
    type_into(page, "d_safe", "2")
    type_into(page, "TTC threshold", "3")
    assert wait_for_round(app, status, ttc_th=3.0)
    worst = app.s.evaluation.worst
    assert worst.max_int > 0  # no plan keeps the zones apart under these parameters
    text = status.inner_text()
    assert text.startswith(
        f"No plan found keeps the zones apart: best overlap {interaction(worst.max_int)}"
    )
    assert "tv-live-unsafe" in status.get_attribute("class")
    assert "tv-live-done" not in status.get_attribute("class")  # not success green
    colour = status.evaluate("e => getComputedStyle(e).backgroundColor")
    assert colour != "rgb(220, 252, 231)"  # the green of "done"
    page.close()


DEU_GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"


@pytest.mark.parametrize(
    ("path", "size"),
    [
        pytest.param(AV2_SCENARIO, (1400, 900), marks=needs_av2),
        pytest.param(DEU_GAR, (1400, 900), marks=pytest.mark.shared_data(DEU_GAR, "CommonRoad")),
        pytest.param(DEU_GAR, (1920, 1080), marks=pytest.mark.shared_data(DEU_GAR, "CommonRoad")),
    ],
)
def test_the_readout_fits_and_the_scene_is_drawn_at_once_on_recorded_data(
    browser, path, size, open_app
):
    """The right panel does not scroll (the jerk legend on screen) with a warning
    and two rows of Jump buttons; the scene is not drawn faded while an
    environment map loads."""
    app = open_app(path, auto=None)
    page = open_page(browser, app, size)
    canvas = page.locator("canvas").first
    assert canvas.evaluate("e => getComputedStyle(e).opacity") == "1"
    legend = page.locator(".tv-plot-legend", has_text="j_long").first
    assert wait_until(lambda: legend.is_visible())
    box = legend.bounding_box()
    assert box["y"] + box["height"] <= size[1]
    page.close()


SCENARIONET = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"
RIGHT_PANEL = """() => { const v = [...document.querySelectorAll('.mantine-ScrollArea-viewport')]
  .filter(e => e.getBoundingClientRect().x > window.innerWidth / 2)[0];
  return [v.scrollHeight, v.clientHeight]; }"""


def _fits(page, size) -> bool:
    scroll, client = page.evaluate(RIGHT_PANEL)
    legend = page.locator(".tv-plot-legend", has_text="j_long").first.bounding_box()
    return scroll <= client + 1 and legend["y"] + legend["height"] <= size[1]


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(AV2_SCENARIO, marks=needs_av2),
        pytest.param(DEU_GAR, marks=pytest.mark.shared_data(DEU_GAR, "CommonRoad")),
        pytest.param(WAYMO, marks=pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")),
        pytest.param(SCENARIONET, marks=pytest.mark.shared_data(SCENARIONET, "ScenarioNet")),
    ],
    ids=("av2", "deu_gar", "waymo", "scenarionet"),
)
def test_the_right_panel_never_scrolls_at_1400x900_even_after_edits(browser, path, open_app):
    """docs/debugger.md: all on screen at once at 1400x900. The right panel's
    content is no taller than the panel, the jerk legend inside the window, as
    opened and once the text grows (an optimized track made stale by changed
    parameters, a selected agent's row, the continuous check's moments)."""
    size = (1400, 900)
    app = open_app(path, auto=False)
    page = open_page(browser, app, size)
    page.locator(".tv-plot-legend", has_text="j_long").first.wait_for()
    assert wait_until(lambda: _fits(page, size)), page.evaluate(RIGHT_PANEL)
    run = app.optimize  # a short run, shown; then the edits make it stale
    run.particles.value, run.iterations.value = 8, 5
    run.on_run(None)
    run.run.wait(120)
    app.params.w1.value = "3"
    app.params.continuous.value = True
    other = app.s.evaluation.worst.other
    app.scene._clicked(other)  # noqa: SLF001 - a click on the worst opponent's box
    state = page.locator(".tv-state")
    said = "optimized for other parameters (w1 1 → 3" if app.s.shown == "optimized" else "w1 3"
    assert wait_until(lambda: said in state.inner_text())
    assert wait_until(lambda: page.locator("td", has_text="selected").count() > 0)
    assert wait_until(lambda: _fits(page, size)), page.evaluate(RIGHT_PANEL)
    page.close()

"""The Closed loop tab in a real headless Chromium: replay from the page, the
executed track shown, the tick's plan drawn, the strip and the error plot in
view, the flip named, and its button moving the time there."""

import numpy as np
import trajeval_viz.data
from chromium import needs_chromium
from test_app_browser import SIZES, canvas_pixels, open_page, set_number, shown, wait_until
from trajeval_viz_app.replays import track_name

from trajeval_viz.palette import EGO

pytestmark = needs_chromium


def in_view(box, size) -> bool:
    return (
        box is not None
        and box["x"] >= 0
        and box["y"] >= 0
        and box["x"] + box["width"] <= size[0]
        and box["y"] + box["height"] <= size[1]
    )


def test_replay_from_the_page_shows_the_executed_track_plan_strip_and_a_jumpable_flip(
    browser, open_app
):
    app = open_app(trajeval_viz.data.DATA_DIR / "intersection_braking.json")
    name = track_name("cv", 0.5)
    page = open_page(browser, app, SIZES[0])
    page.get_by_role("tab", name="Closed loop").click()
    page.get_by_role("button", name="Replay").click()
    page.locator(".tv-status", has_text="Running").first.wait_for(timeout=20_000)
    page.locator(".tv-status", has_text="Done").first.wait_for(timeout=240_000)
    state = page.locator(".tv-state").first
    assert wait_until(lambda: name in state.inner_text(), 20)
    assert "perfect tracking" in state.inner_text()
    assert app.s.shown == name and app.scene.handles["closed_loop/plan"].visible
    rp = app.closed_loop.replay
    (k,) = rp.flips()
    flip = rp.ticks[k]
    button = page.get_by_role("button", name=f"{flip.t:.1f} s → goes before opponent")
    assert wait_until(lambda: button.is_visible(), 20)
    set_number(page, "Time (s)", "0")
    assert wait_until(lambda: app.s.time == 0.0)
    button.click()
    assert wait_until(lambda: abs(app.s.time - flip.t) < 1e-6)
    assert wait_until(lambda: f"t = {flip.t:.2f} s" in shown(state))
    now = page.locator(".tv-explain", has_text="Tick in force").first
    assert wait_until(lambda: f"t = {flip.t:.1f} s ({k + 1} of" in shown(now))

    def blue() -> int:  # the executed track, the plan and the ego's box
        px, _ = canvas_pixels(page)
        return int((np.abs(px - np.array(EGO)).sum(axis=-1) < 60).sum())

    assert wait_until(lambda: blue() > 300, 20)
    for size in SIZES:  # the tab's plots and the flip button fit the window
        if size != SIZES[0]:
            page.close()
            page = open_page(browser, app, size)
            page.get_by_role("tab", name="Closed loop").click()
        strip = page.locator(".tv-plot-legend", has_text="top row, who goes first").first
        errors = page.locator(".tv-plot-legend", has_text="ADE / FDE").first
        errors.wait_for(timeout=20_000)
        jump = page.get_by_role("button", name=f"{flip.t:.1f} s → goes before opponent")
        for b in (strip, errors, jump, page.locator(".tv-state").first):
            assert in_view(b.bounding_box(), size), size
        page.get_by_text("Summary: loop vs open-loop optimum and log").first.click()
        table = page.locator(".tv-metrics", has_text="goes first").first  # fits the tab
        table.wait_for(timeout=20_000)
        edge = page.get_by_role("button", name="Replay").first.bounding_box()
        box = table.bounding_box()
        assert box["x"] + box["width"] <= edge["x"] + edge["width"] + 1, (size, box, edge)
        page.get_by_text("Summary: loop vs open-loop optimum and log").first.click()  # fold
        table.wait_for(state="hidden", timeout=20_000)
        plots = page.locator(".uplot >> visible=true").all()
        assert len(plots) >= 4  # the strip and the error plot, the Int(t) and jerk plots
        for plot in plots:
            assert in_view(plot.bounding_box(), size), size
        assert page.evaluate("() => [window.scrollX, window.scrollY]") == [0, 0]
    page.close()

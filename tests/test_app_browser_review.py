"""The debugger in a real headless Chromium, as a demanding reviewer reads it:
the live status says what its round answers, in the parameters' own labels, and
nothing is cut off."""

import pytest
from test_app_browser import (  # noqa: F401
    canvas_pixels,
    number_box,
    open_page,
    pytestmark,
    screen_point,
    wait_until,
)


def fits(locator) -> bool:
    """The element shows all of its text: nothing clipped inside it, and it lies
    within its panel's width."""
    return locator.evaluate(
        """e => {
            const r = e.getBoundingClientRect();
            let p = e.parentElement;
            while (p && getComputedStyle(p).overflowX === 'visible') p = p.parentElement;
            const q = p ? p.getBoundingClientRect() : {left: 0, right: innerWidth};
            return e.scrollWidth <= e.clientWidth + 1 && e.scrollHeight <= e.clientHeight + 1
                && r.left >= q.left - 1 && r.right <= q.right + 1;
        }"""
    )


def test_the_live_status_names_what_started_its_round_in_the_panels_labels(browser, open_app):
    app = open_app(auto=None)
    page = open_page(browser, app)
    page.get_by_role("tab", name="Params").click()
    status = page.locator(".tv-live").first
    assert wait_until(lambda: "swept" in status.inner_text(), 120)  # the first round
    text = status.inner_text()
    assert "after opening the scenario" in text
    assert "after the change" not in text  # no change was made
    assert "w1 (time) swept in" in text
    assert fits(status)
    box = number_box(page, "TTC threshold")
    box.click()
    box.fill("2")
    assert wait_until(
        lambda: (
            app.s.optimization is not None
            and app.s.optimization.problem.params.ttc_th == 2.0
            and "swept" in status.inner_text()
        ),
        180,
    )
    text = status.inner_text()
    assert "after the change" in text
    assert "TTC threshold (s) swept in" in text and "ttc_th" not in text
    assert fits(status)
    page.close()


def in_canvas(page, client, xy) -> bool:
    """Whether the ground point ``xy`` (m) is drawn within the canvas (between the
    docked panels), from the client's camera."""
    _, box = canvas_pixels(page)
    sx, sy = screen_point(client, box, xy)
    return box["x"] < sx < box["x"] + box["width"] and box["y"] < sy < box["y"] + box["height"]


def test_a_change_that_moves_the_time_to_the_new_worst_moment_moves_the_camera(browser, open_app):
    app = open_app(auto=None)
    page = open_page(browser, app)
    page.get_by_role("tab", name="Params").click()
    status = page.locator(".tv-live").first
    assert wait_until(lambda: "swept" in status.inner_text(), 120)  # the first round
    client, before = app.clients[0], app.s.time
    x, y, _ = app.scene.positions[app.s.ego]
    height = float(client.camera.position[2])
    client.camera.position = (x + 500.0, y - 1e-2, height)  # the user looks elsewhere
    client.camera.look_at = (x + 500.0, y, 0.0)
    assert wait_until(lambda: not in_canvas(page, client, (x, y)))
    box = number_box(page, "TTC threshold")
    box.click()
    box.fill("1")
    assert wait_until(
        lambda: (
            app.s.optimization is not None
            and app.s.optimization.problem.params.ttc_th == 1.0
            and "swept" in status.inner_text()
        ),
        180,
    )
    worst = app.s.evaluation.worst
    assert app.s.time == pytest.approx(worst.t_max_int) and app.s.time != before
    for agent in (app.s.ego, worst.other):  # the camera moved there too
        ax, ay, _ = app.scene.positions[agent]
        assert wait_until(lambda ax=ax, ay=ay: in_canvas(page, client, (ax, ay))), agent
    page.close()

"""The debugger in a real headless Chromium, as a demanding reviewer reads it:
the live status says what its round answers, in the parameters' own labels, and
nothing is cut off."""

import numpy as np
import pytest
from shared_data import SHARED
from test_app_browser import (  # noqa: F401
    after_first_round,
    canvas_pixels,
    number_box,
    open_page,
    pytestmark,
    screen_point,
    type_into,
    wait_for_round,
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
    page, status = after_first_round(browser, app)
    text = status.inner_text()
    assert "after opening the scenario" in text
    assert "after the change" not in text  # no change was made
    assert "w1 (time) swept in" in text
    assert fits(status)
    type_into(page, "TTC threshold", "2")
    assert wait_for_round(app, status, ttc_th=2.0)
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
    page, status = after_first_round(browser, app)
    client, before = app.clients[0], app.s.time
    x, y, _ = app.scene.positions[app.s.ego]
    height = float(client.camera.position[2])
    client.camera.position = (x + 500.0, y - 1e-2, height)  # the user looks elsewhere
    client.camera.look_at = (x + 500.0, y, 0.0)
    assert wait_until(lambda: not in_canvas(page, client, (x, y)))
    type_into(page, "TTC threshold", "1")
    assert wait_for_round(app, status, ttc_th=1.0)
    worst = app.s.evaluation.worst
    assert app.s.time == pytest.approx(worst.t_max_int) and app.s.time != before
    for agent in (app.s.ego, worst.other):  # the camera moved there too
        ax, ay, _ = app.scene.positions[agent]
        assert wait_until(lambda ax=ax, ay=ay: in_canvas(page, client, (ax, ay))), agent
    page.close()


def labels_off_canvas(page, app) -> list[str]:
    """The scene's shown labels whose text (as the scene sizes it, a little wider
    than drawn) does not lie within the canvas."""
    from trajeval_viz_app.scene import LABEL_PRIORITY, _text_box

    client = app.clients[0]
    _, box = canvas_pixels(page)
    cam = client.camera
    mpp = 2 * abs(float(cam.position[2])) * np.tan(float(cam.fov) / 2) / float(cam.image_height)
    out = []
    for name in LABEL_PRIORITY:
        label = app.scene.handles[name]
        if not label.visible:
            continue
        x0, y0, x1, y1 = _text_box(label, mpp)
        z = float(label.position[2])
        for corner in ((x0, y0, z), (x1, y1, z)):
            sx, sy = screen_point(client, box, corner)
            if not (box["x"] <= sx <= box["x"] + box["width"] and 0 <= sy <= box["height"]):
                out.append(f"{label.text} at {sx:.0f}, {sy:.0f} px")
    return out


DEU_GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"


@pytest.mark.shared_data(DEU_GAR, "CommonRoad")
def test_no_label_is_cut_by_a_docked_panel_on_deu_gar(browser, open_app):
    app = open_app(DEU_GAR, auto=None)
    page = open_page(browser, app)
    first = app.scene.handles["labels/first_overlap"]
    assert wait_until(lambda: first.text.startswith("first overlap"))
    page.wait_for_timeout(1000)  # the client's camera reported
    app.scene.place_labels()
    assert labels_off_canvas(page, app) == []
    # the action at 2 s is framed, the footprint of 0 s may lie off the canvas (its
    # label hidden then); from further out it is on it, and so is its label
    client = app.clients[0]
    x, y, z = (float(v) for v in client.camera.position)
    client.camera.position = (x, y, 3 * z)
    client.camera.look_at = (x, y + 1e-2, 0.0)
    home = app.scene._homes["labels/first_overlap"][0]
    assert wait_until(lambda: in_canvas(page, client, home))
    app.scene.place_labels()
    assert first.visible  # room for it inside the canvas
    assert labels_off_canvas(page, app) == []
    page.close()


def test_at_t0_the_ego_is_in_the_canvas_not_under_the_right_panel(browser, app):
    page = open_page(browser, app)
    client = app.clients[0]
    page.wait_for_timeout(1000)
    box = number_box(page, "Time (s)")
    box.click()
    box.fill("0")
    box.press("Enter")
    assert wait_until(lambda: app.s.time == 0.0)
    ego = app.s.scenario.agent(app.s.ego)
    x, y, h = app.scene.positions[app.s.ego]
    half = ego.length / 2
    ends = [(x + s * half * np.cos(h), y + s * half * np.sin(h)) for s in (-1, 1)]
    for end in ends:  # the whole box, both its ends
        assert wait_until(lambda end=end: in_canvas(page, client, end)), end
    assert labels_off_canvas(page, app) == []
    page.close()


TUTORIAL = SHARED / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"


@pytest.mark.shared_data(TUTORIAL, "CommonRoad")
def test_the_readout_fits_when_a_metric_value_wraps(browser, open_app):
    """ZAM_Tutorial's Q is written over two lines of the metrics table: the plots
    give up that height too, and the jerk legend stays on screen."""
    app = open_app(TUTORIAL, auto=None)
    page = open_page(browser, app)
    legend = page.locator(".tv-plot-legend", has_text="j_long").first
    assert wait_until(lambda: legend.is_visible())
    box = legend.bounding_box()
    assert box["y"] + box["height"] <= 900
    page.close()

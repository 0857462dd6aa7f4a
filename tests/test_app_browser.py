"""The debugger in a real headless Chromium (Debian's chromium, driven by Playwright)."""

import io
import re
import time

import numpy as np
import pytest
from chromium import needs_chromium
from PIL import Image
from trajeval_viz_app.fmt import interaction

from trajeval_viz.palette import OPTIMIZED

pytestmark = needs_chromium
SIZES = ((1400, 900), (1920, 1080))


def open_page(browser, app, size=(1400, 900)):
    page = browser.new_page(viewport={"width": size[0], "height": size[1]})
    page.goto(f"http://127.0.0.1:{app.server.get_port()}/", wait_until="domcontentloaded")
    # a page takes 5-15 s to build on a 2-core machine, the fifth of five open ones longer;
    # at a load of 10-15 (other sessions' work) over 90 s: a bound for a hang, not a timing
    page.locator("label", has_text="Time (s)").first.wait_for(timeout=240_000)
    assert wait_until(lambda: len(app.clients) > 0)
    return page


def shown(locator) -> str:
    """A locator's text as read: the page joins 't = 9.10 s' with non-breaking
    spaces (so a line never breaks inside it), here plain spaces again."""
    return locator.inner_text().replace("\xa0", " ")


def number_box(page, label: str):
    """The input of the control whose label contains ``label``: a text or number
    field, or a slider's number box (the first input on the label's row)."""
    row = page.locator("label", has_text=label).first.locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]"
    )
    return row.locator("input.mantine-Input-input").first


def type_into(page, label: str, text: str) -> None:
    """Type ``text`` into a control's box (as a user does: no Enter)."""
    box = number_box(page, label)
    box.click()
    box.fill(text)


def set_number(page, label: str, value: str) -> None:
    box = number_box(page, label)
    box.click()
    box.fill(value)
    box.press("Enter")


def readout_cell(page, row: str):
    """The value cell of a metrics row."""
    key = page.locator("td", has_text=re.compile(f"^{re.escape(row)}$")).first
    return key.locator("xpath=following-sibling::td[1]")


def readout(page, row: str) -> str:
    return readout_cell(page, row).inner_text()


def wait_until(fn, timeout=15.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if fn():
            return True
        time.sleep(0.1)
    return False


def wait_for_round(app, status, timeout: float = 180.0, **params) -> bool:
    """Until the live round is done (the status line ``status`` says "swept") for
    an optimization made with ``params`` (``ttc_th=2.0``; none: any round, e.g.
    the first)."""

    def done() -> bool:
        opt = app.s.optimization
        made = not params or (
            opt is not None and all(getattr(opt.problem.params, k) == v for k, v in params.items())
        )
        return made and "swept" in status.inner_text()

    return wait_until(done, timeout)


def after_first_round(browser, app) -> tuple:
    """A page on ``app`` at its Params tab once the first live round is done:
    (page, the live status line)."""
    page = open_page(browser, app)
    page.get_by_role("tab", name="Params").click()
    status = page.locator(".tv-live").first
    assert wait_for_round(app, status, 120)  # the first round
    return page, status


def canvas_pixels(page) -> tuple[np.ndarray, dict]:
    box = page.locator("canvas").first.bounding_box()
    img = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
    x0, y0 = int(box["x"]), int(box["y"])
    return img[y0 : y0 + int(box["height"]), x0 : x0 + int(box["width"])], box


def screen_point(client, box: dict, xy) -> tuple[float, float]:
    """Where the point ``xy`` (m: x, y on the ground, or x, y, z: a label floats
    above it) appears in the page (px), from the client's camera."""
    cam = client.camera
    eye, target = np.array(cam.position), np.array(cam.look_at)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, np.array(cam.up_direction))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    point = np.asarray(xy, float)
    rel = (point if point.size == 3 else np.append(point, 0.0)) - eye
    depth = rel @ forward
    tan = np.tan(cam.fov / 2)
    ndc_x = (rel @ right) / (depth * tan * cam.aspect)
    ndc_y = (rel @ up) / (depth * tan)
    return (
        box["x"] + (ndc_x + 1) / 2 * box["width"],
        box["y"] + (1 - ndc_y) / 2 * box["height"],
    )


@pytest.mark.parametrize("size", SIZES)
def test_a_typed_ttc_changes_max_int_on_screen_without_scrolling(browser, app, size):
    page = open_page(browser, app, size)
    before = readout(page, "max Int")
    assert before.startswith(interaction(app.s.evaluation.worst.max_int))
    page.get_by_role("tab", name="Params").click()
    set_number(page, "TTC threshold", "3")
    assert wait_until(lambda: readout(page, "max Int") != before)
    assert readout(page, "max Int").startswith(interaction(app.s.evaluation.worst.max_int))
    cell = readout_cell(page, "max Int").bounding_box()
    ttc = page.locator("label", has_text="TTC threshold").first.bounding_box()
    for b in (cell, ttc):  # the control and what it changed, both in view
        assert b["x"] >= 0 and b["y"] >= 0
        assert b["x"] + b["width"] <= size[0] and b["y"] + b["height"] <= size[1]
    for plot in page.locator(".uplot >> visible=true").all():  # and the Int(t), jerk plots
        b = plot.bounding_box()
        assert b["y"] + b["height"] <= size[1]
    assert page.evaluate("() => [window.scrollX, window.scrollY]") == [0, 0]
    page.close()


def test_the_camera_opens_on_the_ego_and_the_worst_opponent(browser, app):
    page = open_page(browser, app)
    client = app.clients[0]
    _, box = canvas_pixels(page)
    panels = page.locator(".uplot >> visible=true").first.bounding_box()  # in the right-hand panel

    def in_view(agent: str) -> bool:
        x, y, _ = app.scene.positions[agent]
        sx, sy = screen_point(client, box, (x, y))
        inside = (
            box["x"] < sx < box["x"] + box["width"] and box["y"] < sy < box["y"] + box["height"]
        )
        return inside and sx < panels["x"]  # not under the docked readout

    # the framing is applied once the client reports its canvas: poll, with a deadline
    for agent in (app.s.ego, app.s.evaluation.worst.other):
        assert wait_until(lambda agent=agent: in_view(agent), timeout=15), agent
    page.close()


def test_scrubbing_time_moves_the_ellipses(browser, app):
    page = open_page(browser, app)
    zones = app.scene.handles["zones/ego"]
    start = np.array(zones.points)
    set_number(page, "Time (s)", "1")
    assert wait_until(lambda: abs(app.s.time - 1.0) < 1e-6)
    assert np.abs(np.array(zones.points) - start).max() > 5
    assert wait_until(lambda: "t = 1.00 s" in shown(page.locator(".tv-state").first))
    page.close()


def test_focus_worst_moves_the_time_there(browser, app):
    page = open_page(browser, app)
    set_number(page, "Time (s)", "0")
    assert wait_until(lambda: app.s.time == 0.0)
    page.get_by_role("button", name="Focus worst").click()
    worst = app.s.evaluation.worst.t_max_int
    assert wait_until(lambda: abs(app.s.time - worst) < 1e-6)
    assert wait_until(lambda: f"t = {worst:.2f} s" in shown(page.locator(".tv-state").first))
    page.close()


def test_opponent_colour_is_kept_across_a_parameter_change(browser, app):
    page = open_page(browser, app)

    def swatch() -> str:
        legend = page.locator(".tv-plot-legend", has_text="opponent").first
        return legend.locator(".tv-line").first.get_attribute("style")

    before = swatch()
    assert "#ea8a00" in before
    page.get_by_role("tab", name="Params").click()
    old = readout(page, "max Int")
    set_number(page, "TTC threshold", "3")
    assert wait_until(lambda: readout(page, "max Int") != old)
    assert swatch() == before
    page.close()


def test_optimize_done_then_cancelled_and_the_optimized_path_in_colour(browser, app):
    page = open_page(browser, app)
    page.get_by_role("tab", name="Optimize").click()
    page.get_by_role("button", name="Optimize").click()
    page.locator(".tv-status", has_text="Done").first.wait_for(timeout=60_000)
    opt = app.s.optimization
    assert opt is not None and app.optimize.state == "done" and not app.optimize.progress.animated
    assert page.locator(".tv-state", has_text="optimized").first.is_visible()
    thumb = page.locator("label", has_text="Time (s)").first.get_attribute("for")
    slider = page.locator(f'[id="{thumb}"]').locator("[role=slider]").first
    end = opt.track.t[-1] - 0.005  # the slider's ends are rounded to 0.01 s
    assert wait_until(lambda: float(slider.get_attribute("aria-valuemax")) >= end)

    def purple() -> int:
        px, _ = canvas_pixels(page)
        return int((np.abs(px - np.array(OPTIMIZED)).sum(axis=-1) < 60).sum())

    assert wait_until(lambda: purple() > 150, timeout=20)  # saturated, not grey
    set_number(page, "Particles", "200")  # a run long enough to be cancelled (seconds)
    set_number(page, "Iterations", "2000")
    assert wait_until(lambda: app.optimize.iterations.value == 2000)
    assert wait_until(lambda: app.optimize.particles.value == 200)
    page.get_by_role("button", name="Optimize").click()
    page.locator(".tv-status", has_text="Running").first.wait_for(timeout=20_000)
    page.get_by_role("button", name="Cancel").click()
    page.locator(".tv-status", has_text="Cancelled").first.wait_for(timeout=60_000)
    assert app.optimize.state == "cancelled" and not app.optimize.progress.animated
    assert not page.locator(".tv-status", has_text="Done").count()
    page.close()


def test_screenshot_shows_the_3d_view(browser, app):
    page = open_page(browser, app)

    def drawn() -> int:
        area, _ = canvas_pixels(page)
        background = np.median(area.reshape(-1, 3), axis=0)
        return int((np.abs(area - background).sum(axis=-1) > 60).sum())

    assert wait_until(lambda: drawn() > 500, timeout=60)
    page.close()


def test_save_view_as_png_sends_the_render(browser, app, monkeypatch):
    page = open_page(browser, app)
    sent = {}
    client = app.clients[0]
    monkeypatch.setattr(client, "send_file_download", lambda name, data: sent.update({name: data}))
    page.get_by_role("tab", name="Files").click()
    page.get_by_role("button", name="Save view as PNG").click()
    assert wait_until(lambda: sent, timeout=30)
    ((name, data),) = sent.items()
    img = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    assert img.shape == (1080, 1620, 3) and img.std() > 5  # a picture, not a blank
    assert name.startswith("intersection_yield-original-t") and name.endswith(".png")
    page.close()


def test_five_clients_at_once(browser, app):
    pages = [open_page(browser, app) for _ in range(5)]
    assert wait_until(lambda: len(app.server.get_clients()) >= 5)
    old = readout(pages[0], "max Int")
    pages[0].get_by_role("tab", name="Params").click()
    set_number(pages[0], "TTC threshold", "2")
    assert wait_until(lambda: readout(pages[0], "max Int") != old)
    expected = interaction(app.s.evaluation.worst.max_int)
    for p in pages:
        assert wait_until(lambda p=p: readout(p, "max Int").startswith(expected))
    for p in pages:
        p.close()


@pytest.mark.parametrize("size", SIZES)
def test_typed_weights_move_the_optimized_decision_and_the_strip_shows_the_flip(
    browser, size, open_app
):
    """Auto re-optimization on: typing w1 = 100 then TTC = 1 s makes the ego go
    first (the readout's decision line), the strip sweeps TTC and marks where
    the decision flips; the strip, the w1 box and the decision are in view."""
    app = open_app(auto=None)
    page = open_page(browser, app, size)
    state = page.locator(".tv-state").first
    assert wait_until(lambda: "Yields to opponent" in state.inner_text(), 60)
    page.get_by_role("tab", name="Params").click()
    set_number(page, "w1 (time)", "100")
    set_number(page, "TTC threshold", "1")
    assert wait_until(lambda: "Goes before opponent" in state.inner_text(), 60)
    assert "w1 100" in state.inner_text() and "TTC threshold 1" in state.inner_text()
    assert "re-scored" not in state.inner_text()  # optimized for these parameters
    assert app.live.wait(120)
    legend = page.locator(".tv-plot-legend", has_text="Decision vs TTC threshold (s)").first
    assert wait_until(lambda: legend.is_visible(), 30)
    flips = page.locator(".tv-plot-legend", has_text="Flips between ttc_th").first
    assert wait_until(lambda: flips.is_visible(), 30)
    assert "goes first → yields" in flips.inner_text()
    strip = page.locator(".uplot >> visible=true").first.bounding_box()
    w1 = page.locator("label", has_text="w1 (time)").first.bounding_box()
    for b in (strip, w1, state.bounding_box()):
        assert b["x"] >= 0 and b["y"] >= 0
        assert b["x"] + b["width"] <= size[0] and b["y"] + b["height"] <= size[1]
    assert page.evaluate("() => [window.scrollX, window.scrollY]") == [0, 0]
    page.close()

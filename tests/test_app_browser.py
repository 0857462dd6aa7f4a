"""The debugger in a real headless Chromium (Debian's chromium, driven by Playwright)."""

import io
import re
import shutil
import time

import numpy as np
import pytest
import trajeval_viz.data
from PIL import Image
from trajeval_viz_app import DebuggerApp, Session

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(
    shutil.which("chromium") is None, reason="needs Debian's chromium (apt-get install chromium)"
)
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
]


@pytest.fixture(scope="module")
def app():
    a = DebuggerApp(Session.open(trajeval_viz.data.DEFAULT_SCENARIO), host="127.0.0.1", port=0)
    yield a
    a.close()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def open_page(browser, app):
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    page.goto(f"http://127.0.0.1:{app.server.get_port()}/", wait_until="domcontentloaded")
    page.locator("label", has_text="Time (s)").first.wait_for(timeout=30_000)
    return page


def number_box(page, label: str):
    """The number input of the control whose label contains ``label``."""
    uuid = page.locator("label", has_text=label).first.get_attribute("for")
    root = page.locator(f'[id="{uuid}"]')
    if root.evaluate("e => e.tagName") == "INPUT":
        return root
    return root.locator("xpath=..").locator("input.mantine-NumberInput-input").first


def set_number(page, label: str, value: str) -> None:
    box = number_box(page, label)
    box.click()
    box.fill(value)
    box.press("Enter")


def readout(page, row: str) -> str:
    cell = page.locator("tr", has=page.locator("td", has_text=re.compile(f"^{row}$"))).first
    return cell.locator("td").nth(1).inner_text()


def wait_until(fn, timeout=15.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if fn():
            return True
        time.sleep(0.1)
    return False


def test_page_loads_and_ttc_changes_max_int(browser, app):
    page = open_page(browser, app)
    before = readout(page, "max Int")
    assert before.startswith(f"{app.s.evaluation.worst.max_int:.3f}")
    page.get_by_role("tab", name="Parameters").click()
    page.locator("label", has_text="TTC threshold").first.wait_for(timeout=10_000)
    set_number(page, "TTC threshold", "3")
    assert wait_until(lambda: app.s.params.ttc_th == 3.0)
    assert wait_until(lambda: readout(page, "max Int") != before)
    assert readout(page, "max Int").startswith(f"{app.s.evaluation.worst.max_int:.3f}")
    page.close()


def test_scrubbing_time_moves_the_ellipses(browser, app):
    page = open_page(browser, app)
    zones = app.scene.handles["zones/ego"]
    start = np.array(zones.points)
    set_number(page, "Time (s)", "6")
    assert wait_until(lambda: abs(app.s.time - 6.0) < 1e-6)
    assert np.abs(np.array(zones.points) - start).max() > 5
    assert wait_until(lambda: readout(page, "t") == "6.00 s")
    page.close()


def test_a_small_optimization_shows_progress_and_result(browser, app):
    page = open_page(browser, app)
    page.get_by_role("tab", name="Optimize").click()
    page.locator("label", has_text="Particles").first.wait_for(timeout=10_000)
    set_number(page, "Particles", "10")
    set_number(page, "Iterations", "8")
    assert wait_until(lambda: app.particles.value == 10 and app.iterations.value == 8)
    page.get_by_role("button", name="Optimize").click()
    page.get_by_text("Convergence").first.wait_for(timeout=20_000)
    page.get_by_text(re.compile(r"Done|Cancelled")).first.wait_for(timeout=60_000)
    assert app.s.optimization is not None
    assert page.get_by_text("Optimization finished").first.is_visible()
    page.close()


def test_screenshot_shows_the_3d_view(browser, app):
    page = open_page(browser, app)
    canvas = page.locator("canvas").first
    box = canvas.bounding_box()

    def drawn() -> int:
        img = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
        x0, y0 = int(box["x"]), int(box["y"])
        area = img[y0 + 50 : y0 + int(box["height"]) - 50, x0 + 50 : x0 + int(box["width"]) // 2]
        background = np.median(area.reshape(-1, 3), axis=0)
        return int((np.abs(area - background).sum(axis=-1) > 60).sum())

    assert wait_until(lambda: drawn() > 500, timeout=20)
    page.close()


def test_five_clients_at_once(browser, app):
    pages = [open_page(browser, app) for _ in range(5)]
    assert wait_until(lambda: len(app.server.get_clients()) >= 5)
    pages[0].get_by_role("tab", name="Parameters").click()
    set_number(pages[0], "TTC threshold", "2")
    assert wait_until(lambda: app.s.params.ttc_th == 2.0)
    expected = f"{app.s.evaluation.worst.max_int:.3f}"
    for p in pages:
        assert wait_until(lambda p=p: readout(p, "max Int").startswith(expected))
    for p in pages:
        p.close()

"""Debugger latency as a person sees it, in headless Chromium: from a parameter
change to the updated "max Int" readout in the page. Two paths: the value set
on the server (push only) and typed into the page's number box (round trip).
Then, with auto re-optimization on: from a w1 typed into the page to the
readout showing a track optimized for it (the warm run's first best), and to
the settled one. Medians of 10 changes. Needs Debian's chromium.

    CI=1 python benchmarks/app_browser.py
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import trajeval_viz.data
from playwright.sync_api import sync_playwright
from trajeval_viz_app import DebuggerApp, Session

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from chromium import ARGS, CHROMIUM  # noqa: E402
from test_app_browser import number_box, readout  # noqa: E402

VIEW = (1400, 900)  # px; software WebGL cost grows with it
CHANGED = """before => {
    const cells = [...document.querySelectorAll('td')];
    const i = cells.findIndex(c => c.innerText === 'max Int');
    return i >= 0 && cells[i + 1].innerText !== before;
}"""  # the metrics table: each label cell is followed by its value cell


def wait_change(page, before: str) -> float:
    """Seconds until the readout differs, polled inside the page every frame."""
    start = time.perf_counter()
    page.wait_for_function(CHANGED, arg=before, polling="raf", timeout=10_000)
    return time.perf_counter() - start


OPTIMIZED_FOR = """w1 => {
    const state = document.querySelector('.tv-state');
    const text = state ? state.innerText : '';
    return text.includes('auto · ') && text.includes('w1 ' + w1) && !text.includes('re-scored');
}"""  # the state line: a track optimized for this w1 (not the old one re-scored)


def open_params(browser, app):
    page = browser.new_page(viewport={"width": VIEW[0], "height": VIEW[1]})
    page.goto(f"http://127.0.0.1:{app.server.get_port()}/", wait_until="domcontentloaded")
    page.locator("label", has_text="Time (s)").first.wait_for(timeout=30_000)
    page.get_by_role("tab", name="Params").click()
    page.locator("label", has_text="TTC threshold").first.wait_for(timeout=10_000)
    return page


def live(browser) -> None:
    app = DebuggerApp(Session.open(trajeval_viz.data.DEFAULT_SCENARIO), host="127.0.0.1", port=0)
    try:
        page = open_params(browser, app)
        assert app.live.wait(120)
        shown, settled = [], []
        for i in range(10):
            w1 = ("5", "0.5", "50", "2", "20")[i % 5]
            box = number_box(page, "w1 (time)")
            box.fill(w1)
            start = time.perf_counter()
            box.press("Enter")
            page.wait_for_function(OPTIMIZED_FOR, arg=w1, polling="raf", timeout=30_000)
            shown.append(time.perf_counter() - start)
            while "cold" not in app.live.timings:
                time.sleep(0.005)
            settled.append(time.perf_counter() - start)
            app.live.wait(120)
        print(
            f"typed w1 -> optimized track in the page: {1e3 * statistics.median(shown):6.0f} ms"
            "   (target <= 150 ms server-side)"
        )
        print(
            f"typed w1 -> settled (warm, then cold):   {1e3 * statistics.median(settled):6.0f} ms"
        )
    finally:
        app.close()


def main() -> None:
    app = DebuggerApp(
        Session.open(trajeval_viz.data.DEFAULT_SCENARIO),
        host="127.0.0.1",
        port=0,
        auto_reoptimize=False,
    )
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = open_params(browser, app)
            time.sleep(2)
            push, typed = [], []
            for i in range(10):
                before = readout(page, "max Int")
                start = time.perf_counter()
                app.params.ttc.value = 1.0 + 0.15 * i
                push.append(time.perf_counter() - start + wait_change(page, before))
                before = readout(page, "max Int")
                box = number_box(page, "TTC threshold")
                box.fill(f"{2.6 + 0.15 * i:.2f}")
                start = time.perf_counter()
                box.press("Enter")
                typed.append(time.perf_counter() - start + wait_change(page, before))
            live(browser)
            browser.close()
        print(f"server-side change -> page readout: {1e3 * statistics.median(push):6.0f} ms")
        print(
            f"typed in the page -> page readout:  {1e3 * statistics.median(typed):6.0f} ms"
            "   (target ~150 ms)"
        )
    finally:
        app.close()


if __name__ == "__main__":
    main()

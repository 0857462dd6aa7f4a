"""Regenerate the docs' pictures: the debugger in headless Chromium (notification
toasts closed) on the bundled scenario and on a closed-loop replay, and rerun's
viewer on an optimization recording.

    CI=1 python docs/images/capture.py

Needs Debian's chromium; the rerun picture also needs mesa-vulkan-drivers (the
headless viewer renders with Vulkan in software).
"""

from __future__ import annotations

import socket
import sys
import tempfile
import time
from pathlib import Path

import trajeval_viz.data
from playwright.sync_api import sync_playwright
from trajeval_viz_app import DebuggerApp, Session

import trajeval_viz as tv
from trajeval_viz.recording import record

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "tests"))
from chromium import ARGS, CHROMIUM  # noqa: E402


def close_toasts(page) -> None:
    for button in page.locator(".mantine-Notification-closeButton").all():
        button.click(timeout=2_000)


def debugger_picture(path: Path, out: Path, show, size=(1400, 900)) -> None:
    """The debugger on ``path`` once its first live round is done and ``show(app,
    page)`` has put it in the state to picture, toasts closed."""
    app = DebuggerApp(Session.open(path), host="127.0.0.1", port=0)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            page.goto(app.url, wait_until="domcontentloaded")
            page.locator("label", has_text="Time (s)").first.wait_for(timeout=30_000)
            app.live.wait(120)
            show(app, page)
            time.sleep(3)
            close_toasts(page)
            time.sleep(1)
            page.screenshot(path=str(out))
            browser.close()
    finally:
        app.close()


def app_picture(out: Path) -> None:
    """The bundled scenario: the optimized track at its worst moment, the Params
    tab with the decision strip."""
    params = lambda app, page: page.get_by_role("tab", name="Params").click()  # noqa: E731
    debugger_picture(trajeval_viz.data.DEFAULT_SCENARIO, out, params)


def closed_loop_picture(out: Path) -> None:
    """The Closed loop tab on intersection_braking once a replay (cv, 0.5 s ticks)
    is done: the time at its change of mind, the tick's plan and prediction."""

    def replay(app, page) -> None:
        page.get_by_role("tab", name="Closed loop").click()
        app.closed_loop.on_run(None)
        app.closed_loop.worker.wait(240)

    debugger_picture(trajeval_viz.data.DATA_DIR / "intersection_braking.json", out, replay)


def rerun_picture(out: Path) -> None:
    """rerun's viewer on an optimization recording, on the pso_iteration timeline at
    the last iteration (its optimizer view populated), once the start-up toasts are gone."""
    from rerun.experimental import ViewerClient

    with tempfile.TemporaryDirectory() as tmp:
        sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
        rrd = Path(tmp) / "opt.rrd"
        opt = tv.optimize(sc)
        record(opt.after, rrd, optimization=opt)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        viewer = ViewerClient.spawn(headless=True, port=port, hide_welcome_screen=True)
        try:
            viewer.open(str(rrd))
            time.sleep(3)
            viewer.set_time("pso_iteration", sequence=len(opt.history) - 1, play_state="paused")
            time.sleep(10)  # the viewer's start-up notifications fade
            viewer.save_screenshot(str(out))
        finally:
            viewer.quit()


if __name__ == "__main__":
    app_picture(HERE / "app-intersection-yield.png")
    closed_loop_picture(HERE / "app-closed-loop.png")
    if "--no-rerun" not in sys.argv:
        rerun_picture(HERE / "rerun-intersection-yield.png")

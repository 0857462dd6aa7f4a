"""Regenerate the README's pictures: the debugger in headless Chromium (notification
toasts closed) and rerun's viewer on an optimization recording.

    CI=1 python docs/images/capture.py

Needs Debian's chromium; the rerun picture also needs mesa-vulkan-drivers.
"""

from __future__ import annotations

import shutil
import subprocess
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
from test_app_browser import ARGS, CHROMIUM  # noqa: E402


def close_toasts(page) -> None:
    for button in page.locator(".mantine-Notification-closeButton").all():
        button.click(timeout=2_000)


def app_picture(out: Path, size=(1400, 900)) -> None:
    """The debugger at the worst moment of the bundled scenario, after an optimization."""
    app = DebuggerApp(Session.open(trajeval_viz.data.DEFAULT_SCENARIO), host="127.0.0.1", port=0)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            page.goto(app.url, wait_until="domcontentloaded")
            page.locator("label", has_text="Time (s)").first.wait_for(timeout=30_000)
            time.sleep(3)
            close_toasts(page)
            time.sleep(1)
            page.screenshot(path=str(out))
            browser.close()
    finally:
        app.close()


def rerun_picture(out: Path) -> None:
    """rerun's viewer on an optimization recording, at the last swarm iteration."""
    rerun = shutil.which("rerun")
    with tempfile.TemporaryDirectory() as tmp:
        sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
        rrd = Path(tmp) / "opt.rrd"
        opt = tv.optimize(sc)
        record(opt.after, rrd, optimization=opt)
        subprocess.run(
            [rerun, "--headless", "--port", "auto", "--window-size", "1400x800",
             "--screenshot-to", str(out), str(rrd)],
            check=True, timeout=120,
        )  # fmt: skip


if __name__ == "__main__":
    app_picture(HERE / "app-intersection-yield.png")
    if "--no-rerun" not in sys.argv:
        rerun_picture(HERE / "rerun-intersection-yield.png")

"""In a real headless Chromium: the HTML replay opened from file:// with no server
running (it loads nothing from anywhere else, draws the scene, and its time
control moves it), and the Files tab's video and replay buttons."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image
from test_app_browser import open_page, pytestmark, wait_until  # noqa: F401 - the skip
from trajeval_viz.data import DATA_DIR

import trajeval_viz as tv
from trajeval_viz.export import track_clip, write
from trajeval_viz.palette import EGO


def red(img: np.ndarray) -> np.ndarray:
    """Pixels of the overlap red (zone outlines, the intersection polygon)."""
    r, g, b = (img[..., i] for i in range(3))
    return (r - g > 60) & (r - b > 50) & (abs(g - b) < 45)


def blue(img: np.ndarray) -> int:
    """Pixels near the ego's blue."""
    return int((np.abs(img - np.array(EGO)).sum(axis=-1) < 60).sum())


@pytest.fixture(scope="module")
def replay_file(tmp_path_factory):
    clip = track_clip(tv.load_scenario(DATA_DIR / "intersection_yield.json"), "original")
    out = tmp_path_factory.mktemp("replay") / "replay.html"
    write(clip, out, fps=10)
    return out


def test_replay_opens_from_file_without_a_server(browser, replay_file):
    text = replay_file.read_text()
    assert text.startswith("<!doctype html>") and "__VISER_EMBED_DATA__" in text
    assert replay_file.stat().st_size < 5e6
    page = browser.new_page(viewport={"width": 960, "height": 600})  # software WebGL: small
    page.set_default_timeout(90_000)
    urls: list[str] = []
    page.on("request", lambda r: urls.append(r.url))
    page.goto(replay_file.as_uri())
    slider = page.locator("[role=slider]").first
    slider.wait_for(state="attached", timeout=30_000)
    assert float(slider.get_attribute("aria-valuemax")) == pytest.approx(13.3, abs=0.05)
    assert all(u.startswith(("file:", "data:", "blob:")) for u in urls), urls
    page.locator("button.mantine-ActionIcon-root").first.click()  # pause the playback
    time_box = page.locator("input[type=text]").first
    shots = {}
    for t in ("0", "6.6"):  # apart, then the worst overlap
        time_box.fill(t)
        time_box.press("Enter")
        page.wait_for_timeout(1500)
        shot = Image.open(io.BytesIO(page.screenshot())).convert("RGB")
        shots[t] = np.asarray(shot).astype(int)
    assert float(slider.get_attribute("aria-valuenow")) == pytest.approx(6.6, abs=0.01)
    assert blue(shots["0"]) > 100 and blue(shots["6.6"]) > 100  # the ego's track and box
    assert red(shots["6.6"]).sum() > 150 and red(shots["0"]).sum() < 30
    page.close()


def test_files_tab_saves_the_video_and_the_replay(browser, app, monkeypatch):
    page = open_page(browser, app)
    sent: dict[str, bytes] = {}
    client = app.clients[0]
    monkeypatch.setattr(client, "send_file_download", lambda name, data: sent.update({name: data}))
    page.get_by_role("tab", name="Files").click()
    page.get_by_role("button", name="Save video (MP4)").click()
    page.get_by_role("button", name="Cancel export").wait_for(timeout=10_000)  # while it runs
    assert page.locator(".mantine-Progress-root").first.is_visible()
    assert wait_until(lambda: sent, timeout=120)
    ((name, data),) = sent.items()
    assert name == "intersection_yield-original.mp4"
    path = app.tmp.name + "/check.mp4"
    with open(path, "wb") as f:
        f.write(data)
    from test_export import decode

    frames, info = decode(path)
    assert len(frames) == 133 and info["codec"] == "h264"
    page.get_by_text("Saved intersection_yield-original.mp4").wait_for(timeout=10_000)
    sent.clear()
    page.get_by_role("button", name="Save video (MP4)").click()
    page.get_by_role("button", name="Cancel export").click()
    page.get_by_text("Export cancelled; nothing saved.").wait_for(timeout=30_000)
    assert not sent
    page.get_by_role("button", name="Save HTML replay").click()
    assert wait_until(lambda: sent, timeout=120)
    ((name, data),) = sent.items()
    assert name == "intersection_yield-original.html" and b"__VISER_EMBED_DATA__" in data
    page.close()

"""The Files tab (left): save the run as a rerun recording, save or load a
session, save the current 3D view as a PNG, and export the shown track as an
MP4 video or an HTML replay (in the background, with progress and a cancel)."""

from __future__ import annotations

import io
import re
import threading
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np

import trajeval_viz as tv
from trajeval_viz import export
from trajeval_viz.recording import record

from ..scene import track_color
from ..session import OPTIMIZED, ORIGINAL
from ..uploads import UPLOAD_LIMIT
from . import Panel

PICTURE = (1080, 1620)  # px (height, width) of a saved view


def file_part(text: str) -> str:
    """``text`` fit for a file name: runs of other characters than letters,
    digits, '_', '.', '-' become '_' ('closed loop (cv, 0.5 s ticks)' ->
    'closed_loop_cv_0.5_s_ticks')."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


class FilesPanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        self.save_png = gui.add_button("Save view as PNG", icon="photo")
        self.save_rrd = gui.add_button("Save .rrd recording", icon="download")
        self.save_session = gui.add_button("Save session", icon="download")
        self.load_session = gui.add_upload_button(
            "Load session", icon="upload", mime_type="application/json"
        )
        self.save_video = gui.add_button("Save video (MP4)", icon="movie")
        self.save_html = gui.add_button("Save HTML replay", icon="world-download")
        self.export_status = gui.add_html("")
        self.export_progress = gui.add_progress_bar(0.0, visible=False, animated=False)
        self.cancel_export = gui.add_button("Cancel export", icon="player-stop", visible=False)
        self._cancel = threading.Event()
        self._thread: threading.Thread | None = None
        g = app.guarded
        self.save_video.on_click(g(lambda e: self.on_export(e, ".mp4")))
        self.save_html.on_click(g(lambda e: self.on_export(e, ".html")))
        self.cancel_export.on_click(g(lambda e: self._cancel.set()))
        self.save_png.on_click(g(self.on_save_png))
        self.save_rrd.on_click(g(self.on_save_rrd))
        self.save_session.on_click(g(self.on_save_session))
        self.load_session.on_upload(g(self._on_load_session))

    def _name(self) -> str:
        return f"{self.s.scenario.name}-{file_part(self.s.shown)}-t{self.s.time:.2f}"

    def on_save_png(self, event) -> None:
        """The 3D view as this client sees it (same camera), rendered at PICTURE size."""
        img = event.client.get_render(*PICTURE, transport_format="png")
        buf = io.BytesIO()
        iio.imwrite(buf, img, extension=".png")
        event.client.send_file_download(f"{self._name()}.png", buf.getvalue())

    def on_save_rrd(self, event) -> None:
        out = Path(self.app.tmp.name) / f"run-{time.time_ns()}.rrd"
        record(self.s.evaluation, out, optimization=self.s.optimization)
        event.client.send_file_download(f"{self.s.scenario.name}.rrd", out.read_bytes())
        out.unlink(missing_ok=True)

    def on_save_session(self, event) -> None:
        event.client.send_file_download(
            f"{self.s.scenario.name}.session.json", self.s.to_json().encode()
        )

    def _on_load_session(self, event) -> None:
        f = event.target.value
        if len(f.content) > UPLOAD_LIMIT:
            raise tv.ScenarioError(f.name, "", f"file is larger than {UPLOAD_LIMIT >> 20} MB")
        self.s.load_json(f.content.decode("utf-8", errors="replace"), f.name)
        self.app.reload()

    # --- video and HTML replay ---------------------------------------------

    def clip(self, camera=None) -> export.Clip:
        """The shown track under the current parameters; framed like ``camera`` (a
        client's, looking down) if given, else around the ego and worst opponent."""
        s = self.s
        ev = s.evaluation
        title, subtitle = export.describe(ev, f"{s.shown} track", s.scenario.params, s.arrives())
        ghost, ghost_color = None, track_color(ORIGINAL)
        if s.optimization is not None:  # the other of original and optimized, lighter
            other = ORIGINAL if s.shown != ORIGINAL else OPTIMIZED
            sc = s.scenario if other == ORIGINAL else s.optimization.scenario
            ghost, ghost_color = sc.agent(s.ego), track_color(other)
        box = None
        if camera is not None:
            x, y, height = (float(v) for v in camera.position)
            half_h = abs(height) * float(np.tan(float(camera.fov) / 2))
            half = np.array([half_h * (float(camera.aspect) or 16 / 9), half_h])
            box = (np.array([x, y]) - half, np.array([x, y]) + half)
        return export.Clip(ev, title, subtitle, track_color(s.shown), ghost, ghost_color, box)

    def on_export(self, event, suffix: str) -> None:
        """Write the clip of the whole shown track in the background, then send it."""
        if self._thread is not None and self._thread.is_alive():
            self.app.notify("Export", "an export is running: cancel it first", "yellow",
                            event.client)  # fmt: skip
            return
        client = event.client
        clip = self.clip(client.camera if client is not None else None)
        name = f"{self.s.scenario.name}-{file_part(self.s.shown)}{suffix}"
        out = Path(self.app.tmp.name) / f"export-{time.time_ns()}{suffix}"
        self._cancel.clear()
        self._busy(True, f"Writing {name}…")
        self._thread = threading.Thread(
            target=self._export, args=(clip, out, name, client), daemon=True
        )
        self._thread.start()

    def _export(self, clip: export.Clip, out: Path, name: str, client) -> None:
        last = [0.0]

        def progress(done: int, total: int) -> None:
            now = time.perf_counter()
            if now - last[0] > 0.2 or done == total:
                last[0] = now
                self.export_progress.value = 100.0 * done / max(total, 1)

        try:
            export.write(clip, out, progress=progress, cancelled=self._cancel.is_set)
            data = out.read_bytes()
            size = f"{len(data) / 1e6:.1f} MB"
            if client is not None:
                client.send_file_download(name, data)
            self._busy(False, f"Saved {name} ({size}).")
        except export.Cancelled:
            self._busy(False, "Export cancelled; nothing saved.")
        except Exception as err:  # noqa: BLE001 - reported, the app goes on
            self._busy(False, "")
            self.app.notify("Export failed", f"{type(err).__name__}: {err}", "red", client)
        finally:
            out.unlink(missing_ok=True)

    def _busy(self, on: bool, text: str) -> None:
        self.export_status.content = f'<span class="tv-muted">{text}</span>' if text else ""
        self.export_progress.value = 0.0
        self.export_progress.visible = on
        self.cancel_export.visible = on
        self.save_video.disabled = on
        self.save_html.disabled = on

    def stop(self) -> None:
        self._cancel.set()
        if self._thread is not None:
            self._thread.join(timeout=30)

"""The Files tab (left): save the run as a rerun recording, save or load a
session, and save the current 3D view as a PNG."""

from __future__ import annotations

import io
import time
from pathlib import Path

import imageio.v3 as iio

import trajeval_viz as tv
from trajeval_viz.recording import record

from . import Panel
from .scenario import UPLOAD_LIMIT

PICTURE = (1080, 1620)  # px (height, width) of a saved view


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
        g = app.guarded
        self.save_png.on_click(g(self.on_save_png))
        self.save_rrd.on_click(g(self.on_save_rrd))
        self.save_session.on_click(g(self.on_save_session))
        self.load_session.on_upload(g(self._on_load_session))

    def _name(self) -> str:
        return f"{self.s.scenario.name}-{self.s.shown}-t{self.s.time:.2f}"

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

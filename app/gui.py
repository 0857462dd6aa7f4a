"""The debugger's shell: the viser server, the layout of its panels, and the two
refresh paths (everything after a recompute; only what depends on time).

Layout: the controls dock on the left (tabs Scenario, Parameters, Optimize,
Files); what they change docks on the right (tabs Readout and Compare: the
shown track, time, metrics, explanation and plots); the scene fills the middle,
and the camera frames it inside the canvas left between the two.
Each panel lives in its own module under ``panels/`` with its own handlers.
"""

from __future__ import annotations

import contextlib
import functools
import sys
import tempfile
import threading
import time
import traceback

import numpy as np
import viser

import trajeval_viz as tv

from . import camera
from .events import Bus, Shared
from .panels.closed_loop import ClosedLoopPanel
from .panels.compare import ComparePanel
from .panels.files import FilesPanel
from .panels.live import LivePanel
from .panels.optimize import OptimizePanel
from .panels.parameters import ParametersPanel
from .panels.readout import ReadoutPanel
from .panels.scenario import ScenarioPanel, scene_legend
from .panels.style import CSS
from .scene import SceneView
from .session import Session

CONTROLS_WIDTH = 360  # px, left
READOUT_WIDTH = 480  # px, right
UI_YIELD_LIMIT = 0.1  # s that background work waits at most for a running handler


class DebuggerApp:
    """A running debugger: viser server, scene and panels around one :class:`Session`."""

    def __init__(
        self,
        session: Session,
        host: str = "127.0.0.1",
        port: int = 8080,
        auto_reoptimize: bool | None = None,
    ):
        """``auto_reoptimize``: the Params tab's switch for every scenario opened (None:
        on when the scenario has a reference path, see :meth:`auto_for`)."""
        self.s = session
        self._auto = auto_reoptimize
        self.server = viser.ViserServer(host=host, port=port, label="trajeval-viz", verbose=False)
        self.server.gui.configure_theme(
            control_width="large", dark_mode=False, show_logo=False, show_share_button=False
        )
        self.tmp = tempfile.TemporaryDirectory(prefix="trajeval-viz-")
        self.closed = threading.Event()
        self.last_update_s = 0.0  # server-side time of the last recompute + push
        # set while this thread syncs controls from the session (per thread: a
        # background redraw must not swallow a user's change arriving meanwhile)
        self._syncing = threading.local()
        self.handling = 0  # control handlers running now
        self.shared = Shared()  # what the panels share (they never call each other)
        self.events = Bus()  # the events they publish and handle
        self.scene = SceneView(self.server)
        self.scene.on_select = lambda _agent: self.refresh_time()
        gui = self.server.gui
        main = gui.main_panel
        main.dock_left()
        main.set_width(CONTROLS_WIDTH)
        right = gui.add_panel()
        right.dock_right()
        right.set_width(READOUT_WIDTH)
        with right.add_tab("Readout", icon="chart-dots"):
            self.readout = ReadoutPanel(self)
        with right.add_tab("Compare", icon="chart-line"):
            self.compare = ComparePanel(self)
        gui.add_html(
            CSS + '<div class="tv-title"><b>trajeval-viz</b>: why is this trajectory safe, '
            "comfortable, efficient?</div>" + scene_legend()
        )
        tabs = gui.add_tab_group()
        with tabs.add_tab("Scenario", icon="map"):
            self.scenario = ScenarioPanel(self)
        with tabs.add_tab("Params", icon="adjustments"):
            with gui.add_folder("Live re-optimization"):
                self.live = LivePanel(self)
            self.params = ParametersPanel(self)
        with tabs.add_tab("Optimize", icon="route"):
            self.optimize = OptimizePanel(self)
        with tabs.add_tab("Closed loop", icon="repeat"):
            self.closed_loop = ClosedLoopPanel(self)
        with tabs.add_tab("Files", icon="file"):
            self.files = FilesPanel(self)
        self.panels = (
            self.readout,
            self.compare,
            self.scenario,
            self.params,
            self.live,
            self.optimize,
            self.closed_loop,
            self.files,
        )
        self.reload(frame=False)
        self.server.on_client_connect(self._on_connect)
        for panel in self.panels:
            panel.start()

    def auto_for(self, scenario: tv.Scenario) -> bool:
        """Whether auto re-optimization starts on for a scenario just opened (from the
        command line, the list, an upload or a session: one rule): on when it has a
        reference path of its own (a planning scenario), off for a recorded drive
        (its recorded track is shown until Optimize or the switch)."""
        return scenario.path is not None if self._auto is None else self._auto

    def close(self) -> None:
        """Stop playback, any optimization, and the server."""
        self.closed.set()
        for panel in self.panels:
            panel.stop()
        self.server.stop()
        self.tmp.cleanup()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}/"

    @property
    def clients(self) -> list[viser.ClientHandle]:
        return list(self.server.get_clients().values())

    # --- errors --------------------------------------------------------------

    def notify(self, title: str, body: str, color: str = "blue", client=None) -> None:
        for c in [client] if client is not None else self.clients:
            c.add_notification(title, body, auto_close_seconds=8.0, color=color)

    def guarded(self, fn):
        """Run a callback; any exception becomes an error notification, never a crash.
        Nothing runs while the controls are being synced from the session."""

        @functools.wraps(fn)
        def run(event=None):
            if getattr(self._syncing, "on", False):
                return
            self.handling += 1  # background work pauses meanwhile (see yield_to_ui)
            try:
                fn(event)
            except tv.ScenarioError as err:
                self.notify("Invalid input", str(err), "red", getattr(event, "client", None))
            except Exception as err:  # noqa: BLE001 - the server must survive any bug
                traceback.print_exc(file=sys.stderr)
                self.notify(
                    "Error", f"{type(err).__name__}: {err}", "red", getattr(event, "client", None)
                )
            finally:
                self.handling -= 1

        return run

    def yield_to_ui(self, limit: float = UI_YIELD_LIMIT) -> None:
        """Called by background work between its steps: wait (at most ``limit``
        s) while a control's handler runs, so that the handler does not share
        the interpreter lock with the work (a time move would take twice as long)."""
        end = time.perf_counter() + limit
        while self.handling > 0 and time.perf_counter() < end:
            time.sleep(0.0005)

    # --- refresh -------------------------------------------------------------

    def reload(self, frame: bool = True) -> None:
        """After a new scenario, ego or session: rebuild the scene, sync every control."""
        self.scene.build(self.s)
        self.sync()
        self.refresh()
        if frame:
            for c in self.clients:
                self.frame_action(c)

    @contextlib.contextmanager
    def muted(self):
        """Set controls from the session without their callbacks running (nestable;
        on this thread only)."""
        before = getattr(self._syncing, "on", False)
        self._syncing.on = True
        try:
            yield
        finally:
            self._syncing.on = before

    def sync(self) -> None:
        """Set every control from the session without firing callbacks."""
        with self.muted():
            for panel in self.panels:
                panel.sync()

    def refresh(self) -> None:
        """Push the session's evaluation to every panel and the scene."""
        start = time.perf_counter()
        self.scene.update(self.s)
        for panel in self.panels:
            panel.refresh()
        self.last_update_s = time.perf_counter() - start

    def recompute(self) -> None:
        """Re-evaluate after a change of parameters, opponents or shown track."""
        start = time.perf_counter()
        self.s.recompute()
        self.redraw()
        self.last_update_s = time.perf_counter() - start

    def redraw(self) -> None:
        """Show a session just re-evaluated (e.g. by ``set_optimization``)."""
        with self.muted():
            self.readout.sync()  # the slider spans the (possibly other) shown track
        self.refresh()

    def refresh_time(self) -> None:
        """Only what depends on the current time."""
        self.scene.update(self.s)
        self.readout.refresh_time()
        self.compare.move_cursor()
        self.closed_loop.refresh_time()
        x, y, _ = self.scene.positions.get(self.s.ego, (None, None, None))
        for c in self.clients:  # followed, or brought back once it leaves the canvas
            if not self.shared.following:
                camera.keep(c, self.s)
            elif x is not None:
                camera.follow(c, x, y)

    def _on_connect(self, client: viser.ClientHandle) -> None:
        """Fit the plots to the window's height (the docked panels span it; the GUI
        is shared, so the last client to connect sets it) and frame the action."""
        self.readout.fit_height(int(client.camera.image_height or 0))
        self.live.fit_height(int(client.camera.image_height or 0))
        self.closed_loop.fit_height(int(client.camera.image_height or 0))
        self.frame_action(client)
        # the labels are placed for the first client's zoom: again when it zooms
        client.camera.on_update(lambda cam: self._camera_moved(cam.client))

    def _camera_moved(self, client: viser.ClientHandle) -> None:
        camera.refit(client)  # the canvas took its shape between the panels after a frame
        clients = self.clients
        if clients and client is clients[0]:
            self.scene.place_labels()

    def frame_action(
        self,
        client: viser.ClientHandle,
        t: float | None = None,
        other: str | None = None,
        also: np.ndarray | None = None,
    ) -> None:
        """Point a client's camera at the ego and ``other`` (default: the worst
        opponent) around ``t`` (default: now), and at the ground points ``also``
        (m, (N, 2); a closed-loop tick's plan and prediction)."""
        lo, hi = camera.action_box(self.s, t, other)
        if also is not None and also.size:
            lo, hi = np.minimum(lo, also.min(axis=0)), np.maximum(hi, also.max(axis=0))
        camera.frame(client, lo, hi)
        self.scene.place_labels()  # for the new zoom

    def keep_in_view(self) -> None:
        """Re-frame every client when the ego has left a client's canvas (after
        a new optimized track replaced the one the camera was put on)."""
        circle = camera.ego_circle(self.s)
        if circle is not None and not all(camera.shows(c, *circle) for c in self.clients):
            self.frame_all_clients()

    def frame_all_clients(
        self, t: float | None = None, other: str | None = None, also: np.ndarray | None = None
    ) -> None:
        for c in self.clients:
            self.frame_action(c, t, other, also)

"""The debugger's controls and panels (viser GUI), wired to a :class:`Session`."""

from __future__ import annotations

import functools
import re
import sys
import tempfile
import threading
import time
import traceback
from dataclasses import replace
from pathlib import Path

import numpy as np
import viser

import trajeval_viz as tv
from trajeval_viz.optimization import Cancelled
from trajeval_viz.recording import record

from . import plots
from .scene import LAYERS, SceneView, zone_outlines_of
from .session import Session, bundled_scenarios

UPLOAD_LIMIT = 50 * 1024 * 1024  # bytes
SPEEDS = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0, "4x": 4.0}
UPLOAD_SUFFIX = re.compile(r"\.(json|csv|parquet)$", re.IGNORECASE)


class DebuggerApp:
    """A running debugger: viser server, scene and GUI around one :class:`Session`."""

    def __init__(self, session: Session, host: str = "127.0.0.1", port: int = 8080):
        self.s = session
        self.server = viser.ViserServer(host=host, port=port, label="trajeval-viz", verbose=False)
        self.server.gui.configure_theme(control_width="large", dark_mode=False)
        self.scene = SceneView(self.server)
        self._tmp = tempfile.TemporaryDirectory(prefix="trajeval-viz-")
        self._playing = False
        self._cancel = threading.Event()
        self._closed = threading.Event()
        self._opt_thread: threading.Thread | None = None
        self.last_update_s = 0.0  # server-side time of the last recompute + push
        self._quiet = False  # set while the GUI is synced from the session
        self._build_gui()
        self.scene.build(self.s)
        self._sync_controls()
        self.refresh()
        self._refresh_compare()
        self.server.on_client_connect(self.scene.camera_top_down)
        self._compare_due = threading.Event()
        self._threads = [
            threading.Thread(target=loop, daemon=True)
            for loop in (self._playback_loop, self._compare_loop)
        ]
        for thread in self._threads:
            thread.start()

    def close(self) -> None:
        """Stop playback, any optimization, and the server."""
        self._closed.set()
        self._cancel.set()
        for thread in self._threads + ([self._opt_thread] if self._opt_thread else []):
            thread.join(timeout=30)
        self.server.stop()
        self._tmp.cleanup()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}/"

    # --- error handling ------------------------------------------------------

    def notify(self, title: str, body: str, color: str = "blue", client=None) -> None:
        clients = [client] if client is not None else list(self.server.get_clients().values())
        for c in clients:
            c.add_notification(title, body, auto_close_seconds=8.0, color=color)

    def guarded(self, fn):
        """Run a callback; any exception becomes an error notification, never a crash."""

        @functools.wraps(fn)
        def run(event=None):
            if self._quiet:
                return
            try:
                fn(event)
            except tv.ScenarioError as err:
                self.notify("Invalid input", str(err), "red", getattr(event, "client", None))
            except Exception as err:  # noqa: BLE001 - the server must survive any bug
                traceback.print_exc(file=sys.stderr)
                self.notify(
                    "Error", f"{type(err).__name__}: {err}", "red", getattr(event, "client", None)
                )

        return run

    # --- GUI -----------------------------------------------------------------

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.add_markdown("**trajeval-viz**: why is this trajectory safe, comfortable, efficient?")
        with gui.add_folder("Time", expand_by_default=True):
            self.time_slider = gui.add_slider("Time (s)", 0.0, 1.0, 0.1, 0.0)
            self.playback = gui.add_button_group(
                "Playback", ("◀ Step", "▶ Play", "❚❚ Pause", "Step ▶")
            )
            self.speed = gui.add_dropdown("Playback speed", tuple(SPEEDS), initial_value="1x")
        self.metrics = gui.add_markdown("")
        self.explain = gui.add_markdown("")
        self.int_plot = gui.add_uplot(
            **plots.int_plot(self.s.evaluation, 0.0),
            aspect=1.6,
            title="Int(t): overlap m² (> 0) or −gap m",
        )
        self.jerk_plot = gui.add_uplot(
            **plots.jerk_plot(self.s.evaluation, 0.0), aspect=1.6, title="Jerk (m/s³) with ±tau"
        )

        tabs = gui.add_tab_group()
        with tabs.add_tab("Scenario", icon="map"):
            self.scenario_dd = gui.add_dropdown("Scenario", tuple(bundled_scenarios()) or ("-",))
            self.upload = gui.add_upload_button(
                "Upload scenario",
                icon="upload",
                hint="native .json, INTERACTION .csv or Argoverse 2 .parquet, up to 50 MB",
            )
            self.ego_dd = gui.add_dropdown("Ego", ("-",))
            self.opp_dd = gui.add_dropdown("Opponents", ("all",))
            with gui.add_folder("Layers", expand_by_default=False):
                self.layers = {
                    name: gui.add_checkbox(name.capitalize(), self.scene.visible[name])
                    for name in LAYERS
                }
        with tabs.add_tab("Parameters", icon="adjustments"):
            with gui.add_folder("Safety zone"):
                self.ttc = gui.add_slider("TTC threshold (s)", 0.0, 5.0, 0.1, 1.5)
                self.d_safe = gui.add_slider("d_safe (m)", 0.0, 3.0, 0.05, 0.5)
                self.length = gui.add_number(
                    "Length override (m, 0 = as recorded)", 0.0, min=0.0, max=30.0, step=0.1
                )
                self.width = gui.add_number(
                    "Width override (m, 0 = as recorded)", 0.0, min=0.0, max=5.0, step=0.1
                )
                self.samples = gui.add_slider("Samples N", 8, 512, 8, 64)
                self.method = gui.add_dropdown("Method", tv.METHODS, initial_value="paper")
            with gui.add_folder("Shaping and weights", expand_by_default=False):
                self.beta_m = gui.add_number("beta M", 1.0, min=0.01, max=100.0, step=0.1)
                self.beta_p = gui.add_number("beta p", 5.0, min=0.01, max=100.0, step=0.1)
                self.beta_alpha = gui.add_number("beta alpha", 0.5, min=0.01, max=10.0, step=0.05)
                self.beta_plot = gui.add_uplot(
                    **plots.beta_plot(self.s.evaluation),
                    aspect=1.8,
                    title="beta(x), ● current max Int",
                )
                self.psi_m = gui.add_number("psi M", 1.0, min=0.01, max=100.0, step=0.1)
                self.psi_p = gui.add_number("psi p", 5.0, min=0.01, max=100.0, step=0.1)
                self.tau_long = gui.add_number("tau_long (m/s³)", 0.9, min=0.0, max=20.0, step=0.05)
                self.tau_lat = gui.add_number("tau_lat (m/s³)", 0.9, min=0.0, max=20.0, step=0.05)
                self.w1 = gui.add_number("w1 (time)", 1.0, min=0.0, max=1e6, step=0.1)
                self.w2 = gui.add_number("w2 (safety)", 1.0, min=0.0, max=1e6, step=0.1)
        with tabs.add_tab("Optimize", icon="route"):
            self.particles = gui.add_number("Particles", 40, min=2, max=500, step=1)
            self.iterations = gui.add_number("Iterations", 60, min=1, max=2000, step=1)
            self.seed = gui.add_number("Seed", 0, min=0, max=2**31 - 1, step=1)
            self.inertia0 = gui.add_number("Inertia (start)", 0.9, min=0.0, max=2.0, step=0.05)
            self.inertia1 = gui.add_number("Inertia (end)", 0.4, min=0.0, max=2.0, step=0.05)
            self.cognitive = gui.add_number("Cognitive", 1.5, min=0.0, max=4.0, step=0.05)
            self.social = gui.add_number("Social", 1.5, min=0.0, max=4.0, step=0.05)
            self.optimize_btn = gui.add_button("Optimize", icon="player-play", color="violet")
            self.cancel_btn = gui.add_button("Cancel", icon="player-stop", visible=False)
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.conv_plot = gui.add_uplot(
                **plots.convergence_plot([]),
                title="Convergence: log10 of best Q and its terms (floor -3)",
                aspect=1.8,
                visible=False,
            )
            self.iter_slider = gui.add_slider("Swarm iteration", 0, 1, 1, 0, visible=False)
            self.opt_md = gui.add_markdown(
                "Optimize the ego's speed profile along its path: the swarm minimizes Q."
            )
        with tabs.add_tab("Compare", icon="chart-line"):
            self.compare_md = gui.add_markdown("")
            self.compare_plot = gui.add_uplot(
                **plots.compare_plot({"-": self.s.evaluation}),
                title="Lateral jerk of each candidate",
                aspect=1.6,
            )
            self.upload_track = gui.add_upload_button(
                "Add planner output (ego track)", icon="upload"
            )
        with tabs.add_tab("Files", icon="file"):
            self.save_rrd = gui.add_button("Save .rrd", icon="download")
            self.save_session = gui.add_button("Save session", icon="download")
            self.load_session = gui.add_upload_button(
                "Load session", icon="upload", mime_type="application/json"
            )
        self._wire()

    def _wire(self) -> None:
        g = self.guarded
        self.time_slider.on_update(g(self._on_time))
        self.playback.on_click(g(self._on_playback))
        self.scenario_dd.on_update(g(self._on_scenario))
        self.upload.on_upload(g(self._on_upload))
        self.ego_dd.on_update(g(self._on_ego))
        self.opp_dd.on_update(g(self._on_opponents))
        for name, box in self.layers.items():
            box.on_update(g(functools.partial(self._on_layer, name)))
        for handle in (
            self.ttc,
            self.d_safe,
            self.length,
            self.width,
            self.samples,
            self.method,
            self.beta_m,
            self.beta_p,
            self.beta_alpha,
            self.psi_m,
            self.psi_p,
            self.tau_long,
            self.tau_lat,
            self.w1,
            self.w2,
        ):
            handle.on_update(g(self._on_params))
        self.optimize_btn.on_click(g(self._on_optimize))
        self.cancel_btn.on_click(g(lambda _e: self._cancel.set()))
        self.iter_slider.on_update(g(self._on_iteration))
        self.upload_track.on_upload(g(self._on_upload_track))
        self.save_rrd.on_click(g(self._on_save_rrd))
        self.save_session.on_click(g(self._on_save_session))
        self.load_session.on_upload(g(self._on_load_session))

    # --- syncing -------------------------------------------------------------

    def _sync_controls(self) -> None:
        """Set every control from the session without firing callbacks."""
        s, p = self.s, self.s.params
        self._quiet = True
        try:
            t = s.evaluation.t
            self.time_slider.min, self.time_slider.max = float(t[0]), float(t[-1])
            self.time_slider.step = float(np.round(np.median(np.diff(t)), 6))
            self.time_slider.value = s.time
            names = tuple(bundled_scenarios()) + tuple(n for n in self._uploaded_names())
            self.scenario_dd.options = names or ("-",)
            if s.scenario.name in names:
                self.scenario_dd.value = s.scenario.name
            self.ego_dd.options = tuple(s.scenario.ids)
            self.ego_dd.value = s.ego
            others = tuple(a.id for a in s.scenario.agents if a.id != s.ego)
            self.opp_dd.options = ("all",) + others
            self.opp_dd.value = s.opponents[0] if s.opponents else "all"
            for handle, value in (
                (self.ttc, p.ttc_th),
                (self.d_safe, p.d_safe),
                (self.length, p.length or 0.0),
                (self.width, p.width or 0.0),
                (self.samples, p.samples),
                (self.method, p.method),
                (self.beta_m, p.beta.M),
                (self.beta_p, p.beta.p),
                (self.beta_alpha, p.beta.alpha),
                (self.psi_m, p.psi.M),
                (self.psi_p, p.psi.p),
                (self.tau_long, p.tau_long),
                (self.tau_lat, p.tau_lat),
                (self.w1, p.w1),
                (self.w2, p.w2),
            ):
                handle.value = value
        finally:
            self._quiet = False

    def _uploaded_names(self) -> list[str]:
        return [f.stem for f in Path(self._tmp.name).glob("scenario/*")]

    def refresh(self) -> None:
        """Push the session's evaluation to the panels and the scene."""
        start = time.perf_counter()
        s, ev = self.s, self.s.evaluation
        # the other method's max Int, shown beside ours when they differ (time-independent)
        self._other_method = "exact" if ev.params.method != "exact" else "paper"
        self._other_worst = (
            s.evaluate_alternative(method=self._other_method).worst
            if ev.worst is not None
            else None
        )
        self.scene.update(s)
        plots.apply(self.int_plot, plots.int_plot(ev, s.time))
        plots.apply(self.jerk_plot, plots.jerk_plot(ev, s.time))
        plots.apply(self.beta_plot, plots.beta_plot(ev))
        self.metrics.content = self._metrics_md()
        self.explain.content = f"**Explain.** {self.s.evaluation.explain()}"
        self.last_update_s = time.perf_counter() - start

    def _refresh_time(self) -> None:
        """Only what depends on the current time."""
        s, ev = self.s, self.s.evaluation
        self.scene.update(s)
        self.int_plot.data = plots.int_plot(ev, s.time)["data"]
        self.jerk_plot.data = plots.jerk_plot(ev, s.time)["data"]
        self.metrics.content = self._metrics_md()

    def _metrics_md(self) -> str:
        s, ev = self.s, self.s.evaluation
        k, p = s.time_index, ev.params
        now = [
            (pr.other, float(pr.int[i])) for pr in ev.pairs for i in np.flatnonzero(pr.steps == k)
        ]
        cur = max(now, key=lambda v: v[1]) if now else None
        worst, other_method, alt = ev.worst, self._other_method, self._other_worst
        o = ev.objective
        rows = [
            ("t", f"{s.time:.2f} s"),
            ("current Int", f"{cur[1]:.3f} (vs {cur[0]})" if cur else "–"),
            (
                "max Int",
                (
                    f"{worst.max_int:.3f} at t = {worst.t_max_int:.1f} s (vs {worst.other})"
                    if worst
                    else "–"
                )
                + (
                    f"; {other_method}: {alt.max_int:.3f}"
                    if alt is not None and abs(alt.max_int - worst.max_int) > 1e-6
                    else ""
                ),
            ),
            ("C_safe", f"{ev.c_safe:.4g}"),
            (
                "max \\|j_long\\| / \\|j_lat\\|",
                f"{np.abs(ev.j_long).max():.3f} / {np.abs(ev.j_lat).max():.3f} m/s³",
            ),
            (
                "C_longi / C_lat",
                f"{ev.c_longi:+.3f} / {ev.c_lat:+.3f} m/s³ (tau {p.tau_long}/{p.tau_lat})",
            ),
            ("T_global", f"{ev.t_global:.2f} s"),
            ("Q", f"{ev.q:.5g}"),
            (
                "Q terms",
                f"w1·T {float(o.time_term):.4g} · w2·C_safe {float(o.safety_term):.4g} · "
                f"ψ(C_longi) {float(o.longi_penalty):.4g} · ψ(C_lat) "
                f"{float(o.lat_penalty):.4g}",
            ),
        ]
        body = "\n".join(f"| {a} | {b} |" for a, b in rows)
        title = f"{s.scenario.name}, ego {s.ego}, {p.method} (N = {p.samples})"
        return f"**{title}**\n\n| metric | value |\n|---|---|\n{body}"

    # --- callbacks -------------------------------------------------------------

    def _on_time(self, _event) -> None:
        self.s.time_index = int(np.argmin(np.abs(self.s.t - self.time_slider.value)))
        self._refresh_time()

    def step(self, delta: int) -> None:
        k = int(np.clip(self.s.time_index + delta, 0, self.s.t.size - 1))
        self.time_slider.value = float(self.s.t[k])

    def _on_playback(self, _event) -> None:
        choice = self.playback.value
        if choice.startswith("◀"):
            self.step(-1)
        elif choice.startswith("Step"):
            self.step(+1)
        else:
            self._playing = choice.endswith("Play")

    def _playback_loop(self) -> None:
        while not self._closed.is_set():
            dt = float(np.median(np.diff(self.s.t))) if self.s.t.size > 1 else 0.1
            time.sleep(max(dt / SPEEDS.get(self.speed.value, 1.0), 0.03))
            if not self._playing:
                continue
            try:
                if self.s.time_index >= self.s.t.size - 1:
                    self._playing = False
                else:
                    self.step(+1)
            except Exception:  # noqa: BLE001 - playback must not die
                traceback.print_exc(file=sys.stderr)
                self._playing = False

    def _reload(self) -> None:
        self.scene.build(self.s)
        self._sync_controls()
        self.iter_slider.visible = self.conv_plot.visible = self.progress.visible = False
        self.refresh()
        self._refresh_compare()
        for c in self.server.get_clients().values():
            self.scene.camera_top_down(c)

    def _on_scenario(self, _event) -> None:
        name = self.scenario_dd.value
        path = bundled_scenarios().get(name) or next(
            (f for f in Path(self._tmp.name).glob("scenario/*") if f.stem == name), None
        )
        if path is None:
            return
        self.s.set_scenario(tv.load_scenario(path))
        self._reload()

    def _save_upload(self, event, folder: str) -> Path:
        f = event.target.value
        if len(f.content) > UPLOAD_LIMIT:
            raise tv.ScenarioError(f.name, "", f"file is larger than {UPLOAD_LIMIT >> 20} MB")
        match = UPLOAD_SUFFIX.search(f.name)
        if match is None:
            raise tv.ScenarioError(f.name, "", "unknown format (upload .json, .csv or .parquet)")
        stem = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(f.name).name)[: -len(match.group(0))] or "up"
        target = Path(self._tmp.name) / folder / f"{stem}{match.group(0).lower()}"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(f.content)
        return target

    def _on_upload(self, event) -> None:
        path = self._save_upload(event, "scenario")
        try:
            sc = tv.load_scenario(path)
        except tv.ScenarioError:
            path.unlink(missing_ok=True)
            raise
        self.s.set_scenario(sc)
        self._reload()
        self.scenario_dd.value = path.stem
        self.notify(
            "Scenario loaded",
            f"{event.target.value.name}: {len(sc.agents)} agents",
            "green",
            event.client,
        )

    def _on_ego(self, _event) -> None:
        if self.ego_dd.value == self.s.ego:
            return
        self.s.ego, self.s.opponents, self.s.optimization = self.ego_dd.value, None, None
        self.s.recompute()
        self._reload()

    def _on_opponents(self, _event) -> None:
        v = self.opp_dd.value
        self.s.opponents = None if v == "all" else [v]
        self.s.recompute()
        self.refresh()

    def _on_layer(self, name: str, _event) -> None:
        self.scene.set_layer(name, self.layers[name].value)
        self.scene.update(self.s)

    def _on_params(self, _event) -> None:
        start = time.perf_counter()
        self.s.changes = {
            "ttc_th": float(self.ttc.value),
            "d_safe": float(self.d_safe.value),
            "length": float(self.length.value) or None,
            "width": float(self.width.value) or None,
            "samples": int(self.samples.value),
            "method": self.method.value,
            "beta": {
                "M": float(self.beta_m.value),
                "p": float(self.beta_p.value),
                "alpha": float(self.beta_alpha.value),
            },
            "psi": {"M": float(self.psi_m.value), "p": float(self.psi_p.value)},
            "tau_long": float(self.tau_long.value),
            "tau_lat": float(self.tau_lat.value),
            "w1": float(self.w1.value),
            "w2": float(self.w2.value),
        }
        self.s.recompute()
        self.refresh()
        self._compare_due.set()  # the Compare tab follows in the background
        self.last_update_s = time.perf_counter() - start

    # --- optimization ------------------------------------------------------------

    def _on_optimize(self, _event) -> None:
        if self._opt_thread is not None and self._opt_thread.is_alive():
            return
        self._cancel.clear()
        self.optimize_btn.disabled = True
        self.cancel_btn.visible = True
        self.progress.visible = self.conv_plot.visible = True
        self.progress.value = 0.0
        self._opt_thread = threading.Thread(target=self._optimize_worker, daemon=True)
        self._opt_thread.start()

    def _optimize_worker(self) -> None:
        iterations = int(self.iterations.value)
        best: list[float] = []
        last_push = [0.0]

        def progress(it) -> None:
            best.append(it.best_value)
            now = time.perf_counter()
            if now - last_push[0] > 0.1:
                last_push[0] = now
                self.progress.value = 100.0 * it.index / iterations
                plots.apply(self.conv_plot, plots.convergence_plot(best))
            if self._cancel.is_set():
                raise Cancelled

        try:
            sc = self.s.scenario
            res = tv.optimize(
                replace(sc, ego=self.s.ego),
                particles=int(self.particles.value),
                iterations=iterations,
                seed=int(self.seed.value),
                inertia=(float(self.inertia0.value), float(self.inertia1.value)),
                cognitive=float(self.cognitive.value),
                social=float(self.social.value),
                callback=progress,
                **self.s.changes,
            )
            with self.s.lock:
                self.s.optimization = res
                self.s.recompute()
            self.progress.value = 100.0
            plots.apply(self.conv_plot, plots.convergence_plot(best, res.best_terms))
            self.iter_slider.max = len(res.history) - 1
            self.iter_slider.value = len(res.history) - 1
            self.iter_slider.visible = True
            d = res.to_dict()
            rows = "\n".join(
                f"| {k} | {_fmt(d['before'][k])} | {_fmt(d['after'][k])} |" for k in d["after"]
            )
            warning = res.goal_warning()
            self.opt_md.content = (
                f"**{'Cancelled' if res.pso.cancelled else 'Done'}**: {d['evaluations']} "
                f"evaluations in {d['wall_time_s']:.2f} s; stop {d['stop_duration']:.1f} s.\n\n"
                + (f"**Warning**: {warning}\n\n" if warning else "")
                + f"{res.describe()}\n\n"
                + f"| | before | after |\n|---|---|---|\n{rows}"
            )
            self.refresh()
            self._refresh_compare()
            self.notify(
                "Optimization finished" + (": goal not reached" if warning else ""),
                f"Q {_fmt(d['before']['q'])} → {_fmt(d['after']['q'])}",
                "yellow" if warning else "green",
            )
        except Exception as err:  # noqa: BLE001 - report, keep serving
            traceback.print_exc(file=sys.stderr)
            self.notify("Optimization failed", f"{type(err).__name__}: {err}", "red")
        finally:
            self.optimize_btn.disabled = False
            self.cancel_btn.visible = False

    def _on_iteration(self, _event) -> None:
        opt = self.s.optimization
        if opt is None:
            return
        k = int(self.iter_slider.value)
        track = opt.best_track(k)
        self.scene.show_track(
            np.stack((track.x, track.y), -1), zone_outlines_of(track, opt.problem.params)
        )
        self.opt_md.content = self.opt_md.content.split("\n\n*Iteration")[0] + (
            f"\n\n*Iteration {k}: best Q {_fmt(opt.history[k].best_value)}*"
        )

    # --- compare and files ---------------------------------------------------------

    def _compare_loop(self) -> None:
        """Re-evaluate the Compare tab's candidates after parameter changes (latest wins)."""
        while not self._closed.is_set():
            if not self._compare_due.wait(timeout=0.5):
                continue
            self._compare_due.clear()
            try:
                self._refresh_compare()
            except Exception as err:  # noqa: BLE001 - report, keep serving
                traceback.print_exc(file=sys.stderr)
                self.notify("Compare failed", f"{type(err).__name__}: {err}", "red")

    def _refresh_compare(self) -> None:
        evals = self.s.candidates()
        rows = "\n".join(  # 3 significant digits: seven columns share the side panel
            f"| {name} | {e.t_global:.1f} | {f'{e.worst.max_int:.3g}' if e.worst else '–'} | "
            f"{e.c_safe:.3g} | {e.c_longi:+.2f} | {e.c_lat:+.2f} | {e.q:.3g} |"
            for name, e in evals.items()
        )
        self.compare_md.content = (
            "| candidate | T (s) | max Int | C_safe | C_longi | "
            "C_lat | Q |\n|---|---|---|---|---|---|---|\n" + rows
        )
        plots.apply(self.compare_plot, plots.compare_plot(evals))

    def _on_upload_track(self, event) -> None:
        path = self._save_upload(event, "tracks")
        sc = tv.load_scenario(path)
        key, warning = self.s.add_upload(path.stem, sc)
        self._refresh_compare()
        if warning:
            self.notify(f"Candidate {key} added, but", warning, "yellow", event.client)
        else:
            self.notify("Candidate added", f"{key}: ego track {sc.ego}", "green", event.client)

    def _on_save_rrd(self, event) -> None:
        out = Path(self._tmp.name) / f"run-{time.time_ns()}.rrd"
        opt = self.s.optimization
        record(self.s.evaluation, out, optimization=opt)
        event.client.send_file_download(f"{self.s.scenario.name}.rrd", out.read_bytes())
        out.unlink(missing_ok=True)

    def _on_save_session(self, event) -> None:
        event.client.send_file_download(
            f"{self.s.scenario.name}.session.json", self.s.to_json().encode()
        )

    def _on_load_session(self, event) -> None:
        f = event.target.value
        if len(f.content) > UPLOAD_LIMIT:
            raise tv.ScenarioError(f.name, "", f"file is larger than {UPLOAD_LIMIT >> 20} MB")
        self.s.load_json(f.content.decode("utf-8", errors="replace"), f.name)
        self._reload()


def _fmt(v) -> str:
    if v is None:
        return "–"
    return f"{v:.3e}" if abs(v) >= 1e5 else f"{v:.3f}"

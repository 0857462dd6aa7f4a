"""The Optimize tab (left): the swarm's settings, a run in the background with an
honest state (idle, running, done, cancelled, failed), its convergence and the
before/after table; the best track of any iteration can be scrubbed."""

from __future__ import annotations

import html
import sys
import time
import traceback
from dataclasses import replace

import numpy as np

import trajeval_viz as tv
from trajeval_viz.optimization import Cancelled

from .. import plots
from ..events import CompareStale, FocusWorst, PlanShown
from ..fmt import changes_text, interaction, num, seconds, unsafe_words
from ..scene import zone_outlines_of
from ..worker import Run
from . import Panel, RunHooks

# the before/after rows: key of OptimizationResult.to_dict()["before"], name, formatter
ROWS = (
    ("t_global", "T_global", seconds),
    ("max_int", "max Int", interaction),
    ("c_safe", "C_safe", num),
    ("c_longi", "C_longi (m/s³)", lambda v: num(v, sign=True)),
    ("c_lat", "C_lat (m/s³)", lambda v: num(v, sign=True)),
    ("q", "Q", num),
    ("v_min", "min speed", lambda v: num(v, "m/s")),
)
IDLE_TEXT = "Optimize the ego's speed profile along its path: the swarm minimizes Q."


def swarm_scoring(opt: tv.OptimizationResult) -> str:
    """How the swarm's Q differs from the Readout's evaluation of the same plan: on
    the planning grid, with jerks not smoothed where the scenario smooths its
    recorded tracks, and with T_global = horizon + remaining / v_max for a plan
    that stops short of its goal."""
    ways = ["on the planning grid"]
    if opt.problem.params.smoothing != "none":
        ways.append(f"jerks not {opt.problem.params.smoothing}-smoothed, as the Readout's are")
    if not opt.reached_goal:
        ways.append("T_global = horizon + remaining / v_max, the plan being short of its goal")
    return ", ".join(ways)


class OptimizePanel(RunHooks, Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        self.particles = gui.add_number("Particles", 40, min=2, max=500, step=1)
        self.iterations = gui.add_number("Iterations", 60, min=1, max=2000, step=1)
        self.seed = gui.add_number("Seed", 0, min=0, max=2**31 - 1, step=1)
        with gui.add_folder("Swarm dynamics", expand_by_default=False):
            self.inertia0 = gui.add_number("Inertia (start)", 0.9, min=0.0, max=2.0, step=0.05)
            self.inertia1 = gui.add_number("Inertia (end)", 0.4, min=0.0, max=2.0, step=0.05)
            self.cognitive = gui.add_number("Cognitive", 1.5, min=0.0, max=4.0, step=0.05)
            self.social = gui.add_number("Social", 1.5, min=0.0, max=4.0, step=0.05)
        self.run_btn = gui.add_button("Optimize", icon="player-play", color="violet")
        self.cancel_btn = gui.add_button("Cancel", icon="player-stop", visible=False)
        self.status = gui.add_html("")
        self.stale = gui.add_html("")
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=False)
        self.conv_plot = gui.add_uplot(**plots.convergence_plot([]), height=150, visible=False)
        self.conv_legend = gui.add_html("")
        self.iter_slider = gui.add_slider("Swarm iteration", 0, 1, 1, 0, visible=False)
        self.result = gui.add_html("")
        swarm = (self.inertia0, self.inertia1, self.cognitive, self.social)
        app.shared.mirror(
            (self.particles, self.iterations, self.seed, *swarm), "settings", self.settings
        )
        self.run = Run(
            self._worker,
            (self.status, self.progress, self.run_btn, self.cancel_btn),
            bar_in=("running", "done", "unsafe", "cancelled", "failed"),
        )
        self._best: list[float] = []
        g = app.guarded
        self.run_btn.on_click(g(self.on_run))
        self.cancel_btn.on_click(g(self.on_cancel))
        self.iter_slider.on_update(g(self._on_iteration))
        self.run.show("idle", IDLE_TEXT)
        app.events.subscribe(PlanShown, lambda event: self.show_run(event.result, event.note))

    def refresh(self) -> None:
        """Say so when the parameters changed since the shown run."""
        stale = self.s.stale_optimization()
        auto = self.app.shared.auto
        self.stale.content = (
            '<div class="tv-warn">⚠ Stale: the parameters changed since this run ('
            + html.escape(changes_text(stale))
            + "). The optimized track is re-scored under the new ones, not re-optimized: "
            + (
                "auto re-optimization is on it (Params tab).</div>"
                if auto
                else "press Optimize again.</div>"
            )
            if stale and self.state != "running"
            else ""
        )

    def settings(self) -> dict:
        """The swarm settings of the controls, as ``optimize()`` keywords."""
        return {
            "particles": int(self.particles.value),
            "iterations": int(self.iterations.value),
            "seed": int(self.seed.value),
            "inertia": (float(self.inertia0.value), float(self.inertia1.value)),
            "cognitive": float(self.cognitive.value),
            "social": float(self.social.value),
        }

    def show_run(self, res: tv.OptimizationResult, note: str) -> None:
        """Show a run made elsewhere (auto re-optimization) as this tab's result."""
        if self.run.busy:
            return  # a run of this tab is in progress: its own result follows
        self._best = [it.best_value for it in res.history]
        self.conv_plot.visible = True
        self._show_result(res, note)

    def sync(self) -> None:
        """A new scenario or ego: the last run's results no longer apply."""
        if self.s.optimization is None and self.state != "running":
            self._clear()
            self.run.show("idle", IDLE_TEXT)

    # --- state -------------------------------------------------------------------

    def _clear(self) -> None:
        """Hide the previous run's plot, table and iteration slider."""
        self.conv_plot.visible = self.iter_slider.visible = False
        self.conv_legend.content = self.result.content = ""
        self.app.scene.hide_track()

    # --- running -----------------------------------------------------------------

    def on_run(self, _event) -> None:
        if self.run.busy:
            return
        self._clear()
        self.progress.value = 0.0
        self.conv_plot.visible = True
        self.conv_legend.content = (
            f'<div class="tv-plot-legend">{plots.convergence_legend(None)}</div>'
        )
        self.run.show("running", f"0 of {int(self.iterations.value)} iterations")
        self.run.start()

    def on_cancel(self, _event) -> None:
        """Stop the run at its next iteration: its best so far is shown."""
        self.run.cancel()

    def _worker(self, generation: int) -> None:
        iterations = int(self.iterations.value)
        self._best = best = []
        last_push = [0.0]

        def progress(it) -> None:
            best.append(it.best_value)
            now = time.perf_counter()
            if now - last_push[0] > 0.1:
                last_push[0] = now
                self.progress.value = 100.0 * it.index / iterations
                self.run.show(
                    "running", f"{it.index} of {iterations} iterations, best Q {num(it.best_value)}"
                )
                plots.apply(self.conv_plot, plots.convergence_plot(best))
            if self.run.superseded(generation):
                raise Cancelled

        try:
            res = tv.optimize(
                replace(self.s.scenario, ego=self.s.ego),
                callback=progress,
                **self.settings(),
                **self.s.changes,
            )
        except Exception as err:  # noqa: BLE001 - report, keep serving
            traceback.print_exc(file=sys.stderr)
            self.run.show("failed", html.escape(f"{type(err).__name__}: {err}"))
            self.progress.value = 100.0
            return
        self.s.archive.add(res)
        shown = self.s.optimization
        if (
            res.pso.cancelled
            and shown is not None
            and shown.problem.params == res.problem.params
            and shown.after.q <= res.after.q
        ):  # a cancelled run does not replace a better plan made for the same parameters
            self._show_result(res)
            self.iter_slider.visible = False  # it scrubs the shown run, not this one
            self.run.show(
                "cancelled",
                f"stopped at iteration {len(res.history) - 1} of {res.iterations}: its best Q "
                f"{num(res.after.q)} is worse than the shown plan's Q {num(shown.after.q)}, "
                "which stays shown.",
            )
            return
        self.s.set_optimization(res, "Optimize button")
        self.app.recompute()
        if self.s.evaluation.worst is None:
            self.app.frame_all_clients()  # on the optimized ego, wherever it is now
        else:  # the time to the plan's own worst moment
            self.app.events.publish(FocusWorst())
        self.app.events.publish(CompareStale(now=True))
        self._show_result(res)

    def _show_result(self, res: tv.OptimizationResult, note: str = "") -> None:
        d = res.to_dict()
        ran = len(res.history) - 1
        self.progress.value = 100.0 * ran / max(res.iterations, 1)
        plots.apply(self.conv_plot, plots.convergence_plot(self._best, res.best_terms, ran))
        self.conv_legend.content = (
            f'<div class="tv-plot-legend">{plots.convergence_legend(res.best_terms)}</div>'
        )
        self.iter_slider.max = ran
        self.iter_slider.value = ran
        self.iter_slider.visible = True
        cell = lambda f, v: f(v) if v is not None else "–"  # noqa: E731
        rows = "".join(
            f"<tr><td class='k'>{name}</td><td class='v'>{cell(f, d['before'][key])}</td>"
            f"<td class='v'>{cell(f, d['after'][key])}</td></tr>"
            for key, name, f in ROWS
        )
        warning = res.goal_warning()
        stands = d["stop_duration"]
        facts = f"{d['evaluations']} evaluations in {d['wall_time_s']:.2f} s" + (
            f"; the ego stands still for {stands:.1f} s" if stands > 0 else ""
        )
        if res.pso.cancelled:
            self.run.show(
                "cancelled",
                f"stopped at iteration {ran} of {res.iterations}: the best track so far is "
                f"shown. {facts}",
            )
        else:
            self.progress.value = 100.0
            by = f"{html.escape(note)}: " if note else ""
            short = (
                f"The plan stops {res.shortfall:.1f} m short of its goal at the "
                f"{res.problem.horizon:g} s horizon"
                if not res.reached_goal
                else ""
            )  # these said first, in a colour that is not success
            unsafe = "; ".join(w for w in (unsafe_words(res.after), short) if w)
            self.run.show(
                "unsafe" if unsafe else "done",
                (f"{html.escape(unsafe)}; " if unsafe else "")
                + f"{by}{html.escape(res.stopped())}. {facts}",
            )
        self.result.content = (
            (f'<div class="tv-warn">⚠ {html.escape(warning)}</div>' if warning else "")
            + f'<div class="tv-explain">{html.escape(res.describe())}</div>'
            + "<table class='tv-metrics'><tr><td class='k'></td><td class='k'>original</td>"
            + f"<td class='k'>optimized</td></tr>{rows}</table>"
        )

    def _on_iteration(self, _event) -> None:
        opt = self.s.optimization
        if opt is None:
            return
        k = int(self.iter_slider.value)
        if k == len(opt.history) - 1:  # the final best: that is the optimized track shown
            self.app.scene.hide_track()
        else:
            track = opt.best_track(k)
            self.app.scene.show_track(
                np.stack((track.x, track.y), -1), zone_outlines_of(track, opt.problem.params)
            )
        plots.apply(self.conv_plot, plots.convergence_plot(self._best, opt.best_terms, k))
        self.conv_legend.content = (
            f'<div class="tv-plot-legend">{plots.convergence_legend(opt.best_terms)}<br>'
            f"Iteration {k}: the swarm's best Q {num(opt.history[k].best_value)} as the "
            f"swarm scores plans ({html.escape(swarm_scoring(opt))}); the Readout's Q "
            f"{num(opt.after.q)} scores the optimized track itself</div>"
        )

"""Live re-optimization (top of the Params tab): after every parameter change the
optimized decision follows, and a strip shows the decision against the
parameter being dragged.

On a change, in the background: a warm run (optimization/warm.py) from every
plan found so far, shown as soon as it is done; then a cold run with the
Optimize tab's settings, shown if it is better (so the settled result is never
worse than pressing Optimize); then a sweep of the dragged parameter (12 warm
runs) for the strip. A newer change cancels all of it within one swarm
iteration.
"""

from __future__ import annotations

import html
import threading
import time
from dataclasses import replace

import numpy as np

import trajeval_viz as tv
from trajeval_viz.optimization import Cancelled, PlanningProblem
from trajeval_viz.optimization.rounds import Stage, live_round, warm_so_far
from trajeval_viz.optimization.sweep import SWEEP_RANGES, Sweep

from .. import plots
from ..controls import PARAM_LABELS
from ..events import CompareStale, ParamsChanged, PlanShown
from ..fmt import num, unsafe_words
from ..worker import LatestWins
from . import Panel

DEFAULT_SWEPT = "w1"
WARM_NOTE = "auto · warm start"
WARM_ABOUT = (
    "a warm run from the plans of the runs before it, not this tab's settings: "
    "the seed alone does not reproduce it"
)
STATE_WORDS = {  # the status line's words when a state has no text of its own
    "idle": "waiting for a change",
    "off": "off: press Optimize (Optimize tab) to re-optimize",
}
STREAM_INTERVAL = 0.3  # s between two shown bests of a running warm run
STRIP_HEIGHT = 130  # px, for a 900 px tall window
TALL = (1000, 50)  # from this window height (px), the strip grows by this (px)


class Superseded(Exception):
    """A newer change arrived: drop this round's remaining work."""


class LivePanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        self.auto = gui.add_checkbox(
            "Auto re-optimize",
            app.auto_for(app.s.scenario),
            hint="after every change: a warm re-optimization, then a cold run, then the sweep",
        )
        app.shared.mirror([self.auto], "auto", lambda: self.auto.value)
        self.status = gui.add_html("")
        self.title = gui.add_html("")
        self.strip = gui.add_uplot(**plots.sweep_plot(None, None), height=STRIP_HEIGHT)
        self.legend = gui.add_html("")
        self.swept = DEFAULT_SWEPT
        self._scenario = app.s.scenario  # the scenario the switch was last set for
        self._jumped_to = -1  # the time index a shown plan's worst moment last set
        self._cause = "opening the scenario"  # what the next round answers (status words)
        self._opened: tuple = (None, None)  # the scenario and ego of the last sync
        self._round_of: tuple = (None, None)  # the scenario and ego of the round in flight
        self.sweep: Sweep | None = None
        self._swept_with: dict = {}  # the parameter overrides the sweep was made with
        self.timings: dict[str, float] = {}  # s from the change: warm, cold, sweep
        self._generation = 0  # of the latest request: an older round stops (Superseded)
        self._stop = threading.Event()
        self.worker = LatestWins(self._run, self._failed)
        self.auto.on_update(app.guarded(self._on_auto))
        app.events.subscribe(ParamsChanged, lambda event: self.changed(set(event.names)))
        self._say("idle", "")
        self._draw()

    # --- hooks ---------------------------------------------------------------

    def start(self) -> None:
        self.worker.start()  # the first round was requested by the first sync

    def stop(self) -> None:
        self._stop.set()
        self._generation += 1
        self.worker.stop()

    def sync(self) -> None:
        """A new scenario or ego: forget the strip, re-optimize from scratch (a new
        scenario sets the switch by the app's one rule, ``auto_for``)."""
        self._jumped_to = -1
        other_ego = self._opened[0] is self.s.scenario and self._opened[1] != self.s.ego
        self._cause = "choosing the ego" if other_ego else "opening the scenario"
        self._opened = (self.s.scenario, self.s.ego)
        if self.s.scenario is not self._scenario:
            self._scenario = self.s.scenario
            self.auto.value = self.app.auto_for(self._scenario)
        self.sweep = None
        self._draw()
        self.request()

    def fit_height(self, window_px: int) -> None:
        """A taller strip in a taller window (as the readout's plots)."""
        self.strip.height = STRIP_HEIGHT + (TALL[1] if window_px >= TALL[0] else 0)

    def changed(self, names: set[str]) -> None:
        """Parameters ``names`` changed: sweep the one being dragged, re-optimize."""
        sweepable = sorted(n for n in names if n in SWEEP_RANGES)
        if sweepable:  # else (samples, method, shaping...) the strip keeps its parameter
            self.swept = sweepable[0]
        self._cause = "the change"
        self.request()
        if self.auto.value:
            self._draw(stale=True)  # the cursor at the new value, the strip marked stale

    def request(self) -> None:
        """Start a new round (cancelling the running one) if auto is on."""
        self._generation += 1
        if self.auto.value:
            self.worker.request()
        else:
            self._say("off", "")

    @property
    def idle(self) -> threading.Event:
        """Set while no round is due or running."""
        return self.worker.idle

    def wait(self, timeout: float = 60.0) -> bool:
        """Until the round in flight (warm, cold, sweep) is done (tests, benchmarks)."""
        return self.worker.wait(timeout)

    # --- the round -------------------------------------------------------------

    def _on_auto(self, _event) -> None:
        self._cause = "switching auto on"
        self.request()

    def _run(self) -> None:
        """One round for the latest request (the worker reruns it for a newer one)."""
        try:
            self._round(self._generation)
        except (Superseded, Cancelled):  # a newer change, another scenario, closing
            pass
        except tv.ScenarioError as err:
            self._say("failed", f"cannot re-optimize: {err}")
            self.app.redraw()  # the change itself, re-scored (no round redrew it)

    def _failed(self, err: Exception) -> None:
        self._say("failed", f"{type(err).__name__}: {err}")
        self.app.redraw()

    def _round(self, generation: int) -> None:
        """Show each stage of the core's round (warm, cold, sweep) as it comes, in
        the status's words."""
        s = self.s
        start = time.perf_counter()
        self.timings = {}

        def live() -> bool:
            self.app.yield_to_ui()
            return generation == self._generation and not self._stop.is_set()

        with s.lock:
            scenario, changes = replace(s.scenario, ego=s.ego), dict(s.changes)
            self._round_of = (s.scenario, s.ego)
        cause, swept = self._cause, PARAM_LABELS.get(self.swept, self.swept)
        settings = dict(self.app.shared.settings)
        self._say("running", "Warm re-optimization…")
        stages = live_round(
            scenario,
            s.archive,
            changes,
            self.swept,
            settings,
            live=live,
            on_warm=self._streamer(start, generation),
        )
        warm = self._stage(next(stages))
        self._publish(warm, f"{WARM_NOTE}, settling…", generation)
        self._say(
            "running",
            f"Warm start shown {self.timings['first']:.2f} s after {cause}, finished after "
            f"{self.timings['warm']:.2f} s · now a cold run…",
        )
        cold = self._stage(next(stages))
        better = cold.after.q < warm.after.q  # as the readout scores them
        best = cold if better else warm
        both = (
            f"cold run ({settings['particles']}×{settings['iterations']}, seed "
            f"{settings['seed']}) Q {num(cold.after.q)}, warm Q {num(warm.after.q)}"
        )
        note = f"auto · cold run, seed {settings['seed']}" if better else WARM_NOTE
        self._publish(best, note, generation, redraw=better, about=both)
        settled = (
            f"Settled on the {'cold' if better else 'warm'} run {self.timings['cold']:.2f} s "
            f"after {cause}: {both}"
        )
        unsafe = unsafe_words(best.after)
        if unsafe:
            settled = f"{unsafe} · {settled[0].lower()}{settled[1:]}"
        self._say(
            "unsafe" if unsafe else "running",
            f"{settled} · now sweeping {swept} for the strip below (one warm run per value)",
        )
        self._draw(stale=True)
        self.sweep, self._swept_with = self._stage(next(stages)), changes
        self._draw()
        swept_s = self.timings["sweep"] - self.timings["cold"]
        self._say("unsafe" if unsafe else "done", f"{settled} · {swept} swept in {swept_s:.2f} s")

    def _stage(self, stage: Stage):
        """A stage's result, its time kept in ``timings``."""
        self.timings[stage.name] = stage.elapsed
        return stage.result

    def _streamer(self, start: float, generation: int):
        """The warm run's iterations: its best so far shown after its first
        iteration and whenever it improves, at most every ``STREAM_INTERVAL`` s
        (or twice what showing one costs, if more). Its results' ``before`` is
        evaluated only if asked for (the readout never is)."""
        history: list = []
        shown = {"q": np.inf, "at": 0.0, "cost": 0.0}

        def stream(problem: PlanningProblem, it) -> None:
            history.append(it)
            now = time.perf_counter()
            wait = max(STREAM_INTERVAL, 2 * shown["cost"])
            if it.best_value >= shown["q"] or (it.index and now - shown["at"] < wait):
                return
            self._publish(
                warm_so_far(problem, it, history, start),
                f"{WARM_NOTE}, iteration {it.index}, settling…",
                generation,
                final=False,
            )
            done = time.perf_counter()
            self.timings.setdefault("first", done - start)
            shown.update(q=it.best_value, at=done, cost=done - now)

        return stream

    def _publish(
        self,
        result: tv.OptimizationResult,
        note: str,
        generation: int,
        final: bool = True,
        redraw: bool = True,
        about: str = "",
    ) -> None:
        """Show ``result`` as the optimized track, unless a newer change came
        (``redraw`` False: it is shown already, only its note changes; ``about``:
        more words for the Optimize tab). The time
        jumps to its worst moment when it is the first optimized track or its
        decision flipped, and follows the worst moment of each better plan while
        the user has not moved it since; the camera frames the action there (a
        jump of the time alone leaves a camera that follows the ego). Otherwise the time stays the
        user's, and the camera too unless the ego left its view."""
        with self.s.lock:  # (another scenario may be open before its round is requested)
            scenario, ego = self._round_of
            if (
                generation != self._generation
                or scenario is not self.s.scenario
                or ego != self.s.ego
            ):
                raise Superseded
            before = self.s.decision if self.s.optimization is not None else None
            if not redraw:
                self.s.run_note = note
            else:
                self.s.set_optimization(result, note)
            jump = before is None or before.key != self.s.decision.key
            # the time follows the worst moment too while it stays where a jump put it
            follow = jump or self.s.time_index == self._jumped_to
            worst = self.s.evaluation.worst
            moved = False  # the time jumped to another moment
            if redraw and follow and worst is not None:
                k = int(np.argmin(np.abs(self.s.t - worst.t_max_int)))
                moved, self.s.time_index = k != self.s.time_index, k
                self._jumped_to = k
        self.app.redraw()
        if redraw and (jump or (moved and not self.app.shared.following)):
            self.app.frame_all_clients()
        elif redraw:
            self.app.keep_in_view()
        if final:  # a run's end (not a warm run's best so far)
            words = [about] + ([WARM_ABOUT] if note.startswith(WARM_NOTE) else [])
            shown = f"{note} ({'; '.join(w for w in words if w)})"
            self.app.events.publish(PlanShown(result, shown))
            self.app.events.publish(CompareStale())

    # --- view ------------------------------------------------------------------

    def _say(self, state: str, text: str) -> None:
        """The status line in ``state``'s colour (idle, off, running, done, unsafe:
        settled on a plan that is not safe, failed)."""
        body = html.escape(text or STATE_WORDS.get(state, ""))
        self.status.content = f'<div class="tv-live tv-live-{state}">{body}</div>'

    def _draw(self, stale: bool = False) -> None:
        """The strip; ``stale``: a newer sweep is on its way (the one shown was made
        with other parameters, or for another one)."""
        sw = self.sweep
        if sw is not None and sw.name != self.swept:
            sw = self.sweep = None  # another parameter is being swept
        current = float(getattr(self.s.params, sw.name)) if sw is not None else None
        plots.apply(self.strip, plots.sweep_plot(sw, current, PARAM_LABELS))
        name = html.escape(PARAM_LABELS.get(self.swept, self.swept))
        if sw is None:
            title = (
                f"<b>Decision vs {name}</b>: sweeping…"
                if stale
                else ("<b>Decision vs parameter</b>: drawn after the first re-optimization")
            )
        else:
            old = {k: v for k, v in self._swept_with.items() if k != sw.name}
            now = {k: v for k, v in self.s.changes.items() if k != sw.name}
            title = f"<b>Decision vs {name}</b>: one warm run per value"
            if old != now or stale:
                title += (
                    ' <span class="tv-warn">made with the previous parameters; updating…</span>'
                )
        self.title.content = f'<div class="tv-plot-legend">{title}</div>'
        self.legend.content = f'<div class="tv-plot-legend">{plots.sweep_legend(sw)}</div>'

"""The Closed loop tab (left): replay the scenario with a planner that replans
every tick against its predictions of the opponents (``trajeval_viz.replay``),
in the background with its progress and a cancel; then the executed track is a
shown track, the scene draws the tick in force (its plan, the predictions and
the real future), and two plots show the decision and the prediction error
over the ticks, with the flips named and a button to jump to each."""

from __future__ import annotations

import html
import time
from dataclasses import replace

import trajeval_viz as tv
from trajeval_viz.closed_loop.loop import check_tick

from .. import plots, replay_plots
from ..events import CompareStale, FocusWorst, GoToTime
from ..fmt import changes_text, comfort_words, interaction, seconds, short_id
from ..replays import ASSUMED, PREDICTIONS, flips, focus_points, tick_at, track_name
from ..worker import Run
from . import Panel, RunHooks

STRIP_HEIGHT, ERROR_HEIGHT = 108, 90  # px, for a 900 px tall window
TALL = (1000, 60, 40)  # from this window height (px), the plots grow by these (px)
ASSUMED_WORDS = f"assumes {ASSUMED}"
MAX_JUMPS = 6  # flip buttons (the strip marks every flip)
IDLE_TEXT = (
    "Replay the ego's drive with a planner that replans every tick against its predictions "
    f"of the opponents (press Replay); it {ASSUMED_WORDS}."
)


class Superseded(Exception):
    """A newer Replay press or Cancel: stop this replay."""


COMPARED = (("closed_loop", "closed loop"), ("oracle", "open-loop<br>optimum"), ("log", "log"))


def summary_html(rp: tv.Replay) -> str:
    """The core's summary of the replay and its comparison with the open-loop
    optimum (``Replay.oracle``: full knowledge of the log, planned once) and the
    logged track: one column per track, one row per measure (six columns of
    measures did not fit the tab's width at 1400 px: 'goes first' was cut off)."""
    cmp = rp.comparison()
    cols = [cmp[key] for key, _ in COMPARED]
    samples = "" if rp.scenario.params.continuous else "<br>(samples)"
    measures = (
        ("arrival", lambda c: seconds(c["arrival"]) if c["arrival"] is not None else "not reached"),
        ("max Int", lambda c: interaction(c["max_int"])),
        ("Q", lambda c: f"{c['q']:.4g}"),
        (f"contact{samples}", lambda c: "yes" if c["contact"] else "no"),
        ("goes first", lambda c: html.escape(short_id(c["first"])) if c["first"] else "–"),
    )
    head = "".join(f"<td class='k'>{label}</td>" for _, label in COMPARED)
    rows = "".join(
        f"<tr><td class='k'>{name}</td>"
        + "".join(f"<td class='v' style='white-space:nowrap'>{cell(c)}</td>" for c in cols)
        + "</tr>"
        for name, cell in measures
    )
    return (
        f'<div class="tv-explain">{html.escape(rp.describe())}</div>'
        f"<table class='tv-metrics tv-compared'><tr><td class='k'></td>{head}</tr>{rows}</table>"
    )


def touches(rp: tv.Replay) -> bool:
    """Whether the executed track's zones overlap a logged opponent's: at a sample,
    between them (the continuous check), or by the exact zones where the method's
    sampled value keeps them apart. A replay done on such a track is not shown as
    a success."""
    return bool(rp.comparison()["closed_loop"]["contact"]) or exact_overlap(rp) is not None


def exact_overlap(rp: tv.Replay) -> tuple[float, float] | None:
    """(m², s) of the exact zones' worst overlap where the method's sampled value
    disagrees with it (:attr:`PairResult.methods_disagree`), else None."""
    worst = rp.evaluation.worst
    if worst is None or not worst.methods_disagree:
        return None
    value, t = worst.exact_max
    return (value, t) if value > 0 else None


def verdict(rp: tv.Replay) -> str:
    """The outcome beside the open-loop optimum's, from ``Replay.comparison()``:
    'arrived at t = 13.60 s (open-loop optimum, whole log known: 11.10 s); no
    contact at the samples' (where it was checked: only a no is qualified)."""
    c = rp.comparison()
    loop, best = c["closed_loop"], c["oracle"]
    at = seconds(best["arrival"]) if best["arrival"] is not None else "does not arrive"
    words = (
        f"arrived at t = {seconds(loop['arrival'])}"
        if loop["arrival"] is not None
        else f"{rp.shortfall:.1f} m short of its goal"
    )
    checked = "" if loop["continuous"] else " at the samples"
    contact = contact_words(rp) if loop["contact"] else f"no contact{checked}"
    exact = None if loop["contact"] else exact_overlap(rp)
    if exact is not None:  # the sampled D misses an exact overlap (the Summary says so too)
        contact += (
            f" by the {rp.scenario.params.method} method (the exact zones overlap by "
            f"{interaction(exact[0])} at t = {seconds(exact[1])})"
        )
    return f"{words} (open-loop optimum, whole log known: {at}); {contact}"


def contact_words(rp: tv.Replay) -> str:
    """The executed track's contact in short, from its evaluation: with whom, how
    deep and when ('contact: overlaps 2 by 15.78 m² at t = 16.30 s'), and when
    the zones already overlap at its first sample, that no plan caused it ('...,
    there from the logged start'); 'contact between the samples' without an
    overlap at one."""
    ev = rp.evaluation
    worst = ev.worst
    if worst is None or worst.max_int < 0:
        return "contact between the samples"
    words = (
        f"contact: overlaps {html.escape(short_id(worst.other))} by "
        f"{interaction(worst.max_int)} at t = {seconds(worst.t_max_int)}"
    )
    if worst.t.size and worst.t[0] <= ev.t[0] + 1e-9 and worst.int[0] > 0:
        words += ", there from the logged start"
    return words


class ClosedLoopPanel(RunHooks, Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        self._models = {words: model for model, (_, words) in PREDICTIONS.items()}
        self.model = gui.add_dropdown(
            "Prediction",
            tuple(self._models),
            hint="how the planner predicts each opponent at a tick; the oracle prediction "
            "reads the log's future",
        )
        self.tick = gui.add_number(
            "Tick (s)", 0.5, min=0.01, max=60.0, step=0.1, hint="seconds between two plans"
        )
        self.run_btn = gui.add_button("Replay", icon="player-play", color="blue")
        self.cancel_btn = gui.add_button("Cancel", icon="player-stop", visible=False)
        self.status = gui.add_html("")
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=False)
        with gui.add_folder("Summary: loop vs open-loop optimum and log", expand_by_default=False):
            self.summary = gui.add_html("")
        self.now = gui.add_html("")
        self.strip = gui.add_uplot(
            **replay_plots.decision_strip(None, 0.0, {}), height=STRIP_HEIGHT
        )
        self.strip_legend = gui.add_html("")
        self.jump = gui.add_button_group("Jump to flip", ("–",))
        self.errors = gui.add_uplot(**replay_plots.error_plot(None, 0.0, {}), height=ERROR_HEIGHT)
        self.error_legend = gui.add_html("")
        self.replay: tv.Replay | None = None  # the one the plots show (the shown track's)
        self._jumps: dict[str, tv.Tick] = {}
        self._tick: tv.Tick | None = None  # the tick in force whose words are shown
        self._bases: tuple = ()  # the plots' data without their cursors
        self._request: tuple[str, float] = ("cv", 0.5)  # the prediction and tick asked for
        self._last = ""  # why the last replay failed or where it was cancelled (HTML)
        self.run = Run(
            self._run,
            (self.status, self.progress, self.run_btn, self.cancel_btn),
            bar_in=("running", "cancelled"),
        )
        self.worker = self.run.worker
        g = app.guarded
        self.run_btn.on_click(g(self.on_run))
        self.cancel_btn.on_click(g(self.on_cancel))
        self.jump.on_click(g(self._on_jump))
        self.model.on_update(g(self._on_control))
        self.tick.on_update(g(self._on_control))
        self.run.show("idle", IDLE_TEXT)

    # --- hooks ---------------------------------------------------------------

    def sync(self) -> None:
        """A new scenario or ego: a replay running for the old one is dropped."""
        if self.state == "running" and not self.s.replays:
            self.on_cancel(None)

    def refresh(self) -> None:
        """A new evaluation: the shown closed loop's plots, flips and state."""
        s = self.s
        self.replay = s.replays.get(s.shown)
        rp = self.replay
        self.strip_legend.content = (
            f'<div class="tv-plot-legend">{replay_plots.strip_legend(rp, s.colors)}</div>'
        )
        self.summary.content = summary_html(rp) if rp is not None else ""
        stale = s.stale_replay(s.shown) if rp is not None else {}
        if stale:  # its numbers are the replay's; the Readout's are re-scored
            self.summary.content = (
                '<div class="tv-warn">⚠ As replayed, under its own parameters ('
                + html.escape(changes_text(stale))
                + " since): the Readout re-scores the executed track under the current ones."
                "</div>" + self.summary.content
            )
        named = flips(rp) if rp is not None else []
        wordy = len(named) == 1  # room for the words on the button
        self._jumps = {
            f"{tk.t:.1f} s → {words.split(' → ')[-1]}" if wordy else f"{tk.t:.1f} s": tk
            for tk, words in named[:MAX_JUMPS]
        }
        self.jump.options = tuple(self._jumps) or ("–",)
        self.jump.visible = bool(self._jumps)
        if self.state != "running":
            self._show_shown()
        self.refresh_time(full=True)

    def refresh_time(self, full: bool = False) -> None:
        """What depends on the time: the plots' cursors, and the tick in force
        (its words only when it changes)."""
        s, rp = self.s, self.replay
        if full:
            self._bases = (
                replay_plots.strip_base(rp, s.colors),
                replay_plots.error_base(rp, s.colors),
            )
            plots.apply(
                self.strip, replay_plots.decision_strip(rp, s.time, s.colors, self._bases[0])
            )
            plots.apply(self.errors, replay_plots.error_plot(rp, s.time, s.colors, self._bases[1]))
        else:
            self.strip.data = replay_plots.with_now(self._bases[0], s.time)
            self.errors.data = replay_plots.with_now(self._bases[1], s.time)
        tk = tick_at(rp, s.time) if rp is not None else None
        if not full and tk is self._tick:
            return
        self._tick = tk
        self.error_legend.content = (
            f'<div class="tv-plot-legend">{replay_plots.error_legend(rp, s.time, s.colors)}</div>'
        )
        if tk is None:
            self.now.content = ""
            return
        arrival = (
            f", its plan arrives at {seconds(tk.arrival)}"
            if tk.arrival is not None
            else f", its plan stops {tk.optimization.shortfall:.1f} m short of its goal at "
            f"t = {tk.plan.t[-1]:.1f} s (the horizon)"
        )
        self.now.content = (
            f'<div class="tv-explain"><b>Tick in force:</b> t = {tk.t:.1f} s ({tk.index + 1} of '
            f"{len(rp.ticks)}){arrival}<br>"
            f'<span class="tv-decision"><b>Decided vs its predictions</b> (durations from '
            f"the tick, t = on the scenario's clock): {html.escape(tk.decision.sentence())}"
            "</span></div>"
        )

    def fit_height(self, window_px: int) -> None:
        grow = window_px >= TALL[0]
        self.strip.height = STRIP_HEIGHT + (TALL[1] if grow else 0)
        self.errors.height = ERROR_HEIGHT + (TALL[2] if grow else 0)

    # --- state ---------------------------------------------------------------

    def _show_shown(self) -> None:
        """The state when no replay runs: what is shown (the core's summary of
        it), and whether it is stale."""
        s, rp = self.s, self.replay
        if rp is None:
            if self.state in ("done", "unsafe"):
                names = ", ".join(s.replays) or "none"
                self.run.show("idle", f"no closed loop is shown (replayed: {html.escape(names)}).")
            return
        model, tick = self._controls()
        n = len(rp.flips())
        facts = (  # the seed is on the Readout's state line
            f"{len(rp.ticks)} ticks in {rp.wall_time_s:.1f} s, {n} flip{'s' if n != 1 else ''}; "
            + verdict(rp)
        )
        comfort = comfort_words(rp.evaluation)
        if comfort:  # its jerks, not its travel time, make its Q
            facts += f"; jerks beyond τ: {comfort}"
        stale = s.stale_replay(s.shown)
        if stale:
            facts += (
                '<br><span class="tv-warn">⚠ Stale: the parameters changed since this replay ('
                + html.escape(changes_text(stale))
                + "): its executed track is re-scored, not replayed; press Replay.</span>"
            )
        elif (model, tick) != (rp.prediction, rp.tick):
            facts += (
                f'<br><span class="tv-warn">The controls ask for '
                f"{html.escape(track_name(model, tick))}: press Replay.</span>"
            )
        self.run.show("unsafe" if touches(rp) or comfort else "done", facts + self._refused())

    def _controls(self) -> tuple[str, float]:
        return self._models[self.model.value], float(self.tick.value)

    def _refused(self) -> str:
        """Why the tick asked for would be refused ('' if it would not), as a warning."""
        p = self.s.params
        why = check_tick(float(self.tick.value), p.dt, p.horizon)
        return f'<br><span class="tv-warn">⚠ {html.escape(why)}.</span>' if why else ""

    def _on_control(self, _event) -> None:
        """A prediction or tick chosen: said at once (what Replay will run, a
        refused tick), not at the next redraw. A running replay keeps its own."""
        if self.state == "running":
            return
        if self.replay is not None:
            self._show_shown()
            return
        model, tick = self._controls()
        last = ""  # a failed or cancelled replay is history now, said as such
        if self.state in ("failed", "cancelled"):
            last = (
                f'<br><span class="tv-muted">The last replay {self.state}'
                + (f": {self._last}" if self._last else "")
                + "</span>"
            )
        self.run.show(
            "idle",
            f"Replay will run {html.escape(track_name(model, tick))}; it {ASSUMED_WORDS}."
            + self._refused()
            + last,
        )

    # --- running -------------------------------------------------------------

    def on_run(self, _event) -> None:
        model, tick = self._controls()
        self._request = (model, tick)
        self.progress.value = 0.0
        self.run.show("running", f"{html.escape(track_name(model, tick))}: starting…")
        self.run.start()

    def on_cancel(self, _event) -> None:
        self.run.cancel()

    def _run(self, generation: int) -> None:
        model, tick = self._request
        s = self.s
        with s.lock:
            scenario, changes = replace(s.scenario, ego=s.ego), dict(s.changes)
        name = track_name(model, tick)
        start = time.perf_counter()
        most = int(s.params.horizon / tick + 1e-9) + 1 if tick > 0 else 1  # ticks at most
        done = [0]

        def check() -> None:  # between steps: give way to the UI, stop if superseded
            self.app.yield_to_ui()
            if self.run.superseded(generation):
                raise Superseded

        def progress(tk: tv.Tick) -> None:
            check()
            done[0] = tk.index + 1
            self.progress.value = min(100.0 * done[0] / most, 100.0)
            self.run.show(
                "running",
                f"{html.escape(name)}: tick {done[0]} of at most {most} planned "
                f"(t = {tk.t:.1f} s: {html.escape(tk.decision.sentence())}) · "
                f"{time.perf_counter() - start:.1f} s elapsed",
            )

        try:
            rp = tv.replay(scenario, tick, model, callback=progress, **changes)
            self.run.show(
                "running", f"{html.escape(name)}: comparing with the open-loop optimum and the log…"
            )
            rp.comparison()  # the open-loop optimization, here rather than in a handler
            for tk in rp.ticks:  # what the scene draws of each tick, once
                check()
                self.app.scene.tick_drawing(s, tk)
        except Superseded:
            self._stopped(generation, name, done[0], time.perf_counter() - start)
            return
        except (tv.ScenarioError, ValueError) as err:
            self._last = f"cannot replay: {html.escape(str(err))}"
            self.run.show("failed", self._last)
            return
        with s.lock:
            if self.run.superseded(generation) or s.ego != scenario.ego:
                self._stopped(generation, name, done[0], time.perf_counter() - start)
                return
            s.add_replay(name, rp)
        self.progress.value = 100.0
        self.run.state = "done"
        self.app.redraw()
        self._go_to_action(rp)
        self.app.events.publish(CompareStale())

    def _go_to_action(self, rp: tv.Replay) -> None:
        """After a replay, the time to its first change of mind (the camera on the
        ego, the opponent it concerns and the plan), else to its worst moment; a
        camera that follows the ego keeps following it (as Jump to flip does)."""
        named = flips(rp)
        if named:
            tk = named[0][0]
            self.app.events.publish(GoToTime(tk.t))
            if not self.app.shared.following:
                self.app.frame_all_clients(tk.t, tk.decision.other, focus_points(tk))
        else:  # no change of mind: the executed track's worst moment
            self.app.events.publish(FocusWorst())

    def _stopped(self, generation: int, name: str, ticks: int, elapsed: float) -> None:
        """Say a run stopped by Cancel (one superseded by a newer run says nothing:
        that run's state replaces it), wherever it was: ticking, comparing or drawing."""
        if self.run.was_cancelled(generation):
            self._last = (
                f"{html.escape(name)} stopped after {ticks} ticks ({elapsed:.1f} s): "
                "nothing shown (a closed loop is the whole drive)"
            )
            self.run.show("cancelled", self._last)

    def _on_jump(self, _event) -> None:
        """To a flip: its tick's time, the camera on the ego, the opponent and the
        relevant part of the tick's plan and prediction (:func:`focus_points`)."""
        tk = self._jumps.get(self.jump.value)
        if tk is not None:
            self.app.events.publish(GoToTime(tk.t))
            if not self.app.shared.following:
                self.app.frame_all_clients(tk.t, tk.decision.other, focus_points(tk))

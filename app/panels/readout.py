"""The Readout tab (right): which track is shown, the time, the metrics, the
explanation with its named moments, and the Int(t), TTC(t) and jerk plots."""

from __future__ import annotations

import html
import re
import sys
import threading
import time
import traceback

import numpy as np

from trajeval_viz.palette import hex_color

from .. import camera, plots
from ..events import FocusWorst, GoToTime
from ..fmt import (
    changes_text,
    decimals,
    id_html,
    interaction,
    num,
    nums,
    param_text,
    seconds,
    short_id,
    short_seconds,
    unbroken_times,
)
from ..replays import assumptions
from ..scene import track_color
from ..session import OPTIMIZED
from ..worker import LatestWins
from . import Panel
from .style import CSS

PLAY = ("◀ Step", "▶ Play", "❚❚ Pause", "Step ▶")
FOCUS, FRAME_ALL, FOLLOW_OFF, FOLLOW_ON = "Focus worst", "Frame all", "Follow ego", "✓ Following"
INT_HEIGHT, TTC_HEIGHT, JERK_HEIGHT = 108, 66, 88  # px, the plots when there is room
TALL = (1000, 74, 36, 42)  # from this window height (px), the plots grow by these (px)
HEIGHTS = (INT_HEIGHT, TTC_HEIGHT, JERK_HEIGHT)
MIN_HEIGHTS = (56, 44, 58)  # px, Int(t), TTC(t) and jerks: still two value labels each
# The panel's height (px) is the window's, less CHROME (its title bar and tabs, its
# padding, the shown-track, time, playback and camera rows, the gaps between blocks
# and the plots' frames); the text above and between the plots takes the rest but
# what the plots get: its lines, estimated from the characters a line holds
# (measured in Chromium at 1400x900: the panel is 480 px wide at every size)
CHROME = 262  # (10 px of it a margin for the estimate's error)
CHARS_PER_LINE, STATE_LINE, STATE_PAD = 78, 17, 6  # the state box (13 px type)
EXPLAIN_CHARS, TEXT_LINE = 84, 16.25  # the metrics and explain text (12.5 px type)
LEGEND_CHARS, LEGEND_LINE = 64, 15.5  # a plot legend (smaller type, colour swatches)
VALUE_CHARS = 54  # a metric's value cell: a longer value wraps, one line a row more
CHARS_PER_ROW, BUTTON_CHARS, ROW_PX = 74, 4, 27  # a row of Jump buttons, and its px
MOMENT_ORDER = (
    "first_overlap",
    "first_contact",
    "worst_int",
    "closest_gap",
    "peak_j_long",
    "peak_j_lat",
    "min_ttc",
    "pet",
)


def text_lines(markup: str) -> list[str]:
    """The words of an HTML block, one string per line break it has."""
    return [html.unescape(re.sub(r"<[^>]+>", "", part)) for part in re.split(r"<br\s*/?>", markup)]


def value_texts(table: str) -> list[str]:
    """The words of each value cell of a metrics table."""
    cells = re.findall(r'<td class="v">(.*?)</td>', table, flags=re.S)
    return [html.unescape(re.sub(r"<[^>]+>", "", c)) for c in cells]


def replay_note(s) -> tuple[str, str]:
    """For the Readout's state line when a closed loop is shown: which run (seed,
    ticks, assumptions) and a warning when the parameters changed since."""
    rp = s.replays[s.shown]
    run = f' (seed {rp.seed}; <span class="tv-muted">{html.escape(assumptions(rp))}</span>)'

    stale = s.stale_replay(s.shown)
    warning = (
        '<br><span class="tv-warn">⚠ replayed under other parameters ('
        + html.escape(changes_text(stale))
        + "): re-scored, not replayed</span>"
        if stale
        else ""
    )
    return run, warning


class ReadoutPanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui, ev = self.gui, self.s.evaluation
        self.state = gui.add_html("")
        self.track = gui.add_dropdown(
            "Shown track", ("original",), hint="the ego track the readout and plots show"
        )
        self.slider = gui.add_slider("Time (s)", 0.0, 1.0, 0.1, 0.0)
        self.playback = gui.add_button_group("Playback", PLAY)
        self.camera = gui.add_button_group("Camera", (FOCUS, FRAME_ALL, FOLLOW_OFF))
        self.metrics = gui.add_html("")
        self.explain = gui.add_html("")
        self.jump = gui.add_button_group("Jump to", ("–",))
        self.int_plot = gui.add_uplot(
            **plots.int_plot(ev, 0.0, self.s.colors), height=INT_HEIGHT, title=None
        )
        self.ttc_plot = gui.add_uplot(  # stacked under Int(t): one time axis, one legend
            **plots.ttc_plot(ev, 0.0, self.s.colors), height=TTC_HEIGHT, title=None
        )
        self.int_legend = gui.add_html("")
        self.jerk_plot = gui.add_uplot(**plots.jerk_plot(ev, 0.0), height=JERK_HEIGHT)
        self.jerk_legend = gui.add_html("")
        self._window_px = 900
        self._drawn_for: list[int] = []  # the full heights the plots were last fitted to
        self._text_px = 0.0  # the text's height (px) the plots were last fitted to
        self.playing = False
        self._jumps: dict = {}
        self._other_method = "exact"
        self._other_worst = None
        self._state = ("", "")
        self.alternative = LatestWins(
            self._compute_alternative,
            lambda err: app.notify("Error", f"{type(err).__name__}: {err}", "red"),
        )
        g = app.guarded
        self.track.on_update(g(self._on_track))
        self.slider.on_update(g(self._on_time))
        self.playback.on_click(g(self._on_playback))
        self.camera.on_click(g(self._on_camera))
        self.jump.on_click(g(self._on_jump))
        app.events.subscribe(GoToTime, lambda event: self.go_to(event.t))
        app.events.subscribe(FocusWorst, lambda _event: self.focus_worst())

    @property
    def following(self) -> bool:
        """Whether the camera follows the ego (the app's shared state)."""
        return self.app.shared.following

    # --- hooks -----------------------------------------------------------------

    def sync(self) -> None:
        s = self.s
        t = s.evaluation.t
        self.track.options = tuple(s.track_names())
        self.track.value = s.shown
        # the ends on the 0.01 s grid times are shown on (a track's last sample may sit
        # at 9.00004 s); the slider snaps to the nearest sample
        self.slider.min, self.slider.max = round(float(t[0]), 2), round(float(t[-1]), 2)
        self.slider.step = float(np.round(np.median(np.diff(t)), 6)) if t.size > 1 else 0.1
        self.slider.precision = decimals(t)  # its box writes 4.25 as 4.25, not 4.3
        self.slider.value = float(np.clip(round(s.time, 6), self.slider.min, self.slider.max))

    def refresh(self) -> None:
        s, ev = self.s, self.s.evaluation
        self._other_worst = None
        self.alternative.request()
        order = {k: i for i, k in enumerate(MOMENT_ORDER)}  # fixed slots, not time order
        moments = sorted(s.moments, key=lambda m: order.get(m.key, len(order)))
        # 'min TTC at 3.25 s': a time, not the TTC (in s too) the TTC legend gives
        at = {"min_ttc": " at", "pet": " at"}
        self._jumps = {f"{m.label}{at.get(m.key, '')} {short_seconds(m.t)}": m for m in moments}
        self.jump.options = tuple(self._jumps) or ("–",)
        self._state = self._state_parts()
        warning = "".join(
            f'<br><span class="tv-warn">⚠ {html.escape(w)}</span>'
            for w in (s.contact_warning, s.noise_warning)
            if w
        )
        self.explain.content = (
            f'<div class="tv-explain"><b>Explain.</b> {html.escape(ev.explain())}{warning}</div>'
        )
        self.refresh_time(full=True)
        self.fit_height()

    def _draw_plots(self) -> None:
        """Int(t), TTC(t) and the jerks of the evaluation, their value labels chosen
        for the plots' heights."""
        s, ev = self.s, self.s.evaluation
        h = self.int_plot.height, self.ttc_plot.height, self.jerk_plot.height
        plots.apply(self.int_plot, plots.int_plot(ev, s.time, s.colors, s.moments, h[0]))
        plots.apply(self.ttc_plot, plots.ttc_plot(ev, s.time, s.colors, s.moments, h[1]))
        plots.apply(self.jerk_plot, plots.jerk_plot(ev, s.time, s.moments, h[2]))

    def refresh_time(self, full: bool = False) -> None:
        """What depends on the current time: state line, metrics, cursors, legends."""
        s, ev = self.s, self.s.evaluation
        head, tail = self._state
        now = f"t = {seconds(s.time)}".replace(" ", "&nbsp;")  # never 't = 9.10' then 's'
        self.state.content = f"{CSS}{head}<b>{now}</b>{tail}"
        self.metrics.content = self._metrics_html()
        if not full:
            self.int_plot.data = plots.int_plot(ev, s.time, s.colors, s.moments)["data"]
            self.ttc_plot.data = plots.ttc_plot(ev, s.time, s.colors, s.moments)["data"]
            self.jerk_plot.data = plots.jerk_plot(ev, s.time, s.moments)["data"]
        self.int_legend.content = (
            f'<div class="tv-plot-legend">Int {plots.int_legend(ev, s.time, s.colors)}<br>'
            f"{plots.ttc_legend(ev, s.time, s.colors)}</div>"
        )
        self.jerk_legend.content = (
            f'<div class="tv-plot-legend">{plots.jerk_legend(ev, s.time)}</div>'
        )
        if not full and self.text_px() != self._text_px:  # e.g. a row for a selected agent
            self.fit_height()

    def start(self) -> None:
        self.alternative.start()
        self._thread = threading.Thread(target=self._playback_loop, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self.playing = False
        self.alternative.stop()
        self._thread.join(timeout=30)

    def fit_height(self, window_px: int | None = None) -> None:
        """The plots' heights from the room the text above and between them leaves
        in a window ``window_px`` tall (None: the last window's): up to HEIGHTS
        (with TALL's growth in a tall window), each giving up the same part of
        its height above MIN_HEIGHTS when the text takes more lines (a
        changed-parameters line, warnings, a second row of Jump buttons), so the
        jerk plot and its legend stay on screen."""
        self._window_px = self._window_px if window_px is None else window_px
        grow = self._window_px >= TALL[0]
        full = [h + (tall if grow else 0) for h, tall in zip(HEIGHTS, TALL[1:], strict=True)]
        self._text_px = self.text_px()
        room = max(self._window_px, 600) - CHROME - self._text_px
        spare = [h - m for h, m in zip(full, MIN_HEIGHTS, strict=True)]
        less = sum(full) - room  # px the plots must give up
        share = min(max(less, 0) / max(sum(spare), 1), 1.0)
        heights = [h - round(share * sp) for h, sp in zip(full, spare, strict=True)]
        plots_ = (self.int_plot, self.ttc_plot, self.jerk_plot)
        if [p.height for p in plots_] != heights or full != self._drawn_for:
            for plot, h in zip(plots_, heights, strict=True):
                plot.height = h
            self._drawn_for = full
        self._draw_plots()

    def text_px(self) -> float:
        """The estimated height (px) of the text blocks above and between the plots:
        state box, metrics, explain text, Jump rows and legends."""
        lines = lambda texts, chars: sum(max(-(-len(t) // chars), 1) for t in texts)  # noqa: E731
        head, tail = self._state
        state = STATE_PAD + STATE_LINE * lines(
            text_lines(f"{head}t = 0.00 s{tail}"), CHARS_PER_LINE
        )
        metrics = lines(value_texts(self.metrics.content), VALUE_CHARS)
        explain = lines(text_lines(self.explain.content), EXPLAIN_CHARS)
        legends = text_lines(self.int_legend.content) + text_lines(self.jerk_legend.content)
        rows, width = 1, 0
        for label in self.jump.options:
            width += len(label) + BUTTON_CHARS
            if width > CHARS_PER_ROW and width > len(label) + BUTTON_CHARS:
                rows, width = rows + 1, len(label) + BUTTON_CHARS
        return (
            state
            + TEXT_LINE * (metrics + explain)
            + LEGEND_LINE * lines(legends, LEGEND_CHARS)
            + ROW_PX * rows
        )

    def _compute_alternative(self) -> None:
        """The other method's max Int, shown beside ours when they differ; computed in
        the background (a second evaluation) and dropped if the session moved on."""
        s = self.s
        ev = s.evaluation
        other = "exact" if ev.params.method != "exact" else "paper"
        worst = s.evaluate_alternative(method=other).worst if ev.worst is not None else None
        if s.evaluation is ev:
            self._other_method, self._other_worst = other, worst
            self.metrics.content = self._metrics_html()

    # --- text ------------------------------------------------------------------

    def _state_parts(self) -> tuple[str, str]:
        """The state line around its time: which scenario, ego, opponents, track (and
        optimization run), changed parameters; built once per evaluation."""
        s, ev = self.s, self.s.evaluation
        color = hex_color(track_color(s.shown))
        n = len(ev.pairs)
        if s.opponents is None:
            opponents = (
                "no opponent" if n == 0 else f"its {n} opponent" if n == 1 else f"all {n} opponents"
            )
        else:
            opponents = ", ".join(id_html(o) for o in s.opponents)
        ego = "the ego" if s.ego == "ego" else f"ego <b>{id_html(s.ego)}</b>"
        opt = s.optimization
        run = ""  # which optimization run: the auto run's note, or seed, particles × iterations
        if opt is not None and s.shown == "optimized":
            run = (
                f" ({html.escape(s.run_note)})"
                if s.run_note.startswith("auto")
                else f" (seed {opt.seed}, {opt.particles}×{opt.iterations_run})"
            )
        changed = s.changed_params()
        params = (  # only what differs from the scenario's own parameters
            '<br><span class="tv-muted">changed: '
            + html.escape(", ".join(param_text(k, v) for k, (_, v) in changed.items()))
            + "</span>"
            if changed
            else ""
        )  # fmt: skip
        stale = s.stale_optimization() if s.shown == "optimized" else {}
        if stale and changed == stale:  # the warning names the same changes, and from what
            params = ""
        warning = (
            '<br><span class="tv-warn">⚠ optimized for other parameters ('
            + html.escape(changes_text(stale))
            + "): re-scored, not re-optimized</span>"
            if stale
            else ""
        )
        if s.shown in s.replays:  # a closed loop: its run, assumptions, staleness
            run, warning = replay_note(s)
        other = s.decision.other if s.decision is not None else None
        # a closed loop's ticks decide against predictions (its tab): say what this one is
        judged = " (vs the logged opponents)" if s.shown in s.replays else ""
        full = f' title="{html.escape(other)}"' if other and short_id(other) != other else ""
        decided = (  # a shortened id in full on hover
            f'<br><span class="tv-decision"{full}><b>Decision{judged}:</b> '
            f"{unbroken_times(html.escape(s.decision.sentence()))}</span>"
            if s.decision is not None and ev.pairs
            else ""
        )
        return (
            f'<div class="tv-state"><b>{id_html(s.scenario.name, 30)}</b> · {ego} vs '
            f"{opponents}<br>showing the "
            f'<span class="tv-badge" style="background:{color}">{html.escape(s.shown)}</span> '
            f"track{run} ({seconds(float(ev.t[0]))}–{seconds(float(ev.t[-1]))}) · ",
            f"{decided}{params}{warning}</div>",
        )

    def _short_words(self) -> str:
        """Beside T_global of a shown optimized plan that stops short of its goal:
        that it is the plan's horizon, not an arrival."""
        s = self.s
        opt = s.optimization
        if s.shown != OPTIMIZED or opt is None or opt.reached_goal:
            return ""
        short = f"(no arrival: {opt.shortfall:.1f} m short of its goal)"
        return f' <span class="tv-warn">{short}</span>'

    def _metrics_html(self) -> str:
        s, ev = self.s, self.s.evaluation
        k, o = s.time_index, ev.objective
        now = [
            (pr.other, float(pr.int[i])) for pr in ev.pairs for i in np.flatnonzero(pr.steps == k)
        ]
        cur = max(now, key=lambda v: v[1]) if now else None
        worst, alt = ev.worst, self._other_worst
        max_int = "–"
        if worst is not None:
            max_int = (
                f"{interaction(worst.max_int)} at {seconds(worst.t_max_int)} "
                f"vs {id_html(worst.other)}"
            )
            if alt is not None and abs(alt.max_int - worst.max_int) > 1e-6:
                when = ""  # its own moment and opponent, where they are not ours
                if abs(alt.t_max_int - worst.t_max_int) > 1e-9:
                    when += f" at {seconds(alt.t_max_int)}"
                if alt.other != worst.other:
                    when += f" vs {id_html(alt.other)}"
                max_int += (
                    f' <span class="tv-muted">({self._other_method}: '
                    f"{interaction(alt.max_int)}{when})</span>"
                )
        rows = [
            ("current Int", f"{interaction(cur[1])} vs {id_html(cur[0])}" if cur else "–"),
            ("max Int", max_int),
            ("C_safe", f"{num(ev.c_safe)} <span class='tv-muted'>= β(max Int)</span>"),
            (
                "max |j_long|, |j_lat|",
                nums([float(np.abs(ev.j_long).max()), float(np.abs(ev.j_lat).max())], "m/s³"),
            ),
            (
                "C_longi, C_lat",
                f"{nums([ev.c_longi, ev.c_lat], 'm/s³', sign=True)} "
                "<span class='tv-muted'>= max |j| − τ, ≤ 0 comfortable</span>",
            ),
            ("T_global", seconds(ev.t_global) + self._short_words()),
            (
                "Q",
                f"<b>{num(ev.q)}</b> <span class='tv-muted'>= "
                f"{' + '.join(o.term_texts(num))}</span>",
            ),
        ]
        selected = self.app.scene.selected
        if selected is not None:
            rows.append(("selected", self._agent_html(selected)))
        body = "".join(f'<tr><td class="k">{a}</td><td class="v">{b}</td></tr>' for a, b in rows)
        return f'<table class="tv-metrics">{body}</table>'

    def _agent_html(self, agent: str) -> str:
        s, ev = self.s, self.s.evaluation
        a = s.shown_scenario().agent(agent)
        k = int(np.argmin(np.abs(a.t - s.time)))
        text = (
            f"{id_html(agent)} ({html.escape(a.type)}, {num(a.length)} × {num(a.width, 'm')}), "
            f"v {num(float(a.speed[k]), 'm/s')}"
        )
        pair = next((p for p in ev.pairs if p.other == agent), None)
        if pair is not None:
            hit = np.flatnonzero(pair.steps == s.time_index)
            if hit.size:
                text += f", Int now {interaction(float(pair.int[hit[0]]))}"
            if pair.max_int is not None:
                text += f", max {interaction(pair.max_int)} at {seconds(pair.t_max_int)}"
        return text

    # --- callbacks -------------------------------------------------------------

    def _on_track(self, _event) -> None:
        if self.track.value == self.s.shown:
            return
        self.s.shown = self.track.value
        self.app.recompute()
        self.app.frame_all_clients()  # the shown ego may be elsewhere now

    def _on_time(self, event) -> None:
        t, typed = self.s.t, float(self.slider.value)
        half = 0.5 * float(self.slider.step)
        if not self.slider.min - half <= typed <= self.slider.max + half:  # typed in its box
            with self.app.muted():
                self.slider.value = self.s.time
            self.app.notify(
                "Value refused",
                f"Time: {typed:g} s is outside the shown track's {seconds(float(t[0]))}–"
                f"{seconds(float(t[-1]))} (kept {seconds(self.s.time)})",
                "red",
                getattr(event, "client", None),
            )
            return
        self.s.time_index = int(np.argmin(np.abs(t - typed)))
        self.app.refresh_time()

    def step(self, delta: int) -> None:
        k = int(np.clip(self.s.time_index + delta, 0, self.s.t.size - 1))
        self.slider.value = float(self.s.t[k])

    def go_to(self, t: float) -> None:
        """Move the time to ``t`` (s), snapped to the shown track's steps."""
        k = int(np.argmin(np.abs(self.s.t - t)))
        self.slider.value = float(self.s.t[k])

    def _on_playback(self, _event) -> None:
        choice = self.playback.value
        if choice == PLAY[0]:
            self.step(-1)
        elif choice == PLAY[3]:
            self.step(+1)
        else:
            self.playing = choice == PLAY[1]

    def focus_worst(self) -> None:
        """Jump to the worst moment and frame the ego and the worst opponent there; a
        camera that follows the ego keeps following it (only the time moves)."""
        worst = self.s.evaluation.worst
        if worst is None:
            return
        self.go_to(worst.t_max_int)
        if not self.following:
            self.app.frame_all_clients(worst.t_max_int)

    def _on_camera(self, _event) -> None:
        choice = self.camera.value
        if choice == FOCUS:
            self.set_following(False)
            self.focus_worst()
        elif choice == FRAME_ALL:
            self.set_following(False)  # the camera leaves the ego
            sc = self.s.shown_scenario()
            xy = np.concatenate([np.stack((a.x, a.y), -1) for a in sc.agents])
            for c in self.app.clients:
                camera.frame(c, xy.min(axis=0), xy.max(axis=0))
            self.app.scene.place_labels()  # for the new zoom
        else:
            self.set_following(choice == FOLLOW_OFF)

    def set_following(self, on: bool) -> None:
        """Follow the ego at a close zoom (FOLLOW_HALF around it), or stop following."""
        self.app.shared.following = on
        self.camera.options = (FOCUS, FRAME_ALL, FOLLOW_ON if on else FOLLOW_OFF)
        pose = self.app.scene.positions.get(self.s.ego)
        if on and pose is not None:
            for c in self.app.clients:
                camera.around(c, pose[0], pose[1])
            self.app.scene.place_labels()

    def _on_jump(self, _event) -> None:
        """To a named moment: its time, and the camera on the ego and whom it involves."""
        m = self._jumps.get(self.jump.value)
        if m is not None:
            self.go_to(m.t)
            if not self.following:
                self.app.frame_all_clients(m.t, m.other)

    def _playback_loop(self) -> None:
        while not self.app.closed.is_set():
            t = self.s.t
            dt = float(np.median(np.diff(t))) if t.size > 1 else 0.1
            time.sleep(max(dt / self.app.shared.speed, 0.03))
            if not self.playing:
                continue
            try:
                if self.s.time_index >= self.s.t.size - 1:
                    self.playing = False
                else:
                    self.step(+1)
            except Exception:  # noqa: BLE001 - playback must not die
                traceback.print_exc(file=sys.stderr)
                self.playing = False

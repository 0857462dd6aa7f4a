"""The Compare tab (right): every ego track there is (original, optimized, the
scenario's candidates, uploaded planner outputs) in one table and in v(t),
max Int(t), j_long(t) and j_lat(t), re-evaluated in the background after each
parameter change."""

from __future__ import annotations

import html
from pathlib import Path

import trajeval_viz as tv

from .. import plots
from ..events import CompareStale
from ..fmt import interaction, num, seconds
from ..session import OPTIMIZED
from ..uploads import save_upload
from ..worker import LatestWins
from . import Panel

PLOT_HEIGHT = 130  # px


class ComparePanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        self.table = gui.add_html("")
        self.legend = gui.add_html("")
        specs = plots.compare_plots(plots.compare_lines({"-": self.s.evaluation}), 0.0)
        self.plots = {k: gui.add_uplot(**v, height=PLOT_HEIGHT) for k, v in specs.items()}
        self.upload_track = gui.add_upload_button(
            "Add planner output (ego track)",
            icon="upload",
            hint="a scenario file whose ego track is compared against this scenario's opponents",
        )
        self.upload_track.on_upload(app.guarded(self._on_upload_track))
        self._lines: dict[str, tuple] = {}
        self.worker = LatestWins(
            self.update,
            lambda err: app.notify("Compare failed", f"{type(err).__name__}: {err}", "red"),
        )
        app.events.subscribe(CompareStale, self._on_stale)

    def sync(self) -> None:
        self.update()

    def start(self) -> None:
        self.worker.start()

    def stop(self) -> None:
        self.worker.stop()

    def _on_stale(self, event: CompareStale) -> None:
        """Re-evaluate now (on the publisher's thread) or in the background."""
        if event.now:
            self.update()
        else:
            self.worker.request()

    def update(self) -> None:
        """Re-evaluate every compared track and redraw the table and plots."""
        evals = self.s.candidates()
        self._lines = plots.compare_lines(evals)
        styles = plots.track_styles(list(evals))
        key = {n: plots.swatch(c, html.escape(n), d is not None) for n, (c, d) in styles.items()}
        opt = self.s.optimization
        short = OPTIMIZED if opt is not None and not opt.reached_goal else None
        rows = "".join(
            f"<tr><td class='k'>{key[name]}</td>"
            f"<td class='v'>{seconds(e.t_global)}{'*' if name == short else ''}</td>"
            f"<td class='v'>{interaction(e.worst.max_int) if e.worst else '–'}</td>"
            f"<td class='v'>{num(e.c_longi, sign=True)} / {num(e.c_lat, sign=True)}</td>"
            f"<td class='v'>{num(e.q)}</td></tr>"
            for name, e in evals.items()
        )
        self.table.content = (
            "<table class='tv-metrics'><tr><td class='k'>track</td><td class='k'>T_global</td>"
            "<td class='k'>max Int</td><td class='k'>C_longi / C_lat (m/s³)</td>"
            f"<td class='k'>Q</td></tr>{rows}</table>"
        )
        note = (  # a T_global that is a horizon, not an arrival
            f"<br>* no arrival: the {OPTIMIZED} plan stops {opt.shortfall:.1f} m short of its "
            "goal; its T_global is its horizon"
            if short
            else ""
        )
        self.legend.content = (
            f"<div class='tv-plot-legend'>colour = track: {plots.compare_legend(list(evals))}"
            f"{note}</div>"
        )
        for key, spec in plots.compare_plots(self._lines, self.s.time).items():
            plots.apply(self.plots[key], spec)

    def move_cursor(self) -> None:
        """The time cursor of the compare plots to the current time (data only)."""
        if self._lines:
            for key, (_, t, ys, _) in self._lines.items():
                self.plots[key].data = plots.with_cursor(t, ys, self.s.time)

    def _on_upload_track(self, event) -> None:
        path = save_upload(event, Path(self.app.tmp.name) / "tracks")
        sc = tv.load_scenario(path)
        key, warning = self.s.add_upload(path.stem, sc)
        self.update()
        if warning:
            self.app.notify(f"Candidate {key} added, but", warning, "yellow", event.client)
        else:
            self.app.notify("Candidate added", f"{key}: ego track {sc.ego}", "green", event.client)

"""The Scenario tab (left): bundled and uploaded scenarios, the ego, the
opponents, playback speed and the scene's layers; and the legend of the scene's
colours, shown above the tabs."""

from __future__ import annotations

import html
import sys
import traceback
from pathlib import Path

import trajeval_viz as tv
from trajeval_viz.palette import EGO, GAP, OPPONENTS, OPTIMIZED, OVERLAP, hex_color, tint

from .. import plots
from ..fmt import interaction, short_id
from ..scene import EXACT_GAP, FIRST_OVERLAP, GHOST_TINT, LAYERS, PREDICTION_ERROR, WORST_RING
from ..session import bundled_scenarios
from ..uploads import UPLOAD_HINT, save_upload
from ..uploads import UPLOAD_SUFFIX as UPLOAD_SUFFIX  # re-exported: the endings offered
from . import Panel

SPEEDS = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0, "4x": 4.0}
ALL = "all opponents"
LAYER_LABELS = {
    "map": "Map",
    "trajectories": "Tracks",
    "closed_loop": "Closed loop: the tick's plan, predictions",
    "zones": "Safety zones",
    "ghosts": "Zones ahead (ego, worst; 0.5 s apart)",
    "polygons": "Overlap polygons",
    "gaps": "Gap segments (N_v–N_o)",
    "labels": "Labels, headings, marks",
}


def scene_legend() -> str:
    """What every colour and line style of the scene means."""
    fill = f'<span class="tv-fill" style="background:{hex_color(tint(OVERLAP, 0.4))}"></span>'
    swatches = "".join(  # all of them, narrow: each colour the scene draws is named here
        f'<span class="tv-fill" style="background:{hex_color(c)};width:9px;margin-right:1px">'
        "</span>"
        for c in OPPONENTS
    )
    keys = [
        plots.swatch(EGO, "ego: zone, box, track"),
        plots.swatch(OPTIMIZED, "optimized: track, box"),
        f'<span class="tv-key" title="one colour per opponent, the nearest first; they repeat '
        f'from the {len(OPPONENTS) + 1}th on (dashed in the plots)">{swatches} opponents</span>',
        plots.swatch(tint(EGO, GHOST_TINT), "track not shown"),
        plots.swatch(OVERLAP, "zone overlapping ego's"),
        f'<span class="tv-key">{fill}overlap area A</span>',
        plots.swatch(GAP, "gap D", title="the gap segment N_v–N_o of the Int method")
        + plots.swatch(
            EXACT_GAP,
            "exact gap",
            title="drawn beside D where the method's value is off the exact one by more "
            "than 2× or in sign",
        ),
        plots.swatch(WORST_RING, "ring: worst opponent"),
        plots.swatch(FIRST_OVERLAP, "1st overlap, missed contact"),
        '<span class="tv-key">∧ heading · click: id</span>',
    ]
    cells = "".join(f"<div>{k}</div>" for k in keys)
    opponent = OPPONENTS[0]
    cells += (  # the closed loop's tick in force, on one line across
        '<div style="grid-column:1/3">closed-loop tick: '
        + plots.swatch(EGO, "plan", dash=True)
        + plots.swatch(opponent, "prediction", dash=True)
        + plots.swatch(tint(opponent, GHOST_TINT), "real")
        + plots.swatch(PREDICTION_ERROR, "error")
        + "□ 1 s</div>"
    )
    return f'<div class="tv-legend tv-grid">{cells}</div>'


def private(err: Exception, path: Path, name: str) -> tv.ScenarioError:
    """``err`` from reading the upload stored at ``path`` as the user's file ``name``
    sees it: without the server's private folder."""
    if not isinstance(err, tv.ScenarioError):  # a reader's bug: its trace for the log
        traceback.print_exc(file=sys.stderr)
        err = tv.ScenarioError(name, "", f"cannot be read ({type(err).__name__}: {err})")
    text = err.problem.replace(str(path), name).replace(str(path.parent), "(upload)")
    return tv.ScenarioError(name, err.field, text, err.index)


class ScenarioPanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        self.scenario_dd = gui.add_dropdown("Scenario", tuple(bundled_scenarios()) or ("-",))
        self.upload = gui.add_upload_button(
            "Upload scenario",
            icon="upload",
            hint=UPLOAD_HINT,
        )
        self.ego_dd = gui.add_dropdown("Ego", ("-",))
        self.opp_dd = gui.add_dropdown(
            "Opponents", (ALL,), hint="id · type · max Int against the ego (all opponents)"
        )
        self.speed = gui.add_dropdown("Playback speed", tuple(SPEEDS), initial_value="1x")
        app.shared.mirror([self.speed], "speed", lambda: self.speed_factor)
        with gui.add_folder("Layers", expand_by_default=False):
            self.layers = {
                name: gui.add_checkbox(LAYER_LABELS[name], app.scene.visible[name])
                for name in LAYERS
            }
        self.about = gui.add_html("")
        self._opp_ids: dict[str, list[str] | None] = {ALL: None}
        self._max_int: dict[str, float | None] = {}
        g = app.guarded
        self.scenario_dd.on_update(g(self._on_scenario))
        self.upload.on_upload(g(self.on_upload))
        self.ego_dd.on_update(g(self._on_ego))
        self.opp_dd.on_update(g(self._on_opponents))
        for name, box in self.layers.items():
            box.on_update(g(lambda _e, name=name: self._on_layer(name)))

    @property
    def speed_factor(self) -> float:
        return SPEEDS.get(self.speed.value, 1.0)

    def sync(self) -> None:
        s = self.s
        names = tuple(bundled_scenarios()) + tuple(self._uploaded())
        if s.scenario.name not in names:  # opened from the command line: say which
            names = (s.scenario.name,) + names
        self.scenario_dd.options = names
        self.scenario_dd.value = s.scenario.name
        self.ego_dd.options = tuple(s.scenario.ids)
        self.ego_dd.value = s.ego
        self._sync_opponents()
        sc = s.scenario
        about = html.escape(sc.description) if sc.description else "no description"
        self.about.content = (
            f'<div class="tv-explain"><b>{html.escape(sc.name)}</b>: {about} '
            f'<span class="tv-muted">({len(sc.agents)} agents, {html.escape(Path(sc.source).name)})'
            "</span></div>"
        )

    def refresh(self) -> None:
        self._sync_opponents()

    def _sync_opponents(self) -> None:
        """Readable opponent choices: id, type and max Int against the ego, worst first."""
        s = self.s
        if s.opponents is None:  # against everyone: remember each opponent's max Int
            self._max_int = {p.other: p.max_int for p in s.evaluation.pairs}
        worst = self._max_int
        others = s.scenario.opponents(s.ego)
        others.sort(key=lambda a: -(worst.get(a.id) if worst.get(a.id) is not None else -1e9))
        self._opp_ids = {ALL: None}
        if s.opponents and len(s.opponents) > 1:  # several, from the command line
            names = ", ".join(short_id(o) for o in s.opponents)
            self._opp_ids[f"{len(s.opponents)} chosen: {names}"] = list(s.opponents)
        for a in others:
            v = worst.get(a.id)
            label = f"{short_id(a.id)} · {a.type}" + (f" · max {interaction(v)}" if v else "")
            self._opp_ids[label] = [a.id]
        label = next((k for k, v in self._opp_ids.items() if v == s.opponents), ALL)
        if s.opponents is None or tuple(self.opp_dd.options) != tuple(self._opp_ids):
            with self.app.muted():
                self.opp_dd.options = tuple(self._opp_ids)
                self.opp_dd.value = label

    def _uploaded(self) -> list[str]:
        return [f.stem for f in Path(self.app.tmp.name).glob("scenario/*")]

    def _on_scenario(self, _event) -> None:
        name = self.scenario_dd.value
        path = bundled_scenarios().get(name) or next(
            (f for f in Path(self.app.tmp.name).glob("scenario/*") if f.stem == name), None
        )
        if path is None or name == self.s.scenario.name:
            return
        self.s.set_scenario(tv.load_scenario(path))
        self.app.reload()

    def on_upload(self, event) -> None:
        path = save_upload(event, Path(self.app.tmp.name) / "scenario")
        try:
            sc = tv.load_scenario(path)
        except Exception as err:
            path.unlink(missing_ok=True)
            raise private(err, path, event.target.value.name) from None
        self.s.set_scenario(sc)
        self.app.reload()
        with self.app.muted():
            self.scenario_dd.value = path.stem
        self.app.notify(
            "Scenario loaded",
            f"{event.target.value.name}: {len(sc.agents)} agents",
            "green",
            event.client,
        )

    def _on_ego(self, _event) -> None:
        if self.ego_dd.value == self.s.ego:
            return
        self.s.set_ego(self.ego_dd.value)
        self.app.reload()

    def _on_opponents(self, _event) -> None:
        chosen = self._opp_ids.get(self.opp_dd.value)
        self.s.opponents = None if chosen is None else list(chosen)
        self.app.recompute()

    def _on_layer(self, name: str) -> None:
        self.app.scene.set_layer(name, self.layers[name].value)
        self.app.scene.update(self.s)

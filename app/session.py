"""What the debugger is showing: scenario, parameters, time, evaluation, optimization.

No UI code and no metric math: every number comes from ``trajeval_viz``.
"""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from trajeval_viz.data import DATA_DIR

import trajeval_viz as tv
from trajeval_viz.decision import Decision, decision
from trajeval_viz.evaluation import align
from trajeval_viz.moments import Moment, jerk_noise_warning, missed_contact_warning, named_moments
from trajeval_viz.optimization.warm import Archive
from trajeval_viz.palette import RGB, opponent_colors
from trajeval_viz.scenario import Scenario, scenario_from_dict, scenario_to_dict

SESSION_VERSION = 1
START_TOLERANCE = 2.0  # m: an uploaded ego track starting farther from the ego is flagged
ORIGINAL, OPTIMIZED = "original", "optimized"  # the shown track, besides the candidates


def bundled_scenarios() -> dict[str, Path]:
    return {p.stem: p for p in sorted(DATA_DIR.glob("*.json"))}


@dataclass
class Session:
    """The debugger's state. ``evaluation`` always matches ``scenario``, ``ego``,
    ``opponents``, ``params`` and the ``shown`` track (``"original"``,
    ``"optimized"`` or a candidate agent's id driven as the ego); call
    :meth:`recompute` after changing them."""

    scenario: Scenario
    ego: str
    opponents: list[str] | None = None  # None: every non-candidate agent
    changes: dict[str, Any] = field(default_factory=dict)  # parameter overrides
    time_index: int = 0
    evaluation: tv.Evaluation | None = None
    optimization: tv.OptimizationResult | None = None
    uploads: dict[str, Scenario] = field(default_factory=dict)  # planner outputs to compare
    shown: str = ORIGINAL
    moments: list[Moment] = field(default_factory=list)  # of the evaluation
    noise_warning: str | None = None  # of the evaluation's jerks
    contact_warning: str | None = None  # contacts between the samples (continuous=True)
    colors: dict[str, RGB] = field(default_factory=dict)  # per opponent, stable per scenario
    decision: Decision | None = None  # of the evaluation
    run_note: str = ""  # how the shown optimization came about ("auto · warm start", ...)
    archive: Archive = field(default_factory=Archive)  # every run's plans, to warm the next
    replays: dict[str, tv.Replay] = field(default_factory=dict)  # closed loops, by track name
    lock: threading.RLock = field(default_factory=threading.RLock, repr=False)
    _noise_key: tuple = field(default=(), repr=False)

    @staticmethod
    def open(
        path: str | Path,
        ego: str | None = None,
        against: str | list[str] | None = None,
        time: float | None = None,
        **options: Any,
    ) -> Session:
        """Open ``path`` against all opponents or ``against`` (one id or several); the
        time is ``time`` (s) or else the worst interaction's; ``options`` go to
        ``load_scenario`` (e.g. ``scenario=`` of a Waymo file)."""
        sc = tv.load_scenario(path, **options)
        opponents = [against] if isinstance(against, str) else (list(against or []) or None)
        s = Session(sc, ego or sc.ego, opponents)
        ev = s.recompute()
        if time is None and ev.worst is not None:
            time = ev.worst.t_max_int
        if time is not None:
            s.time_index = int(np.argmin(np.abs(ev.t - time)))
        return s

    @property
    def params(self) -> tv.Params:
        return self.scenario.params.updated(self.scenario.source, **self.changes)

    @property
    def t(self) -> np.ndarray:
        return self.evaluation.t

    @property
    def time(self) -> float:
        return float(self.t[min(self.time_index, self.t.size - 1)])

    def set_scenario(self, sc: Scenario) -> None:
        with self.lock:
            self.scenario, self.opponents = sc, None
            self.set_ego(sc.ego)

    def set_ego(self, ego: str) -> None:
        """Another ego: its opponents are all the others, no optimization, time at 0."""
        with self.lock:
            self.ego, self.opponents = ego, None
            self.optimization, self.shown, self.time_index = None, ORIGINAL, 0
            self.archive, self.replays = Archive(), {}
            self.recompute()

    def set_optimization(self, opt: tv.OptimizationResult | None, note: str = "") -> None:
        """A finished optimization run, shown at once (None: forget it); ``note``
        says how it came about."""
        with self.lock:
            self.optimization, self.run_note = opt, note
            self.shown = OPTIMIZED if opt is not None else ORIGINAL
            self.recompute()

    def add_replay(self, name: str, replay: tv.Replay) -> None:
        """A finished closed-loop replay, shown at once as the track ``name``
        (replacing one of that name); the time stays where it was."""
        with self.lock:
            at = self.time
            self.replays[name] = replay
            self.shown = name
            ev = self.recompute()
            self.time_index = int(np.argmin(np.abs(ev.t - at)))

    def changed_params(self, since: tv.Params | None = None) -> dict[str, tuple[Any, Any]]:
        """The parameters now in effect that differ from ``since`` (default: the
        scenario's own), as {dotted name: (then, now)}."""
        return self.params.changes_from(since or self.scenario.params)

    def stale_optimization(self) -> dict[str, tuple[Any, Any]]:
        """What changed since the shown optimization ran ({} if none or nothing)."""
        opt = self.optimization
        return {} if opt is None else self.changed_params(opt.problem.params)

    def stale_replay(self, name: str) -> dict[str, tuple[Any, Any]]:
        """What changed since the closed loop ``name`` was replayed ({} if nothing)."""
        return self.changed_params(self.replays[name].scenario.params)

    def track_names(self) -> list[str]:
        """The tracks the ego can be shown driving: original, optimized, closed
        loops, candidates."""
        names = [ORIGINAL] + ([OPTIMIZED] if self.optimization is not None else [])
        return names + list(self.replays) + [a.id for a in self.scenario.candidate_tracks(self.ego)]

    def shown_scenario(self) -> Scenario:
        """The scenario with the shown track as the ego's."""
        if self.shown == OPTIMIZED and self.optimization is not None:
            return self.optimization.scenario
        if self.shown in self.replays:
            return self.replay_scenario(self.shown)
        if self.shown != ORIGINAL:
            cand = self.scenario.agent(self.shown)
            return self.scenario.with_ego_track(replace(cand, id=self.ego))
        return self.scenario

    def replay_scenario(self, name: str) -> Scenario:
        """The scenario with the closed loop ``name``'s executed track as the ego's."""
        return replace(self.scenario, ego=self.ego).with_ego_track(self.replays[name].executed)

    def arrives(self) -> bool | None:
        """Whether the shown track reaches its goal: a plan's or a closed loop's
        result; None for a recorded track, which simply ends."""
        if self.shown == OPTIMIZED and self.optimization is not None:
            return self.optimization.reached_goal
        if self.shown in self.replays:
            return self.replays[self.shown].reached_goal
        return None

    def recompute(self) -> tv.Evaluation:
        """Evaluate the shown track with the current choices (its own time grid)."""
        with self.lock:
            if self.shown not in self.track_names():
                self.shown = ORIGINAL
            ev = tv.evaluate(
                self.shown_scenario(), ego=self.ego, others=self.opponents, **self.changes
            )
            if set(self.colors) != set(self.scenario.ids) - {self.ego}:
                self.colors = opponent_colors(self.scenario, self.ego)
            self.evaluation = ev
            self.decision = decision(ev, arrives=self.arrives())
            self.moments = named_moments(ev)
            self.contact_warning = missed_contact_warning(ev)
            p = ev.params  # the warning depends on the ego track, smoothing and tau only
            key = (self.shown, self.scenario.name, self.ego, p.smoothing, p.savgol_window,
                   p.savgol_order, p.tau_long, p.tau_lat)  # fmt: skip
            if key != self._noise_key:
                self._noise_key = key
                self.noise_warning = jerk_noise_warning(ev) if self.shown == ORIGINAL else None
            self.time_index = min(self.time_index, ev.t.size - 1)
            return ev

    def evaluate_alternative(self, **changes: Any) -> tv.Evaluation:
        """The same evaluation with other parameters (e.g. another method)."""
        return tv.evaluate(
            self.shown_scenario(),
            ego=self.ego,
            others=self.opponents,
            **{**self.changes, **changes},
        )

    def candidates(self) -> dict[str, tv.Evaluation]:
        """Every ego track there is to compare, evaluated against the same opponents:
        the original, the optimized one, the scenario's candidates, uploaded ones."""
        out = {}
        base = self.scenario
        opponents = self.opponents
        if self.shown == ORIGINAL:
            out[f"original ({self.ego})"] = self.evaluation
        else:
            out[f"original ({self.ego})"] = tv.evaluate(
                base, ego=self.ego, others=opponents, **self.changes
            )
        if self.optimization is not None:
            out[OPTIMIZED] = (
                self.evaluation
                if self.shown == OPTIMIZED
                else tv.evaluate(
                    self.optimization.scenario, ego=self.ego, others=opponents, **self.changes
                )
            )
        for name in self.replays:
            out[name] = (
                self.evaluation
                if self.shown == name
                else tv.evaluate(
                    self.replay_scenario(name), ego=self.ego, others=opponents, **self.changes
                )
            )
        for a in base.candidate_tracks(self.ego):
            swapped = base.with_ego_track(replace(a, id=self.ego))
            out[a.id] = tv.evaluate(swapped, ego=self.ego, others=opponents, **self.changes)
        for name, sc in self.uploads.items():
            track = sc.agent(sc.ego)
            swapped = base.with_ego_track(replace(track, id=self.ego, type="car"))
            out[f"uploaded {name}"] = tv.evaluate(
                swapped, ego=self.ego, others=opponents, **self.changes
            )
        return out

    def add_upload(self, name: str, sc: Scenario) -> tuple[str, str | None]:
        """Add a planner output to compare; returns its key (``name``, numbered if
        taken) and a warning when its ego track does not start where this scenario's
        ego is at that time (a track made for another scenario, or another ego)."""
        key, n = name, 2
        while key in self.uploads:
            key, n = f"{name} ({n})", n + 1
        self.uploads[key] = sc
        track, ego = sc.agent(sc.ego), self.scenario.agent(self.ego)
        steps, x, y, _, _ = align(ego, track.t[:1])
        if not steps.size:
            return key, (
                f"its track starts at t = {track.t[0]:.2f} s, outside the ego's "
                f"{ego.t[0]:.2f}-{ego.t[-1]:.2f} s"
            )
        away = float(np.hypot(x[0] - track.x[0], y[0] - track.y[0]))
        if away > START_TOLERANCE:
            return key, (
                f"its track starts {away:.1f} m from the ego's position at "
                f"t = {track.t[0]:.2f} s: is it for this scenario?"
            )
        return key, None

    def to_json(self) -> str:
        """Scenario (embedded, native form), parameters, ego, opponents and time."""
        return json.dumps(
            {
                "version": SESSION_VERSION,
                "scenario": scenario_to_dict(self.scenario),
                "ego": self.ego,
                "opponents": self.opponents,
                "params": self.changes,
                "time": self.time,
            },
            indent=1,
        )

    def load_json(self, text: str, file: str = "session") -> None:
        """Restore a session written by :meth:`to_json` (ScenarioError if invalid)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise tv.ScenarioError(file, "", f"malformed JSON: {err.msg}") from None
        except RecursionError:
            raise tv.ScenarioError(file, "", "nested too deeply to be a session") from None
        if not isinstance(data, dict) or data.get("version") != SESSION_VERSION:
            raise tv.ScenarioError(
                file, "version", f"not a trajeval-viz session (version {SESSION_VERSION} expected)"
            )
        unknown = set(data) - {"version", "scenario", "ego", "opponents", "params", "time"}
        if unknown:
            raise tv.ScenarioError(file, sorted(unknown)[0], "unknown field")
        sc = scenario_from_dict(data["scenario"], file)
        changes = data.get("params") or {}
        sc.params.updated(file, **changes)  # validates
        ego = str(data.get("ego", sc.ego))
        sc.agent(ego)
        with self.lock:
            self.scenario, self.ego = sc, ego
            self.opponents = data.get("opponents")
            self.changes = dict(changes)
            self.optimization, self.shown = None, ORIGINAL
            self.archive, self.replays = Archive(), {}
            ev = self.recompute()
            self.time_index = int(np.argmin(np.abs(ev.t - float(data.get("time", 0.0)))))

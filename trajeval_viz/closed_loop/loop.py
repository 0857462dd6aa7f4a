"""``replay()``: the planning loop run over a logged scenario, tick by tick.

Non-reactive, as nuPlan's and Waymax's default closed loops: the opponents
replay their logs whatever the ego does. From the ego's first time t_0, at
every tick t_k = t_0 + k * tick until the ego reaches its goal or the loop's
horizon t_0 + ``params.horizon`` ends:

1. Observe: every opponent's latest logged sample at or before t_k
   (:func:`.predict.last_seen`), nothing later; the ego's state is the one it
   executed (arc length along its reference path, speed, acceleration).
2. Predict every opponent seen over the rest of the loop's horizon
   (:mod:`.predict`: ``"cv"``, ``"ctrv"``, or the ``"log"`` oracle prediction).
3. Plan: the paper's Q minimized by the swarm along the remaining reference
   path from the executed state against the predictions (continuous off:
   the grid's Q), warm-started (:mod:`~trajeval_viz.optimization.warm`) from
   the earlier ticks' plans shifted by the ticks since; the first tick is a
   cold default run.
4. Execute the plan's first ``tick`` seconds with perfect tracking: the ego
   is exactly where the plan says, at the planned speed and acceleration (no
   controller, no noise).

The executed track is then evaluated against the opponents' logged tracks
(every method and ``continuous=True`` as for ``evaluate``), and compared
with the open-loop optimum (``optimize`` with full knowledge of the log) and
with the logged ego track.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ..decision import Decision, decision
from ..evaluation import Evaluation, evaluate
from ..objective import TERM_BY_KEY
from ..optimization.optimize import OptimizationResult, optimize
from ..optimization.problem import PlanningProblem, Start
from ..optimization.warm import Archive, reoptimize
from ..safety.zone import Array
from ..scenario.errors import ScenarioError
from ..scenario.model import Agent, Scenario
from ..scenario.params import Params
from .predict import PREDICTION_NAMES, PREDICTIONS, PredictionError, predict, prediction_error

# a warm tick's swarm (the first tick runs optimize()'s defaults): about 130 ms of CPU a
# tick on Argoverse 2 (benchmarks/replay.py); 20 particles x 10 iterations took the same
# decisions on the bundled intersections (the braking one's go a tick earlier) for
# 1.3-1.5x the CPU
TICK_PARTICLES = 12
TICK_ITERATIONS = 8
TICK_ARCHIVE = 1  # earlier ticks' runs a tick warms from: the previous tick's
MIN_PATH = 1.0  # m; a shorter path ahead of the ego leaves nothing to plan
GOAL_TOLERANCE = 0.5  # m; a logged track ending this near the path's end arrives
BRAKING = 0.5  # m/s; an observed speed change this large between ticks is named
# the comparison baseline's name in every sentence (``Replay.oracle``), and what it is:
# "oracle" alone is never said, it would read as the ``log`` prediction
BASELINE = "the open-loop optimum"
BASELINE_IS = "optimize() knowing the whole log in advance, planned once (no replanning)"
ASSUMED = (  # what every replay assumes (docs/closed-loop.md, "What is assumed")
    "perfect tracking, non-reactive opponents (they replay their logs) and noise-free observation"
)
ASSUMES = f"assumes {ASSUMED}"
COMPARED = {"closed_loop": "closed loop", "oracle": "open-loop optimum", "log": "log"}  # rows


@dataclass(frozen=True)
class Tick:
    """One planning step: at time ``t`` (s) the plan (the ego's planned track
    from t, cut at its goal), the predictions it was made against ({opponent
    id: predicted track}), its decision against them, each prediction's error
    against the log over the horizon, and the tick's wall time (s)."""

    index: int
    t: float
    plan: Agent
    predictions: dict[str, Agent]
    decision: Decision
    errors: dict[str, PredictionError]
    wall_time_s: float
    optimization: OptimizationResult = field(repr=False)

    @property
    def arrival(self) -> float | None:
        """Scenario time (s) the plan reaches the goal, None if not within the horizon."""
        return self.t + self.decision.arrival_s if self.optimization.reached_goal else None

    def to_dict(self) -> dict[str, Any]:
        d = self.decision
        return {
            "t": self.t,
            "first": d.first,
            "other": d.other,
            "max_int": d.max_int,
            "arrival": self.arrival,
            "wait_s": d.wait_s,
            "decision": d.sentence(),
            "errors": {k: e.to_dict() for k, e in self.errors.items()},
            "wall_time_s": self.wall_time_s,
        }


@dataclass
class Replay:
    """The closed loop's result (see the module's docstring). ``scenario``: the
    logged scenario under the run's parameters; ``executed``: the track the ego
    drove; ``reached_goal``: whether it reached the end of its path."""

    scenario: Scenario
    prediction: str
    tick: float
    seed: int
    ticks: list[Tick]
    executed: Agent
    reached_goal: bool
    shortfall: float  # m of the path still ahead at the end (0 at the goal)
    wall_time_s: float

    @cached_property
    def evaluation(self) -> Evaluation:
        """The executed track against the opponents' logged tracks, under the
        run's parameters (its method, ``continuous`` as given)."""
        return evaluate(self.scenario.with_ego_track(self.executed))

    @cached_property
    def oracle(self) -> OptimizationResult:
        """The open-loop optimum: ``optimize`` with full knowledge of the log
        (cold default run, same seed; computed when first asked for), over the
        loop's horizon as the loop plans, not cut to the opponents' data
        (beyond it, like the loop's plans, it is judged against nobody)."""
        problem = PlanningProblem(self.scenario, clip=False)
        return optimize(self.scenario, seed=self.seed, problem=problem)

    @cached_property
    def logged(self) -> Evaluation:
        """The logged ego track's evaluation."""
        return evaluate(self.scenario)

    def flips(self) -> list[int]:
        """Indices of the ticks where the loop changed its mind (see :func:`stances`)."""
        return [st.index for st in stances(self.ticks)[1:]]

    def comparison(self) -> dict[str, dict[str, Any]]:
        """Arrival (scenario time, s; None if it never reaches the goal), max
        Int against the logged opponents, contact (the zones touch at a sample,
        or between the samples with ``continuous=True``; ``continuous`` says
        which), Q and the decision of the closed loop, the open-loop optimum and
        the log."""
        o = self.oracle
        rows = {
            "closed_loop": (self.evaluation, self.reached_goal),
            "oracle": (o.after, o.reached_goal),
            "log": (self.logged, self._log_arrives()),
        }
        return {name: _outcome(ev, reached) for name, (ev, reached) in rows.items()}

    def _log_arrives(self) -> bool:
        """Whether the logged ego track ends at the end of the reference path
        (within ``GOAL_TOLERANCE``)."""
        ego = self.scenario.agent(self.scenario.ego)
        path = self.ticks[0].optimization.problem.path
        return bool(path.length - path.project([[ego.x[-1], ego.y[-1]]])[0] <= GOAL_TOLERANCE)

    def describe(self) -> str:
        """What the loop did, in one sentence of facts: how often it planned,
        its first decision, every change of mind (and what it saw), its
        arrival against the open-loop optimum's, contact, and what it assumes.

        The baseline is always called "the open-loop optimum" (``Replay.oracle``:
        ``optimize()`` knowing the whole log, planned once); "oracle" only ever
        qualifies the ``log`` prediction ("an oracle prediction")."""
        parts = [
            f"planned {_times(len(self.ticks))}, every {self.tick:g} s, predicting "
            f"{PREDICTION_NAMES[self.prediction]}"
        ]
        changes = stances(self.ticks)
        if not any(tk.predictions for tk in self.ticks):
            parts.append("saw no opponent")
        elif not changes:
            parts.append("no plan crossed or shared a predicted opponent's path")
        for n, st in enumerate(changes):
            if n == 0:
                parts.append(f"{st.words()} from t = {self.ticks[st.index].t:.1f} s")
                continue
            since, now = self.ticks[st.since], self.ticks[st.index]
            why = [f"{_STANCE_WORDS[st.before]} it from t = {since.t:.1f} s"]
            why += [_seen(st.other, since, now)] if _seen(st.other, since, now) else []
            parts.append(f"changed its mind at t = {now.t:.1f} s: {st.words()} ({'; '.join(why)})")
        parts.append(self._arrival_words() if self.reached_goal else self._short_words())
        parts.append(self._against_oracle())
        notes = [n for n in (self._at_start(), self._from_behind(), self._foreseen()) if n]
        parts.append(_contact_words(self.evaluation) + (f" ({'; '.join(notes)})" if notes else ""))
        parts.append(ASSUMES)
        return "; ".join(parts) + "."

    def _at_start(self) -> str:
        """Where the worst pair's zones already overlap at the executed track's
        first sample (the logged start, before any plan acts): so, else ''."""
        ev = self.evaluation
        worst = ev.worst
        if worst is None or worst.max_int < 0 or worst.t.size == 0:
            return ""
        if worst.t[0] > ev.t[0] + 1e-9 or worst.int[0] <= 0:
            return ""
        return (
            f"they already overlap by {worst.int[0]:.2f} m² at t = {ev.t[0]:.1f} s, the "
            "logged start, before any plan acts"
        )

    def _foreseen(self) -> str:
        """For a contact after the start: which tick first predicted an overlap with
        that opponent (and how deep: its plan could not avoid it), and what the
        tick before predicted and how far off its prediction was; or that no tick
        up to the contact predicted one. '' without such a contact."""
        ev = self.evaluation
        worst = ev.worst
        if worst is None or worst.max_int <= 0 or self._at_start():
            return ""
        other, t_c = worst.other, worst.t_max_int

        def predicted(tk: Tick) -> float | None:  # its plan's max Int vs that prediction
            if other not in tk.predictions:
                return None
            return tk.optimization.after.pair(other).max_int

        ticks = [tk for tk in self.ticks if tk.t <= t_c + 1e-9]
        hit = next((k for k, tk in enumerate(ticks) if (predicted(tk) or -1.0) > 0), None)
        before = ticks[hit - 1] if hit else (ticks[-1] if hit is None and ticks else None)
        words = (
            f"the tick at t = {ticks[hit].t:.1f} s was the first to predict an overlap with "
            f"{other}, {predicted(ticks[hit]):.2f} m², which its plan did not avoid"
            if hit is not None
            else f"no tick up to t = {t_c:.1f} s predicted an overlap with {other}"
        )
        if hit == 0 or before is None:
            return words
        gap = predicted(before)
        if gap is None:
            return words + f"; at t = {before.t:.1f} s {other} was not yet seen"
        error = before.errors.get(other)
        off = (
            f", its prediction {error.fde:.2f} m off the log (FDE)"
            if error is not None and error.fde is not None
            else ""
        )
        seen = f"{-gap:.2f} m clear" if gap < 0 else f"{gap:.2f} m² deep"
        return words + f"; the tick at t = {before.t:.1f} s predicted its zones {seen}{off}"

    def _from_behind(self) -> str:
        """Where the executed track's zones overlap a logged opponent that
        follows the ego on one path: that it is non-reactive, else ''."""
        ev = self.evaluation
        worst, d = ev.worst, decision(ev, arrives=self.reached_goal)
        if worst is None or worst.max_int < 0 or d.other != worst.other:
            return ""
        if d.following is None or d.following.leader != "ego":
            return ""
        return (
            f"{worst.other} drives behind the ego on its path and replays its log: "
            "non-reactive, it does not brake for the ego"
        )

    def _arrival_words(self) -> str:
        """'arrived at t = 17.5 s, 0.4 s earlier than the open-loop optimum' (or
        as it did, or where it does not arrive)."""
        arrive = f"arrived at t = {self.executed.t[-1]:.1f} s"
        o = self.oracle
        if not o.reached_goal:
            return arrive + f", while {BASELINE} does not arrive within the horizon"
        dt = self.executed.t[-1] - o.track.t[-1]
        if abs(dt) < 0.05:
            return arrive + f", as {BASELINE} did"
        return arrive + f", {abs(dt):.1f} s {'later' if dt > 0 else 'earlier'} than {BASELINE}"

    def _against_oracle(self) -> str:
        """What the open-loop optimum is, and its Q beside the loop's (both
        against the logged opponents): a loop below it shows its swarm is no bound.
        Under the ``log`` prediction both knew the future: that is said too."""
        q, qo = self.evaluation.q, self.oracle.after.q
        words = f"{BASELINE} is {BASELINE_IS}; "
        if self.prediction == "log":
            words += (
                "both knew the opponents' real future; they differ in that the loop "
                "replans every tick from its executed state, with a smaller warm swarm; "
            )
        words += (
            f"Q {q:.4g} for the loop{_q_share(self.evaluation)}, {qo:.4g} for "
            f"{BASELINE}{_q_share(self.oracle.after)}"
        )
        if q < qo * (1 - 1e-9):
            words += f" (the loop's is lower: {BASELINE} is the best its swarm found, not a bound)"
        return words

    def _short_words(self) -> str:
        """Why the loop stops short of the goal, in facts: where the horizon ends;
        from the first tick after which no opponent is left to predict, how far
        it had to go, how far and how fast it drove alone and its jerks against
        the comfort thresholds; the log's time, speed and jerks."""
        p, ev = self.scenario.params, self.evaluation
        end = self.ticks[0].t + p.horizon
        words = (
            f"did not reach the goal within the {p.horizon:g} s horizon "
            f"({self.shortfall:.1f} m short at t = {end:.1f} s)"
        )
        alone = len(self.ticks)
        while alone > 0 and not self.ticks[alone - 1].predictions:
            alone -= 1
        if alone < len(self.ticks):
            tk = self.ticks[alone]
            left = tk.optimization.problem.goal
            after = ev.t >= tk.t - 1e-9
            j_long, j_lat = np.abs(ev.j_long[after]).max(), np.abs(ev.j_lat[after]).max()
            within = j_long <= p.tau_long and j_lat <= p.tau_lat
            words += (
                f": from t = {tk.t:.1f} s no opponent was left to predict, with {left:.1f} m "
                f"to go; alone it drove {left - self.shortfall:.1f} m in the {end - tk.t:.1f} s "
                f"left, at up to {ev.speed[after].max():.1f} m/s, its jerks "
                f"{'within' if within else 'beyond'} the comfort thresholds (|j_long| up to "
                f"{j_long:.2f} of {p.tau_long:g}, |j_lat| {j_lat:.2f} of {p.tau_lat:g} m/s³)"
            )
        log = self.logged
        return words + (
            f"; the log drives its path in {log.t_global:.1f} s, at up to "
            f"{log.speed.max():.1f} m/s with jerks up to "
            f"{max(np.abs(log.j_long).max(), np.abs(log.j_lat).max()):.1f} m/s³"
        )

    def to_dict(self) -> dict[str, Any]:
        """The documented JSON of ``trajeval-viz replay --format json``."""
        return {
            "scenario": self.scenario.name,
            "ego": self.scenario.ego,
            "prediction": self.prediction,
            "tick": self.tick,
            "seed": self.seed,
            "reached_goal": self.reached_goal,
            "shortfall": self.shortfall,
            "wall_time_s": self.wall_time_s,
            "flips": [self.ticks[k].t for k in self.flips()],
            "stances": [
                {
                    "t": self.ticks[st.index].t,
                    "kind": st.kind,
                    "other": st.other,
                    "before": st.before,
                    "since": self.ticks[st.since].t,
                }
                for st in stances(self.ticks)
            ],
            "comparison": self.comparison(),
            "ticks": [tk.to_dict() for tk in self.ticks],
            "describe": self.describe(),
        }


_STANCE_WORDS = {
    "yield": "yielded to",
    "go": "went before",
    "clear": "stopped yielding to",
    "follow": "followed",
    "lead": "led",
    "collide": "planned into",
}
STANCE_NOW = {  # the same, in the present: 'yields to 7 → goes before 7'
    "yield": "yields to",
    "go": "goes before",
    "clear": "stops yielding to",
    "follow": "follows",
    "lead": "leads",
    "collide": "plans into",
}
# who is ahead under each stance: a change of kind within one order ("went before"
# -> "led", "yielded to" -> "followed") re-labels the same order, no change of mind
ORDER = {"go": "ego", "lead": "ego", "clear": "ego", "yield": "other", "follow": "other"}


@dataclass(frozen=True)
class Stance:
    """The loop's stance toward opponent ``other`` from tick ``index`` on:
    ``kind`` ``"follow"`` or ``"lead"`` (the two drive one path, the ego behind
    or ahead), ``"yield"`` (the plan lets it pass its crossing first), ``"go"``
    (it passes before it) or ``"clear"`` (after yielding to it, the plan crosses
    no predicted path while it was predicted to cross later, and it was not seen
    speeding up: it is now predicted not to cross) or ``"collide"`` (the two
    drive one path and the plan's box overlaps the prediction's: neither
    leads). ``before``: the stance toward
    ``other`` it replaces, from tick ``since`` (None, and ``since`` = ``index``,
    for the loop's first stance)."""

    index: int
    kind: str
    other: str
    since: int
    before: str | None

    def words(self) -> str:
        return f"{_STANCE_WORDS[self.kind]} {self.other}"

    def change(self, name: Callable[[str], str] = str) -> str:
        """The change in the present, 'yields to 7 → goes before 7' (``name``
        shortens the id), or 'yields to 7' for the first stance."""
        now = f"{STANCE_NOW[self.kind]} {name(self.other)}"
        if self.before is None:
            return now
        return f"{STANCE_NOW[self.before]} {name(self.other)} → {now}"


def stances(ticks: list[Tick]) -> list[Stance]:
    """The loop's first stance and every change of mind after it.

    A tick's stance is toward the opponent its decision judges (the worst
    pair's), see :class:`Stance`. A plan that crosses no predicted path but is
    no "clear" (the crossing behind it, no one near) keeps the stance it had. A
    change of mind is a stance toward X that puts another of the two ahead than
    the last one toward X did (:data:`ORDER`; "collide" puts neither): "went
    before" -> "led" is the same order re-labelled, and turning to judge another
    opponent is none."""
    out: list[Stance] = []
    last: dict[str, tuple[int, str]] = {}  # opponent -> (tick its order began, kind)
    current: tuple[int, str, str] | None = None  # the latest (tick, kind, opponent)
    for tk in ticks:
        d = tk.decision
        if d.following is not None and d.other is not None:
            kind = "lead" if d.following.leader == "ego" else "follow"
            kind, other = ("collide" if d.following.headway_m <= 0.0 else kind), d.other
        elif d.first is not None and d.other is not None:
            kind, other = ("go" if d.first == "ego" else "yield"), d.other
        elif current and current[1] == "yield" and _still_ahead(ticks[current[0] : tk.index], tk):
            kind, other = "clear", current[2]
        else:
            continue
        before = last.get(other)
        if before is None or ORDER.get(before[1], before[1]) != ORDER.get(kind, kind):
            if not out:
                out.append(Stance(tk.index, kind, other, tk.index, None))
            elif before is not None:
                out.append(Stance(tk.index, kind, other, before[0], before[1]))
            last[other] = (tk.index, kind)
        if current is None or current[1:] != (kind, other):
            current = (tk.index, kind, other)
    return out


def _still_ahead(yielding: list[Tick], now: Tick) -> bool:
    """Whether the last of the ``yielding`` ticks whose plan crosses a predicted
    path expected that opponent to pass the crossing after ``now.t``, and it was
    not seen speeding up since (by ``BRAKING`` m/s or more: it then passed
    sooner than predicted, and the yield was carried out, not dropped)."""
    crossing = [tk for tk in yielding if tk.decision.t_other is not None]
    if not crossing or crossing[-1].decision.t_other <= now.t:
        return False
    then, other = crossing[-1].predictions, crossing[-1].decision.other
    if other in then and other in now.predictions:
        return bool(now.predictions[other].speed[0] < then[other].speed[0] + BRAKING)
    return True


def _times(n: int) -> str:
    return "once" if n == 1 else f"{n} times"


def _seen(other: str, since: Tick, now: Tick) -> str:
    """'opponent seen braking: 8.0 -> 0.9 m/s' when the opponent's observed
    speed changed by ``BRAKING`` m/s or more between the two ticks, else ''."""
    if other not in since.predictions or other not in now.predictions:
        return ""
    v0, v1 = since.predictions[other].speed[0], now.predictions[other].speed[0]
    if abs(v1 - v0) < BRAKING:
        return ""
    return f"{other} seen {'braking' if v1 < v0 else 'speeding up'}: {v0:.1f} -> {v1:.1f} m/s"


def _q_share(ev: Evaluation) -> str:
    """' (ψ(C_longi) is 100% of it)' when a term other than the travel time
    dominates ``ev``'s Q (so an earlier arrival with a higher Q reads as what it
    is), else ''."""
    top = ev.dominant_term
    if top == "time":
        return ""
    return f" ({TERM_BY_KEY[top].short} is {ev.term_shares[top]:.0%} of it)"


def _contact(ev: Evaluation) -> bool:
    return any(
        (p.max_int is not None and p.max_int >= 0) or p.first_contact_t is not None
        for p in ev.pairs
    )


def _contact_words(ev: Evaluation) -> str:
    """Contact of the executed track with the logged opponents, in words: where
    it was checked, and, where the worst pair's sampled value (the paper
    methods') and the exact one disagree, the exact one too (the Readout gives
    both; 'no contact' by a sampled D whose exact zones overlap says so)."""
    worst = ev.worst
    if not ev.pairs:
        return "no opponents"
    if worst is None:
        return "no logged opponent present while it drove"
    exact = _exact_words(ev)
    if worst.max_int >= 0:
        return (
            f"contact: its zone overlaps {worst.other}'s logged one by {worst.max_int:.2f} m² "
            f"at t = {worst.t_max_int:.1f} s" + (f" ({exact})" if exact else "")
        )
    apart = f"zones at least {-worst.max_int:.2f} m from the logged opponents' at the samples"
    if exact:
        apart = f"the {ev.params.method} method's {apart}; {exact}"
    touched = [p for p in ev.pairs if p.first_contact_t is not None]
    if touched:
        first = min(touched, key=lambda p: p.first_contact_t)
        return (
            f"contact between the samples with {first.other}'s logged zone at "
            f"t = {first.first_contact_t:.2f} s ({apart})"
        )
    overlaps = exact and worst.exact_max[0] > 0  # the sampled D misses an exact overlap
    none = "no contact" + (f" by the {ev.params.method} method" if overlaps else "")
    if ev.params.continuous:
        return f"{none} ({apart}, none between them either)"
    apart = apart.replace(" at the samples", "", 1)
    return f"{none} at the samples ({apart}; not checked between them: continuous off)"


def _exact_words(ev: Evaluation) -> str:
    """'the exact zones stay 0.20 m apart at t = 5.8 s' (or overlap) when the
    worst pair's sampled max Int and the exact one disagree, else ''."""
    worst = ev.worst
    if worst is None or not worst.methods_disagree or worst.exact_max is None:
        return ""
    value, t = worst.exact_max
    what = f"overlap by {value:.2f} m²" if value > 0 else f"stay {-value:.2f} m apart"
    return f"the exact zones {what} at t = {t:.1f} s"


def _outcome(ev: Evaluation, reached: bool) -> dict[str, Any]:
    d = decision(ev, arrives=reached)
    worst = ev.worst
    return {
        "arrival": float(ev.t[-1]) if reached else None,
        "max_int": worst.max_int if worst else None,
        "contact": _contact(ev),
        "continuous": ev.params.continuous,  # contact also checked between the samples
        "q": ev.q,
        "first": d.first,
        "decision": d.sentence(),
    }


def check_tick(tick: float, dt: float, horizon: float) -> str | None:
    """Why ``tick`` (s) is refused for a planning step ``dt`` and ``horizon``, or None."""
    if isinstance(tick, bool) or not isinstance(tick, int | float) or not math.isfinite(tick):
        return f"tick must be a number of seconds, got {tick!r}"
    if not dt - 1e-9 <= tick <= horizon + 1e-9:
        return f"tick must be in [dt, horizon] = [{dt:g}, {horizon:g}] s, got {tick:g}"
    if abs(tick / dt - round(tick / dt)) > 1e-6:
        return f"tick must be a whole number of planning steps dt = {dt:g} s, got {tick:g}"
    return None


def replay(
    scenario: Scenario,
    tick: float = 0.5,
    prediction: str = "cv",
    seed: int = 0,
    *,
    callback: Callable[[Tick], None] | None = None,
    **params: Any,
) -> Replay:
    """Run the closed loop (see the module's docstring) on ``scenario`` under
    the parameter overrides ``params`` (as for ``evaluate``).

    tick: seconds between plans, a whole number of planning steps ``dt``;
    prediction: ``"cv"``, ``"ctrv"`` or ``"log"`` (an oracle prediction); seed: the
    swarm's (tick k uses seed + k). callback: called with every :class:`Tick`
    as it is planned (an exception raised in it stops the loop and propagates).
    ValueError for a bad tick, model or seed; ScenarioError when the ego has no
    path to plan along.
    """
    start_clock = time.perf_counter()
    sc = _checked(scenario, tick, prediction, seed, params)
    p = sc.params
    steps = int(round(tick / p.dt))  # planning steps executed per tick
    plan_params = dataclasses.replace(p, continuous=False)
    ego = sc.agent(sc.ego)
    logged = {a.id: a for a in sc.opponents(ego.id)}
    archive = Archive(TICK_ARCHIVE)
    ticks: list[Tick] = []
    pieces: list[tuple[np.ndarray, ...]] = []
    state: Start | None = None  # the executed state; None: the logged start
    reached, shortfall = False, 0.0
    for k in range(int(p.horizon / tick + 1e-9) + 1):
        clock = time.perf_counter()
        horizon = p.horizon - k * steps * p.dt
        if horizon < 2 * p.dt - 1e-9:
            break
        t_k = float(ego.t[0] + k * steps * p.dt)
        times = t_k + np.arange(0.0, horizon + 1e-9, p.dt)  # the problem's grid (SpeedProfile)
        predictions = _predictions(logged, t_k, times, prediction)
        sc_k = _tick_scenario(sc, state, t_k, predictions, plan_params.updated(horizon=horizon))
        problem = _tick_problem(sc_k, state)
        result = _plan(sc_k, problem, archive, seed, k, first=not ticks)
        track = problem.track(result.pso.best_position[None])
        s, v, a = track.s[0], track.v[0], track.a[0]
        end, reached, last, shortfall = _driven(s, problem.goal, steps, horizon, p.dt)
        pieces.append(
            (times[:end], *(c[0, :end] for c in (track.x, track.y, track.heading, track.v)))
        )
        errors = {i: prediction_error(pr, logged[i]) for i, pr in predictions.items()}
        ticks.append(
            Tick(
                k,
                t_k,
                result.track,
                predictions,
                decision(result.after, arrives=result.reached_goal),
                errors,
                time.perf_counter() - clock,
                result,
            )
        )
        if callback:
            callback(ticks[-1])
        if last:
            break
        state = _executed_start(problem, s, v, a, steps)
        archive.advance(steps * p.dt)
    t, x, y, h, v = (np.concatenate(c) for c in zip(*pieces, strict=True))
    executed = Agent(ego.id, ego.type, ego.length, ego.width, t, x, y, np.unwrap(h), v)
    return Replay(
        sc,
        prediction,
        float(tick),
        seed,
        ticks,
        executed,
        reached,
        shortfall,
        time.perf_counter() - start_clock,
    )


def _checked(
    scenario: Scenario, tick: float, prediction: str, seed: int, params: dict[str, Any]
) -> Scenario:
    """The scenario under ``params``; ValueError for a bad prediction model, seed or tick."""
    if prediction not in PREDICTIONS:
        raise ValueError(f"prediction must be one of {', '.join(PREDICTIONS)}, got {prediction!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    sc = scenario.with_params(**params) if params else scenario
    refused = check_tick(tick, sc.params.dt, sc.params.horizon)
    if refused:
        raise ValueError(refused)
    return sc


def _predictions(
    logged: dict[str, Agent], t: float, times: Array, prediction: str
) -> dict[str, Agent]:
    """Every logged opponent seen at ``t`` (s), predicted on ``times`` (s) by ``prediction``."""
    out = {}
    for o in logged.values():
        pred = predict(o, t, times, prediction)
        if pred is not None:
            out[o.id] = pred
    return out


def _plan(
    sc_k: Scenario, problem: PlanningProblem, archive: Archive, seed: int, k: int, first: bool
) -> OptimizationResult:
    """Tick k's plan: the first a cold default run (kept in ``archive``), the next
    ones warm-started from it (:func:`~..optimization.warm.reoptimize`, seed + k)."""
    if first:
        result = optimize(sc_k, seed=seed, problem=problem)
        archive.add(result)
        return result
    return reoptimize(
        sc_k,
        archive,
        particles=TICK_PARTICLES,
        iterations=TICK_ITERATIONS,
        seed=seed + k,
        problem=problem,
    )


def _tick_scenario(
    sc: Scenario, state: Start | None, t: float, predictions: dict[str, Agent], params: Params
) -> Scenario:
    """What the planner sees at ``t`` (s): the ego (logged while ``state`` is None,
    else standing in its executed state) and the predicted opponents, under ``params``."""
    ego = sc.agent(sc.ego)
    me = ego if state is None else _standing(ego, t, state)
    return dataclasses.replace(sc, agents=(me, *predictions.values()), params=params)


def _executed_start(problem: PlanningProblem, s: Array, v: Array, a: Array, steps: int) -> Start:
    """Where the next tick starts: the plan's state after ``steps`` grid steps
    (progress s, m; speed v, m/s; acceleration a, m/s², each (T,)), its
    acceleration not negative at a standstill."""
    acc = float(a[steps]) if v[steps] > 0 else max(float(a[steps]), 0.0)
    return Start(problem.path, problem.s0 + float(s[steps]), float(v[steps]), acc)


def _tick_problem(sc_k: Scenario, state: Start | None) -> PlanningProblem:
    """The planning problem of one tick (``sc_k``: the ego and the predictions, on
    the tick's horizon), from the executed ``state`` (None: the logged start); a
    ScenarioError when the first plan starts under ``MIN_PATH`` from the path's end."""
    # the loop's own horizon: its opponents are predictions made for this grid
    # (the log's, under "log", may end sooner: the loop stops planning there)
    problem = PlanningProblem(sc_k, start=state, clip=False)
    if state is None and problem.goal < MIN_PATH:
        ego = sc_k.agent(sc_k.ego)
        raise ScenarioError(
            sc_k.source,
            "path",
            f"the ego {ego.id} starts {max(problem.goal, 0.0):.2f} m from the end of its "
            f"path (under {MIN_PATH:g} m): nothing to plan",
        )
    return problem


def _driven(
    s: Array, goal: float, steps: int, horizon: float, dt: float
) -> tuple[int, bool, bool, float]:
    """How much of a tick's plan (progress s (T,), m) is driven: the samples
    ``end``, whether the goal is reached, whether this is the last tick, and the
    distance (m) short of the goal the last plan ends (0 otherwise)."""
    hit = np.flatnonzero(s >= goal)
    last = horizon - steps * dt < 2 * dt - 1e-9  # no later tick can plan
    if hit.size and (hit[0] <= steps or last):
        return int(hit[0]) + 1, True, True, 0.0  # driven up to the goal (the last plan whole)
    if last:
        return s.size, False, True, float(goal - s[-1])  # the rest of this plan is driven
    return steps, False, False, 0.0


def _standing(ego: Agent, t: float, state: Start) -> Agent:
    """The ego as the planner knows it at ``t``: one sample, its executed
    state (the plan starts from ``state``; this names the time and footprint)."""
    x, y, h = state.path.pose(np.array([state.s]))
    return Agent(
        ego.id, ego.type, ego.length, ego.width, np.array([t]), x, y, h, np.array([state.v])
    )

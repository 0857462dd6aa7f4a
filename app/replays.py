"""How the debugger names and reads closed-loop replays (``trajeval_viz.replay``):
the shown track's name, the prediction models' labels, the tick in force at a
time, the flips in words, and what the scene draws of a tick. No metric math:
every number is the replay's."""

from __future__ import annotations

import numpy as np

import trajeval_viz as tv
from trajeval_viz.closed_loop.loop import stances
from trajeval_viz.drawing import boxes, dashes
from trajeval_viz.evaluation import align

from .fmt import short_id

PREFIX = "closed loop ("  # every closed-loop track name starts so
PREDICTIONS = {  # model: (short label, the dropdown's words)
    "cv": ("cv", "cv: constant velocity"),
    "ctrv": ("ctrv", "ctrv: constant turn rate and speed"),
    "log": ("oracle prediction", "oracle prediction: the real future (log)"),
}
ASSUMED = "perfect tracking, non-reactive opponents, noise-free observation"
MARK_EVERY = 1.0  # s between the footprints drawn along a tick's plan and predictions
DASH = (2.0, 1.5)  # m on, m off: the dashes of a plan and of a prediction
MOVES = 1.0  # m; a prediction and real future both within this of their start are not drawn
FOCUS_S = 3.0  # s of a flip's plan (and its opponent's prediction) the camera frames at least
FOCUS_MAX_S = 6.0  # s: ... up to when both pass their crossing, if within this


def track_name(prediction: str, tick: float) -> str:
    """The shown-track name of a replay: 'closed loop (cv, 0.5 s ticks)'."""
    return f"{PREFIX}{PREDICTIONS[prediction][0]}, {tick:g} s ticks)"


def is_closed_loop(name: str) -> bool:
    return name.startswith(PREFIX)


def assumptions(replay: tv.Replay) -> str:
    """What the replay assumes, the oracle prediction first when it predicted
    with the log ("oracle" names only that prediction; the comparison baseline
    is the open-loop optimum)."""
    oracle = (
        "an oracle prediction (the planner knew the real future), "
        if replay.prediction == "log"
        else ""
    )
    return "assumes " + oracle + ASSUMED


def tick_at(replay: tv.Replay, t: float) -> tv.Tick:
    """The tick in force at time ``t`` (s): the latest planned at or before t
    (the first before it starts; the last after the loop ends)."""
    times = np.array([tk.t for tk in replay.ticks])
    k = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
    return replay.ticks[max(k, 0)]


def flips(replay: tv.Replay) -> list[tuple[tv.Tick, str]]:
    """The ticks where the loop changed its mind (``Replay.flips``), each with
    the core's words for it (:meth:`~trajeval_viz.closed_loop.loop.Stance.change`):
    'yields to 7 → goes before 7', the stance toward the same opponent it replaces
    first."""
    return [(replay.ticks[st.index], st.change(short_id)) for st in stances(replay.ticks)[1:]]


def focus_points(tick: tv.Tick) -> np.ndarray:
    """The ground points (m, (N, 2)) a frame of ``tick`` shows beside the ego and
    the opponent it judges: the plan and that opponent's prediction over the next
    ``FOCUS_S`` s, or until both have passed the crossing the decision is about
    (its ``t_ego`` and ``t_other``), at most ``FOCUS_MAX_S`` s; each footprint
    whole (its centre padded by half its length). Not the whole plan: a long one
    would zoom the scene out to nothing."""
    d = tick.decision
    crossed = max(d.t_ego or 0.0, d.t_other or 0.0)
    until = tick.t + min(max(FOCUS_S, crossed - tick.t), FOCUS_MAX_S)
    pts = [np.zeros((0, 2))]
    for track in (tick.plan, tick.predictions.get(d.other) if d.other else None):
        if track is None:
            continue
        keep = track.t <= until + 1e-9
        xy, pad = np.stack((track.x[keep], track.y[keep]), -1), track.length / 2
        pts += [xy - pad, xy + pad]
    return np.concatenate(pts)


def moving(x: np.ndarray, y: np.ndarray) -> bool:
    """Whether the positions (m, (N,) each) go ``MOVES`` or farther from the first."""
    return bool(x.size) and float(np.hypot(x - x[0], y - y[0]).max()) >= MOVES


def tick_strips(
    scenario: tv.Scenario, tick: tv.Tick
) -> tuple[list[np.ndarray], dict[str, tuple[list, list]], list[np.ndarray]]:
    """What the scene draws of ``tick``: the plan (dashes, and the ego's
    footprint every ``MARK_EVERY`` s), per opponent (id: (its prediction's
    dashes and footprints, its logged future over the same times and its
    footprints there), and the prediction error at each of those times (a
    segment from the predicted to the logged centre). Footprints and errors
    only for the opponent the tick's decision judges (the others' lines would
    bury it); opponents whose prediction and real future both stand are left
    out."""
    plan = tick.plan
    every = max(int(round(MARK_EVERY / np.median(np.diff(plan.t)))), 1) if plan.t.size > 1 else 1
    marks = np.arange(0, plan.t.size, every)
    ego = dashes(np.stack((plan.x, plan.y), -1), *DASH)
    ego += list(boxes(plan.x[marks], plan.y[marks], plan.heading[marks], plan.length, plan.width))
    others: dict[str, tuple[list, list]] = {}
    errors: list[np.ndarray] = []
    for other, pred in tick.predictions.items():
        steps, x, y, h, _ = align(scenario.agent(other), pred.t)
        if not (moving(pred.x, pred.y) or moving(x, y)):
            continue
        at = np.arange(0, pred.t.size, every) if other == tick.decision.other else np.zeros(0, int)
        drawn = dashes(np.stack((pred.x, pred.y), -1), *DASH)
        drawn += list(boxes(pred.x[at], pred.y[at], pred.heading[at], pred.length, pred.width))
        both = np.flatnonzero(np.isin(steps, at))  # marked times the log has
        faint = [np.stack((x, y), -1)] if steps.size > 1 else []
        faint += list(boxes(x[both], y[both], h[both], pred.length, pred.width))
        p = steps[both]
        errors += list(
            np.stack((np.stack((pred.x[p], pred.y[p]), -1), np.stack((x, y), -1)[both]), 1)
        )
        others[other] = (drawn, faint)
    return ego, others, errors

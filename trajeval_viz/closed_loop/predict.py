"""What a planner knows of an opponent at a tick, and what it predicts of it.

Observation: an opponent is seen at time t when its latest logged sample at or
before t is recent (no older than 2.5 of its usual steps, as
:func:`~trajeval_viz.evaluation.align` bridges gaps); nothing after t is read.
Its state is that sample's, without noise.

Prediction models, each over the given times (the planning grid):

- ``"cv"``: constant velocity along its heading, from the latest sample;
- ``"ctrv"``: constant turn rate and speed; the speed is the latest sample's,
  the turn rate the least-squares slope of its heading over the last
  ``HISTORY_S`` seconds of samples (0 with fewer than two);
- ``"log"``: its logged future (an oracle prediction: not a prediction, the real track,
  for comparison only; it also knows opponents not yet seen).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..evaluation import align
from ..safety.steps import MAX_GAP_STEPS
from ..safety.zone import Array
from ..scenario.model import Agent

PREDICTIONS = ("cv", "ctrv", "log")
PREDICTION_NAMES = {
    "cv": "constant velocity",
    "ctrv": "constant turn rate and speed",
    "log": "the logged future (an oracle prediction)",
}
HISTORY_S = 1.0  # s of past samples the ctrv turn rate is estimated from
_STRAIGHT = 1e-6  # rad/s; below this turn rate the ctrv arc is a straight line


def last_seen(agent: Agent, t: float) -> int | None:
    """Index of the agent's latest sample at or before ``t`` (s), or None when
    it is not seen at t: not there yet, or gone (its latest sample is older than
    2.5 of its usual steps so far)."""
    eps = 1e-9 * max(1.0, abs(t))
    i = int(np.searchsorted(agent.t, t + eps, side="right")) - 1
    if i < 0:
        return None
    usual = float(np.median(np.diff(agent.t[: i + 1]))) if i > 0 else 0.0
    if t - agent.t[i] > MAX_GAP_STEPS * usual + eps:
        return None
    return i


def turn_rate(agent: Agent, i: int) -> float:
    """The ctrv turn rate (rad/s): slope of the heading over the samples within
    ``HISTORY_S`` s before sample ``i`` (least squares), 0 with fewer than two."""
    first = int(np.searchsorted(agent.t, agent.t[i] - HISTORY_S - 1e-9, side="left"))
    t, h = agent.t[first : i + 1], agent.heading[first : i + 1]
    if t.size < 2:
        return 0.0
    tc = t - t.mean()
    return float(np.dot(tc, h - h.mean()) / np.dot(tc, tc))


def predict(agent: Agent, t: float, times: Array, model: str) -> Agent | None:
    """The opponent's predicted track at ``times`` (s, (T,), from t on) under
    ``model`` (one of ``PREDICTIONS``), made at time ``t``; None when it is not
    seen at t (``"log"``: when its log has no sample within the times)."""
    if model == "log":
        steps, x, y, h, v = align(agent, times)
        if steps.size == 0:
            return None
        return Agent(agent.id, agent.type, agent.length, agent.width, times[steps], x, y, h, v)
    if model not in PREDICTIONS:
        raise ValueError(f"prediction must be one of {', '.join(PREDICTIONS)}, got {model!r}")
    i = last_seen(agent, t)
    if i is None:
        return None
    x0, y0, h0, v0 = agent.x[i], agent.y[i], agent.heading[i], agent.speed[i]
    tau = times - agent.t[i]
    w = turn_rate(agent, i) if model == "ctrv" else 0.0
    heading = h0 + w * tau
    if abs(w) < _STRAIGHT:
        x, y = x0 + v0 * tau * np.cos(h0), y0 + v0 * tau * np.sin(h0)
    else:  # the arc of radius v0 / w
        x = x0 + v0 / w * (np.sin(heading) - np.sin(h0))
        y = y0 - v0 / w * (np.cos(heading) - np.cos(h0))
    speed = np.full(times.shape, float(v0))
    return Agent(agent.id, agent.type, agent.length, agent.width, times, x, y, heading, speed)


@dataclass(frozen=True)
class PredictionError:
    """Distance (m) between predicted and logged positions at the prediction's
    times where the log has the opponent: ade the mean, fde at the last such
    time; both None where the log has none (it left)."""

    ade: float | None
    fde: float | None

    def to_dict(self) -> dict[str, float | None]:
        return {"ade": self.ade, "fde": self.fde}


def prediction_error(prediction: Agent, logged: Agent) -> PredictionError:
    """ADE and FDE (m) of ``prediction`` against the ``logged`` track."""
    steps, x, y, _, _ = align(logged, prediction.t)
    if steps.size == 0:
        return PredictionError(None, None)
    d = np.hypot(prediction.x[steps] - x, prediction.y[steps] - y)
    return PredictionError(float(d.mean()), float(d[-1]))

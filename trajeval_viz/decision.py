"""The decision an ego track takes, in facts a planner engineer names: how long
it waits and stands, when it arrives, and who passes the crossing first.

Computed from an :class:`~trajeval_viz.evaluation.Evaluation`, so the same
words describe a recorded track, an optimized one and every point of a
parameter sweep; :attr:`Decision.key` is what a sweep compares to find where
the decision flips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .comfort import STOP_SPEED
from .evaluation import Evaluation

WAIT_SPEED = 1.0  # m/s; slower than this the ego is waiting (crawling or standing)
CROSS_MARGIN = 1.0  # m beyond half the two widths within which the paths cross


@dataclass(frozen=True)
class Decision:
    """wait_s: seconds below ``WAIT_SPEED``; stop_s: seconds below ``STOP_SPEED``;
    arrival_s: T_global (s); other: the opponent judged (the worst pair's);
    first: ``"ego"``, ``other`` or None when their paths never cross;
    t_ego, t_other: scenario times (s) each passes the crossing (None likewise);
    max_int: the worst pair's max Int (m² if > 0: the zones overlap; None
    without opponents)."""

    wait_s: float
    stop_s: float
    arrival_s: float
    other: str | None
    first: str | None
    t_ego: float | None
    t_other: float | None
    max_int: float | None = None

    @property
    def key(self) -> str | None:
        """What changes when the decision flips: who passes the crossing first
        (how long the ego waits varies smoothly; a flip is a different order)."""
        return self.first

    @property
    def overlaps(self) -> bool:
        """Whether the zones overlap at some step (max Int > 0)."""
        return self.max_int is not None and self.max_int > 0

    def sentence(self) -> str:
        """'Yields to 7: below 1 m/s for 3.1 s (standing 1.2 s), arrives after 17.60 s.'
        and, when they do, '; the zones overlap by 0.19 m²'."""
        if self.first is None:
            lead = "No crossing path" + (f" with {self.other}" if self.other else "")
        elif self.first == "ego":
            lead = f"Goes before {self.other}"
        else:
            lead = f"Yields to {self.other}"
        wait = (
            f"below {WAIT_SPEED:g} m/s for {self.wait_s:.1f} s"
            if self.wait_s > 0
            else f"never below {WAIT_SPEED:g} m/s"
        )
        if self.stop_s > 0:
            wait += f" (standing {self.stop_s:.1f} s)"
        overlap = f"; the zones overlap by {self.max_int:.3g} m²" if self.overlaps else ""
        return f"{lead}: {wait}, arrives after {self.arrival_s:.2f} s{overlap}."


def decision(ev: Evaluation) -> Decision:
    """The decision of the evaluated ego track (see :class:`Decision`)."""
    t, v = ev.t, ev.speed
    dt = np.diff(t, append=t[-1])
    wait, stop = float(np.sum(dt[v < WAIT_SPEED])), float(np.sum(dt[v < STOP_SPEED]))
    worst = ev.worst
    if worst is None:
        return Decision(wait, stop, ev.t_global, None, None, None, None)
    ego, other = ev.scenario.agent(ev.ego), ev.scenario.agent(worst.other)
    crossing = _crossing(ego, other)
    if crossing is None:
        return Decision(wait, stop, ev.t_global, other.id, None, None, None, worst.max_int)
    t_ego, t_other = crossing
    first = "ego" if t_ego < t_other else other.id
    return Decision(wait, stop, ev.t_global, other.id, first, t_ego, t_other, worst.max_int)


def _crossing(ego, other) -> tuple[float, float] | None:
    """The times (s) the two agents pass the closest point of their paths, or
    None when the paths stay more than half their widths plus ``CROSS_MARGIN``
    apart. Each ego point's nearest opponent point, by a k-d tree."""
    from scipy.spatial import cKDTree

    d, nearest = cKDTree(np.stack((other.x, other.y), -1)).query(np.stack((ego.x, ego.y), -1))
    i = int(np.argmin(d))
    if d[i] > (ego.width + other.width) / 2 + CROSS_MARGIN:
        return None
    return float(ego.t[i]), float(other.t[nearest[i]])

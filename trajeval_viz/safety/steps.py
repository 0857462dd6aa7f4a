"""Model steps between two samples of two agents, and the certified search for contacts in them.

Model between two samples (of the ego, and of an opponent aligned on the ego's
time grid): position, speed and heading vary linearly in time, the heading on
the shorter arc; the zone at time t is :func:`~.zone.safety_zone` of the
interpolated state, so ``rx = length/2 + ttc_th * v(t)`` changes with the speed.

Lipschitz bound. Every point of a zone ``c(t) + R(theta(t)) diag(rx(t), ry) w``
(``|w| <= 1``) moves at most at ``S = |c'| + |theta'| r_max + |rx'|`` (``r_max``
the largest semi-axis over the step, reached at an end since rx is linear), so
the distance D(t) between two zones, which depends on their relative position
only, changes at most at ``L = |c2' - c1'| + sum over both of (|theta'| r_max +
|rx'|)`` and, on a piece [a, b] of a step where both ends are separated,
``D(t) >= (D(a) + D(b) - L (b - a)) / 2``. The overlap area changes at most at
``perimeter * L <= 2 pi min(r_max1, r_max2) L``.

Search (:func:`refine`): a piece whose bound is positive is contact-free; the
others are cut into ``split`` equal parts (all pieces of all steps in one
batched call of the value function per level) until each is proved free, or
the stop rule records a contact: a piece ``TIME_TOL`` wide whose bound is still
not positive (a sign change of Int, or a graze within ``L * TIME_TOL / 2`` of
touching: conservative), and every piece at once when more than ``MAX_PIECES``
are undecided (conservative too).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .bounds import gap_lower_bound, refined_upper_bound
from .exact import exact_interaction
from .zone import Array, Ellipse, safety_zone, semi_axes

# a sample step longer than this many of a track's usual steps is a gap in its data:
# no model step bridges it
MAX_GAP_STEPS = 2.5
TIME_TOL = 1e-7  # s, width at which the contact search stops
MAX_PIECES = 200_000  # undecided pieces at once; beyond, all count as contacts (conservative)


@dataclass(frozen=True)
class AgentStates:
    """Sampled states of one agent (flat, (n,)): time (s), x, y (m), heading (rad),
    speed (m/s); footprint length, width (m, scalars or (n,))."""

    t: Array
    x: Array
    y: Array
    heading: Array
    speed: Array
    length: Array
    width: Array


def _wrap(a: Array) -> Array:
    """Angle differences on the shorter arc, in [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


class Steps:
    """Flat batch of model steps (k,): the steps ``lo -> lo + 1`` of two agents
    sampled at the same times, with both agents' start states and increments,
    start time ``t0`` and duration ``h`` (s), and the Lipschitz constants ``lip``
    (m per unit fraction of the step) and ``lip_area`` (m² per unit fraction)."""

    def __init__(
        self, ego: AgentStates, opp: AgentStates, lo: np.ndarray, ttc: float, d_safe: float
    ):
        hi = lo + 1
        self.t0 = ego.t[lo]
        self.h = ego.t[hi] - ego.t[lo]
        self.ttc, self.d_safe = ttc, d_safe
        self.s = []
        for tr in (ego, opp):
            length = np.broadcast_to(tr.length, tr.t.shape)
            width = np.broadcast_to(tr.width, tr.t.shape)
            start = (tr.x[lo], tr.y[lo], tr.heading[lo], tr.speed[lo])
            delta = (
                tr.x[hi] - tr.x[lo],
                tr.y[hi] - tr.y[lo],
                _wrap(tr.heading[hi] - tr.heading[lo]),
                tr.speed[hi] - tr.speed[lo],
            )
            self.s.append((start, delta, length[lo], width[lo]))
        rate, rmax = [], []
        for tr, (_, (_dx, _dy, dth, dv), length, width) in zip((ego, opp), self.s, strict=True):
            rx, ry = semi_axes(length, width, np.maximum(tr.speed[lo], tr.speed[hi]), ttc, d_safe)
            r = np.maximum(rx, ry)
            rmax.append(r)
            rate.append(np.abs(dth) * r + ttc * np.abs(dv))  # turning and growing, per fraction
        # D depends on the relative position only: the centres count by their relative motion
        (_, (ex, ey, _, _), _, _), (_, (ox, oy, _, _), _, _) = self.s
        self.lip = np.hypot(ox - ex, oy - ey) + rate[0] + rate[1]  # m per unit fraction
        self.lip_area = 2 * np.pi * np.minimum(rmax[0], rmax[1]) * self.lip  # m^2 per fraction

    def zones(self, i: np.ndarray, f: Array) -> tuple[Ellipse, Ellipse]:
        """Both agents' zones at fraction f of steps i (flat)."""
        out = []
        for (x, y, th, v), (dx, dy, dth, dv), length, width in self.s:
            out.append(
                safety_zone(
                    x[i] + f * dx[i],
                    y[i] + f * dy[i],
                    th[i] + f * dth[i],
                    np.maximum(v[i] + f * dv[i], 0.0),
                    length[i],
                    width[i],
                    self.ttc,
                    self.d_safe,
                )
            )
        return out[0], out[1]

    def value(self, i: np.ndarray, f: Array) -> Array:
        """Exact Int at fraction f of steps i (flat)."""
        if i.size == 0:
            return np.zeros(0)
        e1, e2 = self.zones(i, f)
        return exact_interaction(e1, e2).value

    def gap_value(self, i: np.ndarray, f: Array) -> Array:
        """Int at fraction f of steps i where the zones overlap, else a value in
        [-D, 0): ``-F``, F > 0 a separating-axis gap (three cheap axes, then a few
        Newton steps on the best, :mod:`.bounds`), where one separates them (a
        lower bound on D is all the Lipschitz bound needs), else the exact Int."""
        e1, e2 = self.zones(i, f)
        out = -gap_lower_bound(e1, e2)
        near = np.flatnonzero(out >= 0)
        if near.size:
            out[near] = np.minimum(refined_upper_bound(e1[near], e2[near]), 0.0)
            near = near[out[near] >= 0]
        if near.size:
            out[near] = exact_interaction(e1[near], e2[near]).value
        return out


class StopRule(Protocol):
    """What a contact search records, and which of its pieces still matter."""

    def open(self, idx: np.ndarray, a: Array, fb: Array) -> np.ndarray:
        """(n,) bool: pieces (step idx, start fraction a, value fb at their end)
        whose contact could still change what is recorded."""
        ...

    def contact(self, idx: np.ndarray, a: Array, b: Array) -> None:
        """Record a contact in each piece [a, b] of steps idx."""
        ...

    def overlap(self, idx: np.ndarray) -> None:
        """Record that steps idx overlap at a point inside them."""
        ...


class FirstContact:
    """Stop rule: the first time of contact in each of ``n`` steps (``time``, s;
    inf where none), a contact timed at the middle of its ``TIME_TOL`` piece."""

    def __init__(self, steps: Steps, time: Array):
        self.steps, self.time = steps, time

    def open(self, idx: np.ndarray, a: Array, fb: Array) -> np.ndarray:
        st = self.steps
        # pieces after the earliest sign change of their step, or after a contact
        # found in it, do not matter
        definite = fb >= 0
        earliest = np.full(st.h.size, np.inf)
        np.minimum.at(earliest, idx[definite], a[definite])
        keep = a <= earliest[idx]
        return keep & (~np.isfinite(self.time[idx]) | (st.t0[idx] + a * st.h[idx] < self.time[idx]))

    def contact(self, idx: np.ndarray, a: Array, b: Array) -> None:
        st = self.steps
        np.minimum.at(self.time, idx, st.t0[idx] + 0.5 * (a + b) * st.h[idx])

    def overlap(self, idx: np.ndarray) -> None:
        """Nothing: the piece ending at the overlapping point holds the contact."""


class AnyContact:
    """Stop rule: whether each group (``touch``, bool, by ``group[step]``) has a
    contact in any of its steps; no contact is timed."""

    def __init__(self, group: np.ndarray, touch: np.ndarray):
        self.group, self.touch = group, touch

    def open(self, idx: np.ndarray, a: Array, fb: Array) -> np.ndarray:
        return ~self.touch[self.group[idx]]

    def contact(self, idx: np.ndarray, a: Array, b: Array) -> None:
        self.touch[self.group[idx]] = True

    def overlap(self, idx: np.ndarray) -> None:
        self.touch[self.group[idx]] = True


def refine(
    steps: Steps,
    idx: np.ndarray,
    fa: Array,
    fb: Array,
    value: Callable[[np.ndarray, Array], Array],
    split: int,
    stop: StopRule,
) -> None:
    """Search the steps idx (n,), with Int fa < 0 at their starts and fb at their
    ends (values of ``value``), for contacts, recorded by ``stop``.

    Each level keeps the pieces ``stop`` leaves open whose Lipschitz bound does
    not prove them free (or that end at Int >= 0), records a contact in those
    ``TIME_TOL`` wide (or in all, past ``MAX_PIECES``), and cuts the others into
    ``split`` equal parts, ``value(steps, fractions)`` (Int where the zones
    overlap, a value in [-D, 0) elsewhere) evaluated at every inner point in one
    batch. Zero-length steps hold no contact between their ends."""
    keep = steps.h[idx] > 0
    idx, fa, fb = idx[keep], fa[keep], fb[keep]
    a, b = np.zeros(idx.size), np.ones(idx.size)
    j = np.arange(1, split)[:, None] / split  # inner points of a piece, in its fraction
    while idx.size:
        w = b - a
        keep = stop.open(idx, a, fb) & ((fb >= 0) | ((-fa - fb - steps.lip[idx] * w) / 2 <= 0))
        idx, a, b, fa, fb, w = (z[keep] for z in (idx, a, b, fa, fb, w))
        done = (w * steps.h[idx] <= TIME_TOL) | (idx.size > MAX_PIECES)
        if done.any():
            stop.contact(idx[done], a[done], b[done])
            idx, a, b, fa, fb = (z[~done] for z in (idx, a, b, fa, fb))
            keep = stop.open(idx, a, fb)
            idx, a, b, fa, fb = (z[keep] for z in (idx, a, b, fa, fb))
        if not idx.size:
            break
        m = a + j * (b - a)  # (split - 1, n)
        inner = np.tile(idx, split - 1)
        fm = value(inner, m.ravel()).reshape(m.shape)
        stop.overlap(inner[fm.ravel() >= 0])
        ends, values = np.vstack((a, m, b)), np.vstack((fa, fm, fb))
        idx = np.tile(idx, split)
        a, b = ends[:-1].ravel(), ends[1:].ravel()
        fa, fb = values[:-1].ravel(), values[1:].ravel()
        # a piece starting inside an overlap: the contact is in an earlier one
        keep = fa < 0
        idx, a, b, fa, fb = (z[keep] for z in (idx, a, b, fa, fb))

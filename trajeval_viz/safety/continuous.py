"""Certified continuous-time contact and the supremum of the exact Int between samples.

Model between two samples, and the Lipschitz bounds on the distance D and the
overlap area over a step: :mod:`.steps`. Contact: every step whose ends are
both separated and whose bound is not positive, or whose end overlaps, goes
through the piece search :func:`.steps.refine` (halving, the exact Int),
which times each step's first contact (bisected to ``TIME_TOL``; a graze
within ``L * TIME_TOL / 2`` of touching counts as a contact, conservative; so
do all pieces at once if more than ``MAX_PIECES`` are undecided).

Supremum: the same bounds prune steps that cannot beat the best Int found so
far (branch and bound, ``SUP_LEVELS`` halvings, evaluating every surviving
piece's midpoint), then a golden-section search (until the pieces are
``SUP_TIME_TOL`` wide) refines the surviving pieces next to each pair's best
point. Assumed, not certified: Int is unimodal there, and
no other surviving piece holds a higher interior peak than its sampled points
show (the bounds only say such a peak is possible).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .exact import exact_interaction
from .steps import AgentStates, FirstContact, Steps, refine
from .zone import Array, safety_zone

SUP_LEVELS = 3
SUP_TIME_TOL = 1e-5  # s, width at which golden section stops
_GOLD = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class ContinuousResult:
    """Per pair: sup of exact Int over its span and its time, the first contact time
    (None if none), and whether a contact falls between two samples that the
    chosen method's sampled Int shows both negative."""

    sup_int: float | None
    sup_int_t: float | None
    first_contact_t: float | None
    missed_contact: bool

    def to_dict(self) -> dict:
        return {
            "sup_int": self.sup_int,
            "sup_int_t": self.sup_int_t,
            "first_contact_t": self.first_contact_t,
            "missed_contact": self.missed_contact,
        }


def exact_values(ego: AgentStates, opp: AgentStates, ttc: float, d_safe: float) -> Array:
    """Exact Int at the samples."""
    e1 = safety_zone(ego.x, ego.y, ego.heading, ego.speed, ego.length, ego.width, ttc, d_safe)
    e2 = safety_zone(opp.x, opp.y, opp.heading, opp.speed, opp.length, opp.width, ttc, d_safe)
    return exact_interaction(e1.ravel(), e2.ravel()).value


def _upper(lip: Array, lip_area: Array, fa: Array, fb: Array, w: Array) -> Array:
    """Upper bound on Int over a piece of width w (fraction) with end values fa, fb."""
    gap_lb = (-fa - fb - lip * w) / 2
    separated = (fa < 0) & (fb < 0) & (gap_lb > 0)
    both = (fa >= 0) & (fb >= 0)
    area_ub = np.where(
        both, (fa + fb + lip_area * w) / 2, np.maximum(np.maximum(fa, fb), 0.0) + lip_area * w
    )
    return np.where(separated, -gap_lb, area_ub)


def continuous_pairs(
    ego: AgentStates,
    opp: AgentStates,
    pair: np.ndarray,
    pairs: int,
    sampled: Array,
    ttc: float,
    d_safe: float,
    link: np.ndarray,
    exact: Array | None = None,
) -> list[ContinuousResult]:
    """Continuous-time facts of ``pairs`` pairs whose samples are concatenated.

    ego, opp: the two agents' states at the same times, flat (n,), pair by pair in
    time order; pair (n,) the pair index of each sample; sampled (n,) the chosen
    method's Int at the samples; exact (n,) the exact Int there (computed if None).
    link (n - 1,): whether samples k and k + 1 are one step of the model (same
    pair, consecutive on the ego's grid).
    """
    v = exact_values(ego, opp, ttc, d_safe) if exact is None else np.asarray(exact, float)
    lo = np.flatnonzero(link & (pair[1:] == pair[:-1]) & (np.diff(ego.t) > 0))
    st = Steps(ego, opp, lo, ttc, d_safe)
    sp = pair[lo]
    va, vb = v[lo], v[lo + 1]

    # --- contacts -------------------------------------------------------------
    contact_t = np.full(lo.size, np.inf)  # first contact in each step
    contact_t[va >= 0] = st.t0[va >= 0]
    search = np.flatnonzero((va < 0) & ((vb >= 0) | ((-va - vb - st.lip) / 2 <= 0)))
    refine(st, search, va[search], vb[search], st.value, 2, FirstContact(st, contact_t))

    first = np.full(pairs, np.inf)
    np.minimum.at(first, pair[v >= 0], ego.t[v >= 0])
    np.minimum.at(first, sp, contact_t)
    missed = np.zeros(pairs, bool)
    hidden = (sampled[lo] < 0) & (sampled[lo + 1] < 0) & np.isfinite(contact_t)
    missed[sp[hidden]] = True

    # --- supremum -------------------------------------------------------------
    best = np.full(pairs, -np.inf)
    np.maximum.at(best, pair, v)
    best_t = np.full(pairs, np.nan)
    _argmax_into(best, best_t, pair, v, ego.t)
    touched = np.isfinite(contact_t) & (va < 0) & (vb < 0)  # a contact between negative ends
    for k in np.flatnonzero(touched):
        if best[sp[k]] < 0:
            best[sp[k]], best_t[sp[k]] = 0.0, contact_t[k]
    _supremum(st, sp, va, vb, best, best_t)

    out = []
    for k in range(pairs):
        has = np.isfinite(best[k])
        out.append(
            ContinuousResult(
                float(best[k]) if has else None,
                float(best_t[k]) if has else None,
                float(first[k]) if np.isfinite(first[k]) else None,
                bool(missed[k]),
            )
        )
    return out


def _argmax_into(best, best_t, group, values, times) -> None:
    hit = np.flatnonzero(values == best[group])
    best_t[group[hit[::-1]]] = times[hit[::-1]]  # the earliest on ties


def _supremum(st: Steps, sp: np.ndarray, va: Array, vb: Array, best: Array, best_t: Array):
    """Raise best/best_t per pair to the supremum of Int over its steps."""
    idx = np.arange(sp.size)
    a, b, fa, fb = np.zeros(idx.size), np.ones(idx.size), va.copy(), vb.copy()
    for level in range(SUP_LEVELS + 1):
        ub = _upper(st.lip[idx], st.lip_area[idx], fa, fb, b - a)
        keep = ub > best[sp[idx]] + 1e-12 * np.abs(best[sp[idx]])
        idx, a, b, fa, fb = (z[keep] for z in (idx, a, b, fa, fb))
        if level == SUP_LEVELS or not idx.size:
            break
        m = 0.5 * (a + b)
        fm = st.value(idx, m)
        _raise(best, best_t, sp[idx], fm, st.t0[idx] + m * st.h[idx])
        idx = np.concatenate((idx, idx))
        a, b = np.concatenate((a, m)), np.concatenate((m, b))
        fa, fb = np.concatenate((fa, fm)), np.concatenate((fm, fb))
    # golden section on the pieces next to (or around) each pair's best point so far
    ta, tb = st.t0[idx] + a * st.h[idx], st.t0[idx] + b * st.h[idx]
    bt = best_t[sp[idx]]
    near = (np.abs(ta - bt) <= 1e-12 * (1 + np.abs(bt))) | (
        np.abs(tb - bt) <= 1e-12 * (1 + np.abs(bt))
    )
    near |= (ta < bt) & (bt < tb)
    idx, a, b = idx[near], a[near], b[near]
    if not idx.size:
        return
    x1, x2 = b - _GOLD * (b - a), a + _GOLD * (b - a)
    f1, f2 = st.value(idx, x1), st.value(idx, x2)
    widest = float(np.max((b - a) * st.h[idx]))
    for _ in range(max(0, int(np.ceil(np.log(SUP_TIME_TOL / widest) / np.log(_GOLD))))):
        right = f2 > f1  # the maximum lies in [x1, b]
        a, b = np.where(right, x1, a), np.where(right, b, x2)
        new = np.where(right, a + _GOLD * (b - a), b - _GOLD * (b - a))
        fn = st.value(idx, new)
        x1, x2 = np.where(right, x2, new), np.where(right, new, x1)
        f1, f2 = np.where(right, f2, fn), np.where(right, fn, f1)
    for x, f in ((x1, f1), (x2, f2)):
        _raise(best, best_t, sp[idx], f, st.t0[idx] + x * st.h[idx])


def _raise(best, best_t, group, values, times) -> None:
    """best[g] = max(best[g], values) with the time of the new maximum."""
    cand = np.full(best.size, -np.inf)
    np.maximum.at(cand, group, values)
    better = np.flatnonzero(cand > best)
    if better.size:
        hit = np.flatnonzero(values == cand[group])
        tt = np.full(best.size, np.nan)
        tt[group[hit[::-1]]] = times[hit[::-1]]
        best[better], best_t[better] = cand[better], tt[better]

"""The interaction indicator Int(t) of two safety zones.

``Int = A`` (overlap area, m^2) where the zones overlap, ``-D`` (gap, m)
where they do not. Three methods share one result type:

* ``"paper"``: the published sampled algorithm with the bidirectional overlap
  test (see :mod:`trajeval_viz.safety.paper`);
* ``"paper-literal"``: the same with the one-directional test as published;
* ``"exact"``: exact overlap, area and gap (see :mod:`trajeval_viz.safety.exact`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .bounds import (
    centre_line_gap,
    circle_gap,
    interaction_upper_bound,
    refined_upper_bound,
)
from .exact import exact_interaction
from .paper import sampled_interaction, sampled_values
from .zone import Array, Ellipse

Method = Literal["paper", "paper-literal", "exact"]
# Newton-refine the axes of pairs no cheap axis separates only in batches this large:
# the refinement costs a fixed ~0.5 ms (a dozen steps of numpy calls), and on the
# optimizer's swarms (up to ~800 such pairs per call) it saved no measurable
# evaluation time (the exact values of the pairs it separates are cheap)
REFINE_MIN_PAIRS = 2048
METHODS: tuple[str, ...] = ("paper", "paper-literal", "exact")


@dataclass(frozen=True)
class Interaction:
    """Int of a batch of ego/opponent pairs; array fields have the batch shape.

    overlap: bool. area: A in m^2 (0 where separated). distance: D in m (0 where
    overlapping). value: Int = area if overlap else -distance. n_v, n_o:
    ``(*shape, 2)`` end points of the gap segment on the ego and opponent zone
    (NaN where overlapping).
    """

    overlap: np.ndarray
    area: Array
    distance: Array
    value: Array
    n_v: Array
    n_o: Array
    method: str
    samples: int
    ego: Ellipse = field(repr=False)
    opp: Ellipse = field(repr=False)
    _vertex_rows: np.ndarray = field(repr=False)  # sorted flat pair indices with vertices
    _vertices: Array = field(repr=False)  # (H, K, 2), NaN-padded
    _vertex_count: np.ndarray = field(repr=False)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.value.shape

    def __getitem__(self, sl: slice) -> Interaction:
        """The pairs ``sl`` (a slice with step 1) of a one-dimensional batch, without
        recomputing anything."""
        if len(self.shape) != 1 or not isinstance(sl, slice) or sl.step not in (None, 1):
            raise TypeError("Interaction slicing takes a unit-step slice of a 1-D batch")
        start, stop, _ = sl.indices(self.shape[0])
        keep = (self._vertex_rows >= start) & (self._vertex_rows < stop)
        return Interaction(
            self.overlap[sl],
            self.area[sl],
            self.distance[sl],
            self.value[sl],
            self.n_v[sl],
            self.n_o[sl],
            self.method,
            self.samples,
            self.ego[sl],
            self.opp[sl],
            self._vertex_rows[keep] - start,
            self._vertices[keep],
            self._vertex_count[keep],
        )

    def polygon(self, index: int | tuple[int, ...] = ()) -> Array:
        """CCW vertices (k, 2) of the intersection polygon of one pair (k = 0 if none).

        Paper methods: the inside samples, as the area was computed. Exact: the
        exact crossings plus boundary samples of each ellipse inside the other
        (``samples`` per ellipse), drawn for display only.
        """
        flat = int(np.ravel_multi_index(np.atleast_1d(index), self.shape)) if self.shape else 0
        row = int(np.searchsorted(self._vertex_rows, flat))
        if row == len(self._vertex_rows) or self._vertex_rows[row] != flat:
            vertices = np.zeros((0, 2))
        else:
            vertices = self._vertices[row, : self._vertex_count[row]]
        if self.method != "exact":
            return vertices.copy()
        if not np.ravel(self.overlap)[flat]:
            return np.zeros((0, 2))
        e1, e2 = self.ego.ravel()[flat : flat + 1], self.opp.ravel()[flat : flat + 1]
        p1, p2 = e1.boundary(self.samples)[0], e2.boundary(self.samples)[0]
        pts = np.concatenate((p1[e2.contains(p1)], p2[e1.contains(p2)], vertices))
        if len(pts) < 3:
            return np.zeros((0, 2))
        rel = pts - pts.mean(axis=0)
        return pts[np.argsort(np.arctan2(rel[:, 1], rel[:, 0]))]


def interaction(
    ego: Ellipse, opp: Ellipse, samples: int = 64, method: Method = "paper"
) -> Interaction:
    """Int for every ego/opponent pair of the broadcast batch of ``ego`` and ``opp``.

    samples: N boundary samples per ellipse (paper methods; exact uses it only
    to draw the polygon). method: ``"paper"``, ``"paper-literal"`` or ``"exact"``.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    if int(samples) != samples or samples < 3:
        raise ValueError(f"samples must be an integer >= 3, got {samples!r}")
    samples = int(samples)
    try:
        shape = np.broadcast_shapes(ego.shape, opp.shape)
    except ValueError:
        raise ValueError(
            f"interaction: ego {ego.shape} and opp {opp.shape} batches do not broadcast"
        ) from None
    e1, e2 = ego.broadcast_to(shape).ravel(), opp.broadcast_to(shape).ravel()
    if method == "exact":
        r = exact_interaction(e1, e2)
        rows = np.arange(r.overlap.size)
        vertices, count = r.crossings, np.sum(np.isfinite(r.crossings[..., 0]), axis=1)
    else:
        r = sampled_interaction(e1, e2, samples, literal=method == "paper-literal")
        rows, vertices, count = r.polygon_rows, r.polygon, r.polygon_size
    value = r.value
    return Interaction(
        overlap=r.overlap.reshape(shape),
        area=r.area.reshape(shape),
        distance=r.distance.reshape(shape),
        value=value.reshape(shape),
        n_v=r.n_v.reshape(shape + (2,)),
        n_o=r.n_o.reshape(shape + (2,)),
        method=method,
        samples=samples,
        ego=e1,
        opp=e2,
        _vertex_rows=rows,
        _vertices=vertices,
        _vertex_count=count,
    )


def max_interaction(
    ego: Ellipse,
    opp: Ellipse,
    group: np.ndarray,
    groups: int,
    samples: int = 64,
    method: Method = "paper",
    at_least: Array | None = None,
) -> Array:
    """The largest Int over the pairs of each group, shape (groups,) (-inf if empty).

    ego, opp: flat batches (B,); group: (B,) integers in [0, groups); at_least:
    (groups,) values already known to be reached (by other pairs), which the
    result includes. The values are those of
    ``np.maximum.at(at_least, group, interaction(ego, opp).value)``, but
    only pairs that can hold a group's maximum are evaluated, using the upper
    bounds on Int of :mod:`.bounds`: each group's pair of nearest bounding
    circles gives a first maximum; the pairs whose circle bound beats it get
    the separating-axis bound, refined where it does not prove them disjoint;
    then each group's pair of largest bound is evaluated, and after it every
    pair whose bound still beats its group's maximum. Pairs proven disjoint
    need only their gap.
    """
    group = np.asarray(group)
    if group.shape != ego.shape or ego.shape != opp.shape or len(ego.shape) != 1:
        raise ValueError(
            f"max_interaction: ego {ego.shape}, opp {opp.shape} and group {group.shape} "
            "must be flat batches of one length"
        )
    if group.size and (group.dtype.kind not in "iu" or group.min() < 0 or group.max() >= groups):
        raise ValueError(f"max_interaction: group must hold integers in [0, {groups})")
    best = np.full(groups, -np.inf) if at_least is None else np.array(at_least, dtype=np.float64)
    if best.shape != (groups,):
        raise ValueError(f"max_interaction: at_least has shape {best.shape}, expected ({groups},)")
    if group.size == 0:
        return best
    circles = circle_gap(ego, opp)
    coarse = np.where(circles > 0, -circles, np.inf)  # Int <= coarse
    first = _group_top(-circles, group, groups) & may_beat(coarse, best[group])
    rows = np.flatnonzero(first)
    np.maximum.at(best, group[rows], pair_values(ego[rows], opp[rows], samples, method))
    rows = np.flatnonzero(~first & may_beat(coarse, best[group]))
    bounded_max(best, group[rows], ego[rows], opp[rows], samples, method)
    return best


def bounded_max(
    best: Array,
    group: np.ndarray,
    ego: Ellipse,
    opp: Ellipse,
    samples: int,
    method: Method,
    first: bool = True,
) -> None:
    """``best[group] = max(best[group], Int)`` over flat batches of pairs (in place),
    evaluating only the pairs whose bound can beat their group's maximum: the
    separating-axis bound, refined where it does not prove the pair disjoint;
    then each group's pair of largest bound, then every pair whose bound still
    beats its group's maximum. Pairs proven disjoint need only their gap.
    ``first=False`` skips the first of these stages (for a caller whose ``best``
    already holds such pairs' values: one batch fewer)."""
    if group.size == 0:
        return
    bound = interaction_upper_bound(ego, opp)
    rows = np.flatnonzero(may_beat(bound, best[group]))
    bound = bound[rows]
    near = bound >= 0  # not proven disjoint
    if method != "exact" and np.count_nonzero(near) >= REFINE_MIN_PAIRS:
        pick = rows[near]
        bound[near] = np.minimum(bound[near], refined_upper_bound(ego[pick], opp[pick]))
    if not first:
        keep = may_beat(bound, best[group[rows]])
        r, b = rows[keep], bound[keep]
        if r.size:
            value = pair_values(ego[r], opp[r], samples, method, separated=b < 0)
            np.maximum.at(best, group[r], value)
        return
    top = _group_top(bound, group[rows], best.size)
    # and each group's separated pair of the least centre-line gap: the bound -F is
    # a poor guide to the published D (often several times F), the centre-line
    # gap a good one, so the maximum it finds first rules out far more pairs
    sep = bound < 0
    if method != "exact" and sep.any():
        est = np.full(rows.size, -np.inf)
        pick = rows[sep]
        est[sep] = -centre_line_gap(ego[pick], opp[pick])
        top |= _group_top(est, group[rows], best.size) & sep
    for chosen in (top, ~top):
        r, b = rows[chosen], bound[chosen]
        keep = may_beat(b, best[group[r]])
        r, b = r[keep], b[keep]
        if r.size:
            value = pair_values(ego[r], opp[r], samples, method, separated=b < 0)
            np.maximum.at(best, group[r], value)


def pair_values(
    ego: Ellipse, opp: Ellipse, samples: int, method: Method, separated: np.ndarray | None = None
) -> Array:
    """Int of flat batches of pairs, ``interaction(ego, opp, samples, method).value``;
    ``separated`` pairs (proven disjoint by a separating axis) need only the gap."""
    if method == "exact":
        return interaction(ego, opp, samples, method).value
    return sampled_values(ego, opp, samples, method == "paper-literal", separated)


def _group_top(values: Array, group: np.ndarray, groups: int) -> np.ndarray:
    """Where each value is its group's largest (ties all count)."""
    top = np.full(groups, -np.inf)
    np.maximum.at(top, group, values)
    return values == top[group]


def may_beat(bound: Array, best: Array) -> np.ndarray:
    """Where a pair with ``Int <= bound`` could exceed ``best`` (with a margin for
    rounding, so that a pair whose bound equals the best is still evaluated)."""
    return bound > best - 1e-9 * np.abs(best) - 1e-12

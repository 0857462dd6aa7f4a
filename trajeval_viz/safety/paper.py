"""The published sampled algorithm for the overlap area A and the gap D.

Each ellipse is sampled at N boundary points at angles 2*pi*n/N.

* Overlap, ``literal=True`` (as published): some opponent sample lies inside
  the ego ellipse. ``literal=False`` (our documented correction) also counts an
  ego sample inside the opponent, or either centre inside the other ellipse, so
  that an ego zone lying inside the opponent's is detected.
* Area A: the samples of each ellipse lying inside the other, sorted
  counter-clockwise by angle around their centroid, closed by the shoelace
  formula.
* Gap D: with the unit centre-to-centre vector ``d = (c_o - c_v)/|c_o - c_v|``
  and the unit vectors ``d_n = (P_n - c)/|P_n - c|`` from each centre to its
  samples, N_v is the ego sample minimising ``|d_n - d|`` and N_o the opponent
  sample minimising ``|d_n + d|`` (the radial projections of the centre line);
  ``D = |N_o - N_v|``.

All arrays are flat batches of B pairs; nothing here loops over pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .zone import Array, Ellipse


@dataclass(frozen=True)
class SampledResult:
    """Flat results for B pairs. polygon: (B, 2N, 2) CCW vertices, first
    ``polygon_size`` valid; n_v, n_o: (B, 2) gap end points (NaN if overlapping)."""

    overlap: np.ndarray
    area: Array
    distance: Array
    polygon: Array
    polygon_size: np.ndarray
    n_v: Array
    n_o: Array


def sampled_interaction(ego: Ellipse, opp: Ellipse, samples: int, literal: bool) -> SampledResult:
    """Run the paper's algorithm on flat batches ``ego``, ``opp`` of shape (B,)."""
    if samples < 3:
        raise ValueError(f"samples must be >= 3, got {samples}")
    pv = ego.boundary(samples)  # (B, N, 2)
    po = opp.boundary(samples)
    opp_in_ego = ego.contains(po, expand=True)  # (B, N)
    ego_in_opp = opp.contains(pv, expand=True)
    overlap = opp_in_ego.any(axis=1)
    if not literal:
        centre_v = np.stack((ego.cx, ego.cy), axis=-1)
        centre_o = np.stack((opp.cx, opp.cy), axis=-1)
        overlap |= ego_in_opp.any(axis=1) | opp.contains(centre_v) | ego.contains(centre_o)

    batch = overlap.shape[0]
    area = np.zeros(batch)
    polygon = np.full((batch, 2 * samples, 2), np.nan)
    polygon_size = np.zeros(batch, dtype=np.int64)
    hit = np.flatnonzero(overlap)
    if hit.size:
        pts = np.concatenate((pv[hit], po[hit]), axis=1)  # (H, 2N, 2)
        inside = np.concatenate((ego_in_opp[hit], opp_in_ego[hit]), axis=1)
        area[hit], polygon[hit], polygon_size[hit] = _shoelace_of_inside(pts, inside)

    distance = np.zeros(batch)
    n_v = np.full((batch, 2), np.nan)
    n_o = np.full((batch, 2), np.nan)
    gap = np.flatnonzero(~overlap)
    if gap.size:
        distance[gap], n_v[gap], n_o[gap] = _radial_gap(ego[gap], opp[gap], pv[gap], po[gap])
    return SampledResult(overlap, area, distance, polygon, polygon_size, n_v, n_o)


def _shoelace_of_inside(pts: Array, inside: np.ndarray) -> tuple[Array, Array, np.ndarray]:
    """Shoelace area of the masked points sorted CCW around their centroid.

    pts: (H, K, 2); inside: (H, K) bool. Returns area (H,), the sorted points
    (H, K, 2) with invalid rows NaN at the end, and the count (H,).
    """
    count = inside.sum(axis=1)
    weights = inside / np.maximum(count, 1)[:, None]
    centroid = np.einsum("hk,hkd->hd", weights, pts)
    rel = pts - centroid[:, None, :]
    angle = np.where(inside, np.arctan2(rel[..., 1], rel[..., 0]), np.inf)
    order = np.argsort(angle, axis=1, kind="stable")
    rel = np.take_along_axis(rel, order[..., None], axis=1)
    valid = np.take_along_axis(inside, order, axis=1)
    nxt = np.roll(rel, -1, axis=1)
    # the successor of the last valid vertex is the first one (closing edge)
    last = np.arange(rel.shape[1])[None, :] == (count - 1)[:, None]
    nxt = np.where(last[..., None], rel[:, :1, :], nxt)
    cross = rel[..., 0] * nxt[..., 1] - nxt[..., 0] * rel[..., 1]
    area = 0.5 * np.where(valid, cross, 0.0).sum(axis=1)
    sorted_pts = np.where(valid[..., None], rel + centroid[:, None, :], np.nan)
    return area, sorted_pts, count


def _radial_gap(ego: Ellipse, opp: Ellipse, pv: Array, po: Array) -> tuple[Array, Array, Array]:
    """D = |N_o - N_v| from the radial projections of the centre line. Shapes (G,), (G, 2)."""
    cv = np.stack((ego.cx, ego.cy), axis=-1)
    co = np.stack((opp.cx, opp.cy), axis=-1)
    delta = co - cv
    norm = np.hypot(delta[:, 0], delta[:, 1])
    # coincident centres always overlap in the corrected method; the literal
    # method can miss that, and then an arbitrary but fixed direction (+x) is used
    delta_unit = np.where(norm[:, None] > 0, delta / np.where(norm > 0, norm, 1.0)[:, None], [1, 0])
    n_v = _closest_direction(pv, cv, delta_unit)
    n_o = _closest_direction(po, co, -delta_unit)
    distance = np.hypot(*(n_o - n_v).T)
    return distance, n_v, n_o


def _closest_direction(samples: Array, centre: Array, direction: Array) -> Array:
    """The sample whose unit vector from ``centre`` is closest to ``direction``."""
    rel = samples - centre[:, None, :]
    unit = rel / np.hypot(rel[..., 0], rel[..., 1])[..., None]
    miss = unit - direction[:, None, :]
    index = np.argmin(miss[..., 0] ** 2 + miss[..., 1] ** 2, axis=1)
    return np.take_along_axis(samples, index[:, None, None], axis=1)[:, 0, :]

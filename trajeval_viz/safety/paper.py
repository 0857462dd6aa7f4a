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

from .bounds import gap_lower_bound
from .zone import Array, Ellipse


@dataclass(frozen=True)
class SampledResult:
    """Flat results for B pairs. polygon: (H, K <= 2N, 2) CCW vertices of the H
    overlapping pairs ``polygon_rows`` (sorted), first ``polygon_size`` valid;
    n_v, n_o: (B, 2) gap end points (NaN if overlapping)."""

    overlap: np.ndarray
    area: Array
    distance: Array
    polygon_rows: np.ndarray
    polygon: Array
    polygon_size: np.ndarray
    n_v: Array
    n_o: Array


def sampled_interaction(ego: Ellipse, opp: Ellipse, samples: int, literal: bool) -> SampledResult:
    """Run the paper's algorithm on flat batches ``ego``, ``opp`` of shape (B,).

    Pairs with a positive :func:`~.bounds.gap_lower_bound` (separated on the
    centre line or a minor axis) have no sample inside the other ellipse, so
    they skip the inside tests; the result is the same as testing every sample.
    """
    if samples < 3:
        raise ValueError(f"samples must be >= 3, got {samples}")
    cos_phi, sin_phi = _sample_directions(samples)
    batch = ego.shape[0]
    overlap = np.zeros(batch, dtype=bool)
    area = np.zeros(batch)
    rows = np.zeros(0, dtype=np.int64)
    polygon = np.zeros((0, 2 * samples, 2))
    polygon_size = np.zeros(0, dtype=np.int64)

    near = np.flatnonzero(gap_lower_bound(ego, opp) <= 0)
    if near.size:
        v, o = ego[near], opp[near]
        opp_in_ego = _sample_levels(o, v, cos_phi, sin_phi) <= 1.0  # (H, N)
        ego_in_opp = _sample_levels(v, o, cos_phi, sin_phi) <= 1.0
        hit = opp_in_ego.any(axis=1)
        if not literal:
            hit |= ego_in_opp.any(axis=1)
            hit |= o.contains(np.stack((v.cx, v.cy), -1)) | v.contains(np.stack((o.cx, o.cy), -1))
        overlap[near] = hit
        h = np.flatnonzero(hit)
        if h.size:
            pts = np.concatenate((v[h].boundary(samples), o[h].boundary(samples)), axis=1)
            inside = np.concatenate((ego_in_opp[h], opp_in_ego[h]), axis=1)
            rows = near[h]
            area[rows], polygon, polygon_size = _shoelace_of_inside(pts, inside)

    distance = np.zeros(batch)
    n_v = np.full((batch, 2), np.nan)
    n_o = np.full((batch, 2), np.nan)
    gap = np.flatnonzero(~overlap)
    if gap.size:
        distance[gap], n_v[gap], n_o[gap] = _radial_gap(ego[gap], opp[gap], cos_phi, sin_phi)
    return SampledResult(overlap, area, distance, rows, polygon, polygon_size, n_v, n_o)


def _sample_directions(samples: int) -> tuple[Array, Array]:
    """cos and sin of the N sample angles 2*pi*n/N, (N,) each."""
    phi = 2.0 * np.pi * np.arange(samples) / samples
    return np.cos(phi), np.sin(phi)


def _sample_levels(src: Ellipse, dst: Ellipse, cos_phi: Array, sin_phi: Array) -> Array:
    """Implicit level of ``src``'s boundary samples in ``dst`` (<= 1 inside), (B, N).

    The samples map affinely into dst's unit frame: ``u = M (cos phi, sin phi) + b``.
    """
    alpha = src.theta - dst.theta
    ca, sa = np.cos(alpha), np.sin(alpha)
    m11, m12 = src.rx * ca / dst.rx, -src.ry * sa / dst.rx
    m21, m22 = src.rx * sa / dst.ry, src.ry * ca / dst.ry
    b = dst.unit_coords(np.stack((src.cx, src.cy), axis=-1))
    col = lambda v: v[:, None]  # noqa: E731
    u1 = col(m11) * cos_phi + col(m12) * sin_phi + col(b[:, 0])
    u2 = col(m21) * cos_phi + col(m22) * sin_phi + col(b[:, 1])
    return u1 * u1 + u2 * u2


def _shoelace_of_inside(pts: Array, inside: np.ndarray) -> tuple[Array, Array, np.ndarray]:
    """Shoelace area of the masked points sorted CCW around their centroid.

    pts: (H, K, 2); inside: (H, K) bool. Returns area (H,), the sorted points
    (H, k, 2) with k the largest count (the first ``count`` valid, the rest NaN)
    and the count (H,).
    """
    count = inside.sum(axis=1)
    weights = inside / np.maximum(count, 1)[:, None]
    gx = np.sum(weights * pts[..., 0], axis=1, keepdims=True)
    gy = np.sum(weights * pts[..., 1], axis=1, keepdims=True)
    x, y = pts[..., 0] - gx, pts[..., 1] - gy
    # sorted, the inside points come first: keep only as many columns as needed
    order = np.argsort(np.where(inside, np.arctan2(y, x), np.inf), axis=1)[:, : max(count.max(), 1)]
    x, y = np.take_along_axis(x, order, 1), np.take_along_axis(y, order, 1)
    valid = np.arange(x.shape[1])[None, :] < count[:, None]
    # the successor of the last valid vertex is the first one (closing edge)
    last = np.arange(x.shape[1])[None, :] == (count - 1)[:, None]
    x1 = np.where(last, x[:, :1], np.roll(x, -1, axis=1))
    y1 = np.where(last, y[:, :1], np.roll(y, -1, axis=1))
    area = 0.5 * np.sum(np.where(valid, x * y1 - x1 * y, 0.0), axis=1)
    sorted_pts = np.where(valid[..., None], np.stack((x + gx, y + gy), -1), np.nan)
    return area, sorted_pts, count


def radial_gap(ego: Ellipse, opp: Ellipse, samples: int) -> tuple[Array, Array, Array]:
    """The paper's gap D (m) of flat batches (G,) taken as separated, with N_v, N_o (G, 2)."""
    return _radial_gap(ego, opp, *_sample_directions(samples))


def _radial_gap(
    ego: Ellipse, opp: Ellipse, cos_phi: Array, sin_phi: Array
) -> tuple[Array, Array, Array]:
    """D = |N_o - N_v| from the radial projections of the centre line. Shapes (G,), (G, 2)."""
    dx, dy = opp.cx - ego.cx, opp.cy - ego.cy
    norm = np.hypot(dx, dy)
    # coincident centres always overlap in the corrected method; the literal
    # method can miss that, and then an arbitrary but fixed direction (+x) is used
    safe = np.where(norm > 0, norm, 1.0)
    ux, uy = np.where(norm > 0, dx / safe, 1.0), np.where(norm > 0, dy / safe, 0.0)
    n_v = _closest_direction(ego, ux, uy, cos_phi, sin_phi)
    n_o = _closest_direction(opp, -ux, -uy, cos_phi, sin_phi)
    return np.hypot(*(n_o - n_v).T), n_v, n_o


def _closest_direction(e: Ellipse, ux: Array, uy: Array, cos_phi: Array, sin_phi: Array) -> Array:
    """The sample whose unit vector from the centre is closest to (ux, uy), (G, 2).

    ``|d_n - d|^2 = 2 - 2 d_n.d``: the argmin is the sample maximising
    ``d_n.d``, i.e. the sample whose polar angle is nearest that of d. Polar
    angle grows with the sample angle, so it is one of the samples next to the
    parametric angle ``atan2(rx d_b, ry d_a)`` of d; four neighbours are
    compared (the lowest index wins ties, as an argmin over all N would).
    """
    n = cos_phi.size
    c, s = np.cos(e.theta), np.sin(e.theta)
    da, db = ux * c + uy * s, uy * c - ux * s
    target = np.mod(np.arctan2(e.rx * db, e.ry * da), 2 * np.pi)
    base = np.floor(target / (2 * np.pi / n)).astype(np.int64)
    index = np.sort(np.mod(base[:, None] + np.arange(-1, 3)[None, :], n), axis=1)
    lx, ly = e.rx[:, None] * cos_phi[index], e.ry[:, None] * sin_phi[index]
    dot = (lx * da[:, None] + ly * db[:, None]) / np.sqrt(lx * lx + ly * ly)
    best = np.argmax(dot, axis=1)[:, None]
    lx, ly = np.take_along_axis(lx, best, 1)[:, 0], np.take_along_axis(ly, best, 1)[:, 0]
    return np.stack((e.cx + c * lx - s * ly, e.cy + s * lx + c * ly), axis=-1)

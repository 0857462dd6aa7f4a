"""The published sampled algorithm for the overlap area A and the gap D.

Each ellipse is sampled at N boundary points at angles 2*pi*n/N.

* Overlap, ``literal=True`` (as published): some opponent sample lies inside
  the ego ellipse. ``literal=False`` (our documented correction) also counts an
  ego sample inside the opponent, or either centre inside the other ellipse, so
  that an ego zone lying inside the opponent's is detected.
* Area A: the samples of each ellipse lying inside the other, sorted
  counter-clockwise by angle around their centroid, closed by the shoelace
  formula.
* Gap D: ``P_v(m) = c_v + R(theta_v) diag(rx, ry) u/|u|``, u the point m in the
  ego ellipse's unit frame, is the radial projection of m onto the ego ellipse
  (``P_o`` likewise onto the opponent's). N_v = P_v(m_o) for the opponent
  sample m_o nearest its own projection, N_o = P_o(m_v) for the ego sample
  m_v nearest its projection, and ``D = |N_v - N_o|``: O(N) per pair. A sample
  at the other ellipse's centre has no projection and is skipped (only the
  literal test can call such a pair separated).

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
    basis = _sample_basis(samples)
    batch = ego.shape[0]
    overlap = np.zeros(batch, dtype=bool)
    area = np.zeros(batch)
    rows = np.zeros(0, dtype=np.int64)
    polygon = np.zeros((0, 2 * samples, 2))
    polygon_size = np.zeros(0, dtype=np.int64)

    near = np.flatnonzero(gap_lower_bound(ego, opp) <= 0)
    if near.size:
        v, o = ego[near], opp[near]
        opp_in_ego = _sample_levels(o, v, basis) <= 1.0  # (H, N)
        ego_in_opp = _sample_levels(v, o, basis) <= 1.0
        hit = opp_in_ego.any(axis=1)
        if not literal:
            hit |= ego_in_opp.any(axis=1)
            hit |= o.contains(np.stack((v.cx, v.cy), -1)) | v.contains(np.stack((o.cx, o.cy), -1))
        overlap[near] = hit
        h = np.flatnonzero(hit)
        if h.size:
            rows = near[h]
            area[rows], polygon, polygon_size = _inside_polygon(
                v[h], o[h], ego_in_opp[h], opp_in_ego[h], basis
            )

    distance = np.zeros(batch)
    n_v = np.full((batch, 2), np.nan)
    n_o = np.full((batch, 2), np.nan)
    gap = np.flatnonzero(~overlap)
    if gap.size:
        distance[gap], n_v[gap], n_o[gap] = _published_gap(ego[gap], opp[gap], basis)
    return SampledResult(overlap, area, distance, rows, polygon, polygon_size, n_v, n_o)


def _sample_basis(samples: int) -> Array:
    """Rows cos phi_n, sin phi_n and 1 for the N sample angles phi_n = 2*pi*n/N, (3, N):
    a sample of an ellipse in any affine frame is ``M @ basis`` with M (2, 3)."""
    phi = 2.0 * np.pi * np.arange(samples) / samples
    return np.stack((np.cos(phi), np.sin(phi), np.ones(samples)))


def _unit_map(src: Ellipse, dst: Ellipse) -> Array:
    """The affine map taking src's sample directions into dst's unit frame, (B, 2, 3):
    ``u = M @ (cos phi, sin phi, 1)`` (dimensionless)."""
    alpha = src.theta - dst.theta
    ca, sa = np.cos(alpha), np.sin(alpha)
    b = dst.unit_coords(np.stack((src.cx, src.cy), axis=-1))
    row1 = (src.rx * ca / dst.rx, -src.ry * sa / dst.rx, b[:, 0])
    row2 = (src.rx * sa / dst.ry, src.ry * ca / dst.ry, b[:, 1])
    return np.stack((np.stack(row1, -1), np.stack(row2, -1)), axis=1)


# samples per block of the (rows, N) work arrays: small enough to stay in cache, and
# to keep each matrix product single-threaded (threads only cost on a busy machine)
_BLOCK = 1 << 14


def _blocks(rows: int, samples: int) -> list[slice]:
    """Consecutive row slices of at most ``_BLOCK`` samples each (at least one row)."""
    step = max(1, _BLOCK // samples)
    return [slice(start, min(start + step, rows)) for start in range(0, rows, step)]


def _sample_levels(src: Ellipse, dst: Ellipse, basis: Array) -> Array:
    """Implicit level ``|u|^2`` of ``src``'s boundary samples in ``dst`` (<= 1 inside), (B, N)."""
    m = np.ascontiguousarray(_unit_map(src, dst).transpose(1, 0, 2))
    level = np.empty((m.shape[1], basis.shape[1]))
    blocks = _blocks(*level.shape)
    work = np.empty((blocks[0].stop if blocks else 0, basis.shape[1]))
    for rows in blocks:
        a, b = level[rows], work[: rows.stop - rows.start]
        np.matmul(m[0, rows], basis, out=a)
        np.matmul(m[1, rows], basis, out=b)
        a *= a
        b *= b
        a += b
    return level


def _inside_polygon(
    v: Ellipse, o: Ellipse, v_in: np.ndarray, o_in: np.ndarray, basis: Array
) -> tuple[Array, Array, np.ndarray]:
    """The paper's polygon: the inside samples sorted CCW by angle around their
    centroid (ascending atan2, from -pi), and its shoelace area.

    v_in, o_in: (H, N) which samples of v (of o) lie inside the other ellipse;
    basis: (3, N) rows cos phi, sin phi, 1. Returns the area (H,) in m^2, the
    vertices (H, K, 2) in m with K the largest count (the first ``count``
    valid, the rest NaN) and the count (H,).

    An arc merge, not a sort of all samples: every inside sample lies on the
    boundary of the convex overlap, so consecutive inside samples of one
    ellipse are consecutive in angle around the centroid. Each ellipse's inside
    samples are cut into arcs (runs of consecutive sample indices, also cut
    where the angle wraps at -pi); the arcs of a pair (at most four, and the
    cuts) are put in order of their first angle. Rows where that order is not
    sorted (two crossings between neighbouring samples, ties, or no overlap
    geometry) are sorted instead.
    """
    h = v_in.shape[0]
    a, b = _Inside.of(v, v_in, basis), _Inside.of(o, o_in, basis)
    count = a.count + b.count
    g = _centroid((a, b), count)
    angle_a, angle_b = a.angles(g), b.angles(g)
    arc = np.concatenate((a.arc_starts(angle_a), a.row.size + b.arc_starts(angle_b)))
    row = np.concatenate((a.row, b.row))
    angle = np.concatenate((angle_a, angle_b))
    length = np.diff(np.append(arc, row.size))
    # arcs by (pair, first angle): angles lie in [-pi, pi], so 8 * row + angle orders
    # the rows apart; its rounding can only swap arcs of nearly equal first angles,
    # which leaves a descent that the check below sorts out
    order = np.argsort(8.0 * row[arc] + angle[arc], kind="stable")
    # laid out in that order the rows stay contiguous, so a plain running sum places them
    shift = np.empty_like(order)
    shift[order] = np.cumsum(length[order]) - length[order]
    shift -= arc
    at = np.arange(row.size) + np.repeat(shift, length)
    ordered = np.empty(row.size, dtype=np.complex128)
    ordered[at] = np.concatenate((a.z, b.z))
    sorted_angle = np.empty(row.size)
    sorted_angle[at] = angle
    sorted_row = np.repeat(np.arange(h), count)
    _sort_unsorted_rows(ordered, sorted_angle, sorted_row)
    start = _starts(count)
    return (
        _shoelace(ordered - g[sorted_row], sorted_row, start, count),
        _padded(ordered, sorted_row, start, count),
        count,
    )


def _sort_unsorted_rows(z: np.ndarray, angle: Array, row: np.ndarray) -> None:
    """Sort by angle, in place, the rows of the row-major ragged z whose angles
    (flat, same layout) are not ascending."""
    down = np.flatnonzero((angle[1:] < angle[:-1]) & (row[1:] == row[:-1]))
    if down.size == 0:
        return
    redo = np.flatnonzero(np.isin(row, row[down]))
    order = redo[np.lexsort((angle[redo], row[redo]))]
    z[redo] = z[order]


def _starts(count: np.ndarray) -> np.ndarray:
    """First flat index of each row of a row-major ragged array with these counts."""
    return np.concatenate(([0], np.cumsum(count)[:-1])).astype(np.int64)


def _centroid(parts: tuple[_Inside, ...], count: np.ndarray) -> np.ndarray:
    """Mean of the samples of every part per row, (H,) complex (0 where none)."""
    h, safe = count.size, np.maximum(count, 1)
    x = sum(np.bincount(p.row, p.z.real, h) for p in parts) / safe
    y = sum(np.bincount(p.row, p.z.imag, h) for p in parts) / safe
    return x + 1j * y


def _shoelace(d: np.ndarray, row: np.ndarray, start: np.ndarray, count: np.ndarray) -> Array:
    """``1/2 sum x_k y_(k+1) - x_(k+1) y_k`` per row over the vertices d (complex,
    row-major ragged, the last closing on the first), (H,) in m^2."""
    successor = np.arange(d.size) + 1
    full = count > 0
    successor[(start + count - 1)[full]] = start[full]
    x, y, x1, y1 = d.real, d.imag, d.real[successor], d.imag[successor]
    return 0.5 * np.bincount(row, x * y1 - x1 * y, count.size)


def _padded(z: np.ndarray, row: np.ndarray, start: np.ndarray, count: np.ndarray) -> Array:
    """Row-major ragged points z (complex) as (H, K, 2) floats padded with NaN,
    K the largest count (at least 1)."""
    width = max(int(count.max(initial=0)), 1)
    out = np.full(count.size * width, np.nan + 1j * np.nan)
    out[row * width + np.arange(z.size) - start[row]] = z
    return out.view(np.float64).reshape(count.size, width, 2)


@dataclass(frozen=True)
class _Inside:
    """One ellipse's inside samples of H pairs, flat in row-major order (M,).

    z: the samples as x + iy (m); row: their pair; index: their sample
    index; count: (H,) each row's number of samples.
    """

    z: np.ndarray
    row: np.ndarray
    index: np.ndarray
    count: np.ndarray

    @staticmethod
    def of(e: Ellipse, inside: np.ndarray, basis: Array) -> _Inside:
        """The samples of ``e`` (H,) where ``inside`` (H, N)."""
        row, index = np.divmod(np.flatnonzero(inside), inside.shape[1])
        c, s = np.cos(e.theta), np.sin(e.theta)
        cos_phi, sin_phi = basis[0, index], basis[1, index]
        z = np.empty(row.size, dtype=np.complex128)
        z.real = (e.rx * c)[row] * cos_phi - (e.ry * s)[row] * sin_phi + e.cx[row]
        z.imag = (e.rx * s)[row] * cos_phi + (e.ry * c)[row] * sin_phi + e.cy[row]
        return _Inside(z, row, index, np.bincount(row, minlength=inside.shape[0]))

    def angles(self, g: np.ndarray) -> Array:
        """atan2 angle (rad) of each sample around its pair's centroid g (H,) complex."""
        d = self.z - g[self.row]
        return np.arctan2(d.imag, d.real)

    def arc_starts(self, angle: Array) -> np.ndarray:
        """Flat indices where an arc starts: a row's first sample, a sample whose
        predecessor is not the previous sample index, or whose angle is smaller."""
        cut = np.ones(self.row.size, dtype=bool)
        cut[1:] = (self.row[1:] != self.row[:-1]) | (self.index[1:] != self.index[:-1] + 1)
        cut[1:] |= angle[1:] < angle[:-1]
        return np.flatnonzero(cut)


def radial_gap(ego: Ellipse, opp: Ellipse, samples: int) -> tuple[Array, Array, Array]:
    """The published gap D (m) of flat batches (G,), with N_v, N_o (G, 2) on the
    ego and opponent boundaries, for pairs the overlap test calls separated."""
    return _published_gap(ego, opp, _sample_basis(samples))


def _published_gap(ego: Ellipse, opp: Ellipse, basis: Array) -> tuple[Array, Array, Array]:
    """D = |N_v - N_o|, N_v = P_v(opponent sample nearest its projection onto the
    ego ellipse), N_o the same the other way round. Shapes (G,), (G, 2), (G, 2)."""
    g = ego.shape[0]
    ends = _nearest_projection(
        Ellipse.concatenate((opp, ego)), Ellipse.concatenate((ego, opp)), basis
    )
    n_v, n_o = ends[:g], ends[g:]
    return np.hypot(*(n_v - n_o).T), n_v, n_o


def _nearest_projection(src: Ellipse, dst: Ellipse, basis: Array) -> Array:
    """``P_dst(m_k*)``, ``k* = argmin_k |P_dst(m_k) - m_k|^2`` over src's samples m_k, (G, 2).

    With u the sample in dst's unit frame and s = |u|, the radial projection is
    ``P = c + R diag(rx, ry) u / s``, so ``|P - m|^2 = (1 - 1/s)^2 (rx^2 u1^2 + ry^2 u2^2)``.
    A sample at dst's centre (s = 0, projection undefined) is skipped; the
    lowest index wins ties, as in a loop keeping the first strict minimum.
    """
    m = _unit_map(src, dst)
    k = _argmin_cost(np.ascontiguousarray(m.transpose(1, 0, 2)), dst.rx**2, dst.ry**2, basis)
    u1, u2 = (np.sum(m[:, i] * basis[:, k].T, axis=1) for i in (0, 1))
    s = np.sqrt(u1 * u1 + u2 * u2)
    lx, ly = dst.rx * u1 / s, dst.ry * u2 / s
    c, sn = np.cos(dst.theta), np.sin(dst.theta)
    return np.stack((dst.cx + c * lx - sn * ly, dst.cy + sn * lx + c * ly), axis=-1)


def _argmin_cost(m: Array, rx2: Array, ry2: Array, basis: Array) -> np.ndarray:
    """Per pair, the sample index of the least ``(1 - 1/s)^2 (rx^2 u1^2 + ry^2 u2^2)``,
    ``u = m @ basis``, s = |u|, skipping u = 0 (NaN there).

    m: (2, G, 3) the unit-frame maps, first and second rows; rx2, ry2: (G,) in
    m^2; basis: (3, N). Returns (G,). Works in blocks of preallocated arrays.
    """
    g, n = m.shape[1], basis.shape[1]
    k = np.empty(g, dtype=np.int64)
    blocks = _blocks(g, n)
    u1, u2, t, q = np.empty((4, blocks[0].stop if blocks else 0, n))
    with np.errstate(divide="ignore", invalid="ignore"):
        for rows in blocks:
            size = rows.stop - rows.start
            a, b, c, d = u1[:size], u2[:size], t[:size], q[:size]
            np.matmul(m[0, rows], basis, out=a)
            np.matmul(m[1, rows], basis, out=b)
            np.multiply(a, a, out=a)
            np.multiply(b, b, out=b)
            np.multiply(a, rx2[rows, None], out=d)
            np.multiply(b, ry2[rows, None], out=c)
            d += c
            np.add(a, b, out=c)
            np.sqrt(c, out=c)
            np.divide(1.0, c, out=c)
            np.subtract(1.0, c, out=c)
            c *= c
            c *= d
            best = np.argmin(c, axis=1)
            centre = np.flatnonzero(np.isnan(c[np.arange(size), best]))  # argmin stops at NaN
            if centre.size:
                row = c[centre]
                best[centre] = np.argmin(np.where(np.isnan(row), np.inf, row), axis=1)
            k[rows] = best
    return k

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


def _world_map(e: Ellipse) -> Array:
    """The affine map taking e's sample directions to its boundary points (m), (B, 2, 3)."""
    c, s = np.cos(e.theta), np.sin(e.theta)
    return np.stack((e.rx * c, -e.ry * s, e.cx, e.rx * s, e.ry * c, e.cy), -1).reshape(-1, 2, 3)


def _apply(m: Array, basis: Array) -> Array:
    """Affine maps m (B, 2, 3) applied to the sample basis (3, N): (B, 2, N)."""
    return (m.reshape(-1, 3) @ basis).reshape(m.shape[0], 2, basis.shape[1])


def _sample_levels(src: Ellipse, dst: Ellipse, basis: Array) -> Array:
    """Implicit level ``|u|^2`` of ``src``'s boundary samples in ``dst`` (<= 1 inside), (B, N)."""
    u = _apply(_unit_map(src, dst), basis)
    return u[:, 0] ** 2 + u[:, 1] ** 2


def _inside_polygon(
    v: Ellipse, o: Ellipse, v_in: np.ndarray, o_in: np.ndarray, basis: Array
) -> tuple[Array, Array, np.ndarray]:
    """The paper's polygon: the inside samples sorted CCW by angle around their
    centroid (ascending atan2, from -pi), and its shoelace area.

    v_in, o_in: (H, N) which samples of v (of o) lie inside the other ellipse;
    basis: (3, N) rows cos phi, sin phi, 1. Returns the area (H,) in m^2, the
    vertices (H, K, 2) in m with K the largest count (the first ``count``
    valid, the rest NaN) and the count (H,).

    Without a sort of all samples: every inside sample lies on the boundary of
    the convex overlap, so each ellipse's inside samples, in sample order, are
    already in cyclic angular order around the centroid (at most two runs of
    indices). Each is rotated to start at its smallest angle and the two sorted
    sequences are merged by binary search (ties put v's sample first).
    """
    h = v_in.shape[0]
    a, b = _Inside.of(v, v_in, basis), _Inside.of(o, o_in, basis)
    count = a.count + b.count
    total = count.sum()
    g = _centroid((a, b), count)
    keys_a, position_a = a.angular_order(g)
    keys_b, position_b = b.angular_order(g)
    sorted_b = np.empty_like(keys_b)
    sorted_b[b.start[b.row] + position_b] = keys_b
    at_a = a.start[a.row] + position_a + np.searchsorted(sorted_b, keys_a)
    # b's samples, in their sorted order, fill the places a's leave free
    ordered = np.empty(total, dtype=np.complex128)
    ordered[at_a] = a.z
    free = np.ones(total, dtype=bool)
    free[at_a] = False
    b_sorted = np.empty_like(b.z)
    b_sorted[b.start[b.row] + position_b] = b.z
    ordered[free] = b_sorted
    row = np.repeat(np.arange(h), count)
    start = _starts(count)
    return (
        _shoelace(ordered - g[row], row, start, count),
        _padded(ordered, row, start, count),
        count,
    )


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

    z: the samples as x + iy (m); row: their pair; start, count: (H,) each
    row's first flat index and its number of samples.
    """

    z: np.ndarray
    row: np.ndarray
    start: np.ndarray
    count: np.ndarray

    @staticmethod
    def of(e: Ellipse, inside: np.ndarray, basis: Array) -> _Inside:
        """The samples of ``e`` (H,) where ``inside`` (H, N)."""
        pts = _apply(_world_map(e), basis)
        flat = np.flatnonzero(inside)
        row = flat // inside.shape[1]
        z = np.empty(flat.size, dtype=np.complex128)
        z.real = pts[:, 0].reshape(-1)[flat]
        z.imag = pts[:, 1].reshape(-1)[flat]
        count = np.bincount(row, minlength=inside.shape[0])
        return _Inside(z, row, _starts(count), count)

    def angular_order(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Keys (row + i angle around the centroid g (H,) complex; numpy orders complex
        numbers lexicographically) and each sample's place in its row's ascending order.

        The samples of a row are in cyclic ascending order, so the row's sorted
        order starts after its one cyclic descent. A row with more than one
        descent, or with equal angles only (a centroid on the boundary:
        collinear or repeated points), is sorted instead.
        """
        d = self.z - g[self.row]
        angle = np.arctan2(d.imag, d.real)
        keys = np.empty(angle.size, dtype=np.complex128)
        keys.real, keys.imag = self.row, angle
        index = np.arange(angle.size)
        local = index - self.start[self.row]
        size = self.count[self.row]
        successor = np.where(local == size - 1, self.start[self.row], index + 1)
        descent = angle[successor] < angle
        lowest = np.zeros(self.count.size, dtype=np.int64)
        lowest[self.row[descent]] = local[successor[descent]]
        position = local - lowest[self.row]
        position[position < 0] += size[position < 0]
        descents = np.bincount(self.row[descent], minlength=self.count.size)
        irregular = np.flatnonzero(((descents != 1) & (self.count > 1))[self.row])
        if irregular.size:
            order = irregular[np.lexsort((angle[irregular], self.row[irregular]))]
            position[order] = (
                index[: order.size] - _starts(np.bincount(self.row[order]))[self.row[order]]
            )
        return keys, position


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


# pairs per block of the gap's (block, N) work arrays, small enough to stay in cache
_BLOCK = 256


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
    u1, u2, t, q = np.empty((4, min(g, _BLOCK), n))
    with np.errstate(divide="ignore", invalid="ignore"):
        for start in range(0, g, _BLOCK):
            rows = slice(start, min(start + _BLOCK, g))
            size = rows.stop - start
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

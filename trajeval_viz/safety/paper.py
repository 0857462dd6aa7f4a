"""The published sampled algorithm for the overlap area A and the gap D.

Each ellipse is sampled at N boundary points at angles 2*pi*n/N.

* Overlap, ``literal=True`` (as published): some opponent sample lies inside
  the ego ellipse. ``literal=False`` (our documented correction) also counts an
  ego sample inside the opponent, or either centre inside the other ellipse, so
  that an ego zone lying inside the opponent's is detected.
* Area A: the samples of each ellipse lying inside the other, sorted
  counter-clockwise by angle around their centroid (by an arc merge, see
  :func:`_inside_polygon`), closed by the shoelace formula.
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
from functools import lru_cache

import numpy as np

from .bounds import gap_lower_bound
from .zone import Array, Ellipse, IntResult


@dataclass(frozen=True)
class SampledResult(IntResult):
    """Flat results for B pairs (:class:`~.zone.IntResult`, and Int as ``value``).
    polygon: (H, K <= 2N, 2) CCW vertices of the H overlapping pairs
    ``polygon_rows`` (sorted), first ``polygon_size`` valid; n_v, n_o: (B, 2)
    gap end points (NaN if overlapping)."""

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
        frames = _Frames.of(v, o)
        # a sample on the other's boundary (identical zones: all of them) is inside;
        # rounding puts its level a few eps from 1 either way
        inside = _sample_levels(frames.m, basis) <= 1.0 + 1e-12  # (2H, N)
        opp_in_ego, ego_in_opp = inside[: near.size], inside[near.size :]
        hit = opp_in_ego.any(axis=1)
        if not literal:
            centre_in = frames.m[0, :, 2] ** 2 + frames.m[1, :, 2] ** 2 <= 1.0  # (2H,)
            hit |= ego_in_opp.any(axis=1) | centre_in[: near.size] | centre_in[near.size :]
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


def sampled_values(
    ego: Ellipse,
    opp: Ellipse,
    samples: int,
    literal: bool,
    separated: np.ndarray | None = None,
) -> Array:
    """Int (area in m^2 where the samples find an overlap, else -D in m) of flat
    batches (B,): the ``value`` of :func:`~.interaction.interaction` with
    :func:`sampled_interaction`, without the polygons and gap end points.

    separated: (B,) pairs already proven disjoint (by a separating axis: no
    sample of either lies inside the other), which skip the inside tests, as
    :func:`radial_gap` does; None tests every pair that
    :func:`~.bounds.gap_lower_bound` does not separate. Each ellipse's frames
    are computed once for both the inside tests and the gap.
    """
    basis = _sample_basis(samples)
    batch = ego.shape[0]
    value = np.empty(batch)
    if batch == 0:
        return value
    frames = _Frames.of(ego, opp)
    if separated is None:
        near = np.flatnonzero(gap_lower_bound(ego, opp) <= 0)
    else:
        near = np.flatnonzero(~separated)
    overlap = np.zeros(batch, dtype=bool)
    if near.size:
        m = frames.m[:, np.concatenate((near, near + batch))]
        inside = _sample_levels(m, basis) <= 1.0 + 1e-12  # as in sampled_interaction
        opp_in_ego, ego_in_opp = inside[: near.size], inside[near.size :]
        hit = opp_in_ego.any(axis=1)
        if not literal:
            centre_in = m[0, :, 2] ** 2 + m[1, :, 2] ** 2 <= 1.0
            hit |= ego_in_opp.any(axis=1) | centre_in[: near.size] | centre_in[near.size :]
        h = np.flatnonzero(hit)
        if h.size:
            rows = near[h]
            overlap[rows] = True
            value[rows] = _inside_polygon(
                ego[rows], opp[rows], ego_in_opp[h], opp_in_ego[h], basis, vertices=False
            )[0]
    gap = np.flatnonzero(~overlap)
    if gap.size:
        f = frames if gap.size == batch else frames.take(gap)
        ends = f.project(_argmin_cost(f.m, f.rx**2, f.ry**2, basis), basis)
        value[gap] = -np.hypot(*(ends[: gap.size] - ends[gap.size :]).T)
    return value


@lru_cache(maxsize=16)
def _sample_basis(samples: int) -> Array:
    """Rows cos phi_n, sin phi_n and 1 for the N sample angles phi_n = 2*pi*n/N, (3, N):
    a sample of an ellipse in any affine frame is ``M @ basis`` with M (2, 3).
    Cached (read-only)."""
    phi = 2.0 * np.pi * np.arange(samples) / samples
    basis = np.stack((np.cos(phi), np.sin(phi), np.ones(samples)))
    basis.flags.writeable = False
    return basis


@dataclass(frozen=True)
class _Frames:
    """Each ellipse of B pairs seen in the other's unit frame, stacked in 2B rows:
    row r < B maps the opponent's samples into the ego zone's frame, row B + r
    the ego's into the opponent's.

    m: (2, 2B, 3) the affine maps, ``u = (m[0], m[1]) @ (cos phi, sin phi, 1)``
    (dimensionless; ``m[:, :, 2]`` is the other centre). cx, cy, rx, ry (m) and
    c, s (cos and sin of the heading): (2B,) the frame's ellipse.
    """

    m: Array
    cx: Array
    cy: Array
    rx: Array
    ry: Array
    c: Array
    s: Array

    @staticmethod
    def of(ego: Ellipse, opp: Ellipse) -> _Frames:
        both = lambda a, b: np.concatenate((a, b))  # noqa: E731
        (cv, sv), (co, so) = ego.trig(), opp.trig()
        c, s, rx, ry = both(cv, co), both(sv, so), both(ego.rx, opp.rx), both(ego.ry, opp.ry)
        src_c, src_s, src_rx, src_ry = (
            both(co, cv),
            both(so, sv),
            both(opp.rx, ego.rx),
            both(opp.ry, ego.ry),
        )
        dx, dy = both(opp.cx - ego.cx, ego.cx - opp.cx), both(opp.cy - ego.cy, ego.cy - opp.cy)
        ca, sa = c * src_c + s * src_s, c * src_s - s * src_c  # cos, sin of the relative heading
        m = np.empty((2, c.size, 3))
        m[0] = np.stack((src_rx * ca / rx, -src_ry * sa / rx, (c * dx + s * dy) / rx), -1)
        m[1] = np.stack((src_rx * sa / ry, src_ry * ca / ry, (c * dy - s * dx) / ry), -1)
        return _Frames(m, both(ego.cx, opp.cx), both(ego.cy, opp.cy), rx, ry, c, s)

    def take(self, rows: np.ndarray) -> _Frames:
        """The frames of the pairs ``rows`` (of the B pairs): rows and B + rows."""
        both = np.concatenate((rows, rows + self.m.shape[1] // 2))
        return _Frames(
            self.m[:, both],
            self.cx[both],
            self.cy[both],
            self.rx[both],
            self.ry[both],
            self.c[both],
            self.s[both],
        )

    def project(self, k: np.ndarray, basis: Array) -> Array:
        """The radial projection onto each row's frame ellipse of its sample k (2B,):
        ``c + R diag(rx, ry) u/|u|``, (2B, 2) in m."""
        cos_k, sin_k = basis[0, k], basis[1, k]
        u1, u2 = (
            self.m[i, :, 0] * cos_k + self.m[i, :, 1] * sin_k + self.m[i, :, 2] for i in (0, 1)
        )
        norm = np.hypot(u1, u2)
        lx, ly = self.rx * u1 / norm, self.ry * u2 / norm
        return np.stack(
            (self.cx + self.c * lx - self.s * ly, self.cy + self.s * lx + self.c * ly), -1
        )


# samples per block of the (rows, N) work arrays: small enough to stay in cache, and
# to keep each matrix product single-threaded (threads only cost on a busy machine)
_BLOCK = 1 << 14


def _blocks(rows: int, samples: int) -> list[slice]:
    """Consecutive row slices of at most ``_BLOCK`` samples each (at least one row)."""
    step = max(1, _BLOCK // samples)
    return [slice(start, min(start + step, rows)) for start in range(0, rows, step)]


def _sample_levels(m: Array, basis: Array) -> Array:
    """Implicit level ``|u|^2`` (<= 1 inside) of the samples mapped by m (2, R, 3)
    (see :class:`_Frames`), (R, N)."""
    if m.shape[1] == 1:  # a lone row would take BLAS's matrix-vector path (other rounding)
        return _sample_levels(np.concatenate((m, m), axis=1), basis)[:1]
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
    v: Ellipse, o: Ellipse, v_in: np.ndarray, o_in: np.ndarray, basis: Array, vertices: bool = True
) -> tuple[Array, Array | None, np.ndarray]:
    """The paper's polygon: the inside samples sorted CCW by angle around their
    centroid (ascending atan2, from -pi), and its shoelace area.

    v_in, o_in: (H, N) which samples of v (of o) lie inside the other ellipse;
    basis: (3, N) rows cos phi, sin phi, 1. Returns the area (H,) in m^2, the
    vertices (H, K, 2) in m with K the largest count (the first ``count``
    valid, the rest NaN; None unless ``vertices``) and the count (H,).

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
        _padded(ordered, sorted_row, start, count) if vertices else None,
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
        c, s = e.trig()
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
    """D = |N_v - N_o| of G pairs, (G,), and N_v, N_o (G, 2).

    N_v = P_v(m_o*), m_o* the opponent sample nearest its radial projection onto
    the ego ellipse; N_o = P_o(m_v*) the other way round. With u a sample in the
    other ellipse's unit frame and s = |u|, ``|P - m|^2 = (1 - 1/s)^2 (rx^2 u1^2 +
    ry^2 u2^2)``: O(N) per pair. A sample at the other centre (s = 0, no
    projection) is skipped; the lowest index wins ties (a loop keeping the
    first strict minimum).
    """
    frames = _Frames.of(ego, opp)
    ends = frames.project(_argmin_cost(frames.m, frames.rx**2, frames.ry**2, basis), basis)
    n_v, n_o = ends[: ego.shape[0]], ends[ego.shape[0] :]
    return np.hypot(*(n_v - n_o).T), n_v, n_o


def _argmin_cost(m: Array, rx2: Array, ry2: Array, basis: Array) -> np.ndarray:
    """Per pair, the sample index of the least ``(1 - 1/s)^2 (rx^2 u1^2 + ry^2 u2^2)``,
    ``u = m @ basis``, s = |u|, skipping u = 0 (NaN there).

    m: (2, R, 3) the unit-frame maps (see :class:`_Frames`); rx2, ry2: (R,) in
    m^2; basis: (3, N). Returns (R,). Works in blocks of preallocated arrays.
    """
    if m.shape[1] == 1:  # a lone row would take BLAS's matrix-vector path (other rounding)
        return _argmin_cost(np.concatenate((m, m), axis=1), rx2.repeat(2), ry2.repeat(2), basis)[:1]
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

"""Exact overlap test, overlap area and boundary-to-boundary gap of two ellipses.

Crossings. Ellipse 1 is parametrised as ``p(t) = c1 + cos t * A1 + sin t * B1``
and substituted into ellipse 2's implicit equation (taken in the frame where
ellipse 2 is the unit circle). This gives a trigonometric polynomial of degree
two, ``f(t) = k0 + a1 cos t + b1 sin t + a2 cos 2t + b2 sin 2t`` (negative
inside ellipse 2), whose real roots are the boundary crossings. The
half-angle substitution ``t = t0 + 2 atan(x)`` turns it into a real quartic,
solved in batch as the eigenvalues of its companion matrix; ``t0`` is chosen
opposite the sampled maximum of ``|f|`` so that the quartic's leading
coefficient never vanishes (this also covers homothetic pairs, two circles
say, where the complex form degenerates to degree one). Roots whose parameter
has an imaginary part below ``ROOT_IMAG_TOL`` count as real, and are polished
by Newton steps on ``f``.

Area (Hughes & Chraibi 2012; Eberly, "The Area of Intersecting Ellipses"): the
crossings sorted along ellipse 1 are the vertices of a convex polygon; the
overlap is that polygon plus, for every boundary arc between consecutive
crossings that lies inside the other ellipse, the elliptic segment between the
arc and its chord, ``rx*ry/2 * (dt - sin dt)``. Without crossings the ellipses
are disjoint or nested (then the area is the smaller ellipse's).

Gap (separating-axis form): for a unit direction ``u``,
``F(u) = u.(c2 - c1) - h1(u) - h2(-u)`` with support radii
``h(u) = sqrt(u^T M u)`` is the gap between the projections of the two
ellipses on ``u``. ``F(u) <= D <= |p2 - p1|`` for every ``u`` and every pair of
boundary points, and equality holds at the facing common normal, which is
unique, so the maximiser of ``F`` is certified by the support points it
produces. It is started from the best of the boundary normals of both ellipses
(dense where the curvature is low, i.e. where ``F`` peaks sharply) and
polished by safeguarded Newton steps.

Near tangency. A touching pair is a double root of ``f``; in floating point it
splits into a real pair or into a complex pair with an imaginary part of about
``sqrt(eps)``. Both are reported as overlapping with area ~0. The tolerance
``ROOT_IMAG_TOL`` means pairs whose gap is below ~1e-9 m (relative to the
ellipse sizes) are reported as touching; overlaps or gaps of 1e-7 m and more
are classified reliably (tested from 1e-4 m). Arcs between two nearly equal
crossings contribute a segment of order ``dt^3``, so their classification does
not matter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bounds import ProjectionGap, maximise_projection_gap, projection_gap
from .zone import Array, Ellipse, IntResult

ROOT_IMAG_TOL = 1e-6
GAP_CERT_TOL = 1e-12
_NEWTON_STEPS = 3
_GAP_NEWTON_STEPS = 30
_GAP_CANDIDATES = 32  # boundary normals per ellipse used as starting directions


@dataclass(frozen=True)
class ExactResult(IntResult):
    """Flat results for B pairs (:class:`~.zone.IntResult`, and Int as ``value``).

    crossings: (B, 4, 2) boundary crossing points sorted CCW along ellipse 1,
    NaN-padded; n_v, n_o: (B, 2) closest boundary points (NaN if overlapping).
    """

    crossings: Array
    n_v: Array
    n_o: Array


def exact_interaction(e1: Ellipse, e2: Ellipse) -> ExactResult:
    """Exact overlap flag, area (m^2) and gap (m) of flat batches of shape (B,).

    A cheap exact bound runs first: F at the start directions of the gap
    search; any positive value is a separating axis, so those pairs skip the
    crossing computation.
    """
    g = ProjectionGap.of(e1, e2)
    start_phi, start_f = _gap_starts(g, e1, e2, _GAP_CANDIDATES)
    separated = start_f > 0
    overlap = np.zeros(separated.shape, dtype=bool)
    area = np.zeros(separated.shape)
    crossing_pts = np.full((separated.size, 4, 2), np.nan)

    near = np.flatnonzero(~separated)
    if near.size:
        a, b = e1[near], e2[near]
        t, identical = _crossings(a, b)
        count = np.sum(np.isfinite(t), axis=1)
        nested = (count == 0) & (
            b.contains(np.stack((a.cx, a.cy), -1)) | a.contains(np.stack((b.cx, b.cy), -1))
        )
        overlap[near] = (count > 0) | nested | identical
        area[near] = np.where(nested | identical, np.minimum(a.area, b.area), 0.0)
        cross = np.flatnonzero((count > 0) & ~identical)
        if cross.size:
            area[near[cross]], crossing_pts[near[cross]] = _area_from_crossings(
                a[cross], b[cross], t[cross]
            )

    distance = np.zeros(separated.shape)
    n_v = np.full((separated.size, 2), np.nan)
    n_o = np.full((separated.size, 2), np.nan)
    apart = np.flatnonzero(~overlap)
    if apart.size:
        distance[apart], n_v[apart], n_o[apart] = _certified_gap(
            g.take(apart), e1[apart], e2[apart], start_phi[apart], start_f[apart]
        )
    return ExactResult(overlap, area, distance, crossing_pts, n_v, n_o)


# --- crossings --------------------------------------------------------------


def _trig_coefficients(e1: Ellipse, e2: Ellipse) -> Array:
    """Coefficients (k0, a1, b1, a2, b2) of f(t), shape (B, 5)."""
    c1, s1 = np.cos(e1.theta), np.sin(e1.theta)
    axis_a = np.stack((e1.rx * c1, e1.rx * s1), axis=-1)
    axis_b = np.stack((-e1.ry * s1, e1.ry * c1), axis=-1)
    centre = np.stack((e1.cx, e1.cy), axis=-1)
    d = e2.unit_coords(centre)
    ea = e2.unit_coords(centre + axis_a) - d  # the linear part of the map
    eb = e2.unit_coords(centre + axis_b) - d
    aa = np.sum(ea * ea, axis=-1)
    bb = np.sum(eb * eb, axis=-1)
    ab = np.sum(ea * eb, axis=-1)
    k0 = np.sum(d * d, axis=-1) - 1.0 + 0.5 * (aa + bb)
    return np.stack(
        (k0, 2 * np.sum(ea * d, -1), 2 * np.sum(eb * d, -1), 0.5 * (aa - bb), ab), axis=-1
    )


def _trig_eval(coef: Array, t: Array, derivative: bool = False) -> Array:
    """f(t) (or f'(t)) for coefficients (B, 5) and parameters (B, K)."""
    k0, a1, b1, a2, b2 = (coef[:, i : i + 1] for i in range(5))
    if derivative:
        return -a1 * np.sin(t) + b1 * np.cos(t) - 2 * a2 * np.sin(2 * t) + 2 * b2 * np.cos(2 * t)
    return k0 + a1 * np.cos(t) + b1 * np.sin(t) + a2 * np.cos(2 * t) + b2 * np.sin(2 * t)


def _crossings(e1: Ellipse, e2: Ellipse) -> tuple[Array, np.ndarray]:
    """Crossing parameters on ellipse 1, (B, 4) sorted in [0, 2pi), NaN-padded;
    and the flag of identical ellipses (f identically zero)."""
    coef = _trig_coefficients(e1, e2)
    scale = np.max(np.abs(coef), axis=1)
    size = np.abs(coef[:, 0] - coef[:, 3]) + np.abs(coef[:, 3]) + 1.0  # ~ (aa + bb)/2 + 1
    identical = scale <= 1e-12 * size
    coef_n = coef / np.where(identical, 1.0, scale)[:, None]

    probe = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)[None, :]
    peak = probe[
        0, np.argmax(np.abs(_trig_eval(coef_n, np.broadcast_to(probe, (len(coef), 8)))), 1)
    ]
    t0 = peak + np.pi  # x = 0 <-> t0, x = +-inf <-> the peak of |f|
    k0, a1, b1, a2, b2 = coef_n.T
    c1, s1, c2, s2 = np.cos(t0), np.sin(t0), np.cos(2 * t0), np.sin(2 * t0)
    a1, b1 = a1 * c1 + b1 * s1, -a1 * s1 + b1 * c1
    a2, b2 = a2 * c2 + b2 * s2, -a2 * s2 + b2 * c2
    quartic = np.stack(
        (k0 - a1 + a2, 2 * b1 - 4 * b2, 2 * k0 - 6 * a2, 2 * b1 + 4 * b2, k0 + a1 + a2), axis=-1
    )
    lead = np.where(identical, 1.0, quartic[:, 0])
    companion = np.zeros((len(coef), 4, 4))
    companion[:, 0, :] = -quartic[:, 1:] / lead[:, None]
    companion[:, 1, 0] = companion[:, 2, 1] = companion[:, 3, 2] = 1.0
    x = np.linalg.eigvals(companion)
    with np.errstate(divide="ignore", invalid="ignore"):  # x = +-i (homothetic pairs): not real
        tau = 2.0 * np.arctan(x)
    real = (np.abs(tau.imag) < ROOT_IMAG_TOL) & ~identical[:, None]
    t = np.where(real, t0[:, None] + tau.real, np.nan)

    for _ in range(_NEWTON_STEPS):
        f = _trig_eval(coef_n, t)
        df = _trig_eval(coef_n, t, derivative=True)
        step = np.clip(f / np.where(df == 0, np.inf, df), -1e-3, 1e-3)
        better = np.abs(_trig_eval(coef_n, t - step)) < np.abs(f)
        t = np.where(better, t - step, t)
    return np.sort(np.mod(t, 2 * np.pi), axis=1), identical


# --- area -------------------------------------------------------------------


def _segment(rx: Array, ry: Array, dt: Array) -> Array:
    """Area between an elliptic arc of parametric extent dt and its chord."""
    small = dt < 0.05
    d2 = dt * dt
    series = dt * d2 / 6 * (1 - d2 / 20 * (1 - d2 / 42))
    return 0.5 * rx * ry * np.where(small, series, dt - np.sin(dt))


def _arcs(param: Array) -> tuple[Array, Array]:
    """Start and extent of the arcs between consecutive sorted parameters (cyclic)."""
    count = np.sum(np.isfinite(param), axis=1)
    first = param[:, :1]
    nxt = np.concatenate((param[:, 1:], np.full_like(first, np.nan)), axis=1)
    last = np.arange(param.shape[1])[None, :] == (count - 1)[:, None]
    nxt = np.where(last, first + 2 * np.pi, nxt)
    return param, nxt - param


def _inside_arc_segments(own: Ellipse, other: Ellipse, param: Array) -> Array:
    """Sum of the segments of ``own``'s arcs lying inside ``other``; param (B, 4)."""
    start, extent = _arcs(param)
    mid = own.point_at(start + 0.5 * extent, expand=True)
    inside = other.level(mid, expand=True) < 1.0
    seg = _segment(own.rx[:, None], own.ry[:, None], extent)
    return np.sum(np.where(inside & np.isfinite(extent), seg, 0.0), axis=1)


def _area_from_crossings(e1: Ellipse, e2: Ellipse, t: Array) -> tuple[Array, Array]:
    """Overlap area for pairs with crossings; also returns the crossing points."""
    pts = e1.point_at(t, expand=True)  # (B, 4, 2), CCW along ellipse 1 and the overlap
    u = e2.unit_coords(pts, expand=True)
    s = np.sort(np.mod(np.arctan2(u[..., 1], u[..., 0]), 2 * np.pi), axis=1)
    s = np.where(np.isfinite(t), s, np.nan)  # NaNs sort last in both

    ref = pts[:, :1, :]
    rel = np.where(np.isfinite(pts), pts - ref, 0.0)
    nxt = np.roll(rel, -1, axis=1)
    count = np.sum(np.isfinite(t), axis=1)
    last = np.arange(4)[None, :] == (count - 1)[:, None]
    nxt = np.where(last[..., None], 0.0, nxt)  # closing edge back to the reference vertex
    polygon = 0.5 * np.sum(rel[..., 0] * nxt[..., 1] - nxt[..., 0] * rel[..., 1], axis=1)

    area = polygon + _inside_arc_segments(e1, e2, t) + _inside_arc_segments(e2, e1, s)
    return area, pts


# --- gap --------------------------------------------------------------------


def _normal_angles(e: Ellipse, count: int) -> Array:
    """Angles of the outward normals at ``count`` uniform parameters, (B, count)."""
    t = 2 * np.pi * np.arange(count) / count
    return (
        np.arctan2(np.sin(t)[None, :] * e.rx[:, None], np.cos(t)[None, :] * e.ry[:, None])
        + (e.theta[:, None])
    )


def exact_gap(e1: Ellipse, e2: Ellipse) -> tuple[Array, Array, Array]:
    """Boundary-to-boundary distance (m) of disjoint ellipses, flat (B,), with the
    closest points on each (B, 2)."""
    g = ProjectionGap.of(e1, e2)
    return _certified_gap(g, e1, e2, *_gap_starts(g, e1, e2, _GAP_CANDIDATES))


def _gap_starts(g: ProjectionGap, e1: Ellipse, e2: Ellipse, starts: int) -> tuple[Array, Array]:
    """The best of ``2*starts`` boundary normals as start direction, and F there."""
    candidates = np.concatenate((_normal_angles(e1, starts), _normal_angles(e2, starts) + np.pi), 1)
    values = projection_gap(g, candidates, order=0)[0]
    best = np.argmax(values, axis=1)[:, None]
    return (
        np.take_along_axis(candidates, best, 1)[:, 0],
        np.take_along_axis(values, best, 1)[:, 0],
    )


def _certified_gap(
    g: ProjectionGap, e1: Ellipse, e2: Ellipse, phi: Array, f: Array
) -> tuple[Array, Array, Array]:
    """Polish the start directions; certify by ``F(u) = |p2 - p1|`` at the result.

    The lower bound F(u) and the upper bound ``|p2 - p1|`` must agree to
    ``GAP_CERT_TOL``; pairs left uncertified (a very sharp peak of F between
    start directions) are restarted from 32x more directions.
    """
    phi, f = maximise_projection_gap(g, phi, f, np.pi / _GAP_CANDIDATES, _GAP_NEWTON_STEPS)
    p1, p2 = _support_points(e1, e2, phi)
    bad = np.flatnonzero(np.hypot(*(p2 - p1).T) - f > GAP_CERT_TOL * (1.0 + np.abs(f)))
    if bad.size:
        gb, starts = g.take(bad), 32 * _GAP_CANDIDATES
        phi_b, f_b = _gap_starts(gb, e1[bad], e2[bad], starts)
        phi_b, f[bad] = maximise_projection_gap(gb, phi_b, f_b, np.pi / starts, _GAP_NEWTON_STEPS)
        p1[bad], p2[bad] = _support_points(e1[bad], e2[bad], phi_b)
    return f, p1, p2


def _support_points(e1: Ellipse, e2: Ellipse, phi: Array) -> tuple[Array, Array]:
    """The facing support points: of e1 in direction u, of e2 in direction -u."""
    u = np.stack((np.cos(phi), np.sin(phi)), axis=-1)
    return _support_point(e1, u), _support_point(e2, -u)


def _support_point(e: Ellipse, u: Array) -> Array:
    """The boundary point of ``e`` with outward normal ``u`` (B, 2)."""
    c, s = np.cos(e.theta), np.sin(e.theta)
    ua = u[:, 0] * c + u[:, 1] * s
    ub = -u[:, 0] * s + u[:, 1] * c
    la, lb = e.rx**2 * ua, e.ry**2 * ub
    h = np.sqrt(la * ua + lb * ub)
    la, lb = la / h, lb / h
    return np.stack((e.cx + c * la - s * lb, e.cy + s * la + c * lb), axis=-1)

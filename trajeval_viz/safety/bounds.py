"""Cheap exact bounds on Int from separating axes.

On a unit direction ``u`` the projections of two convex sets are disjoint by
``F(u) = u.(c2 - c1) - h1(u) - h2(u)`` (``h`` the support radius); that gap
never exceeds the distance between the sets, and its maximum over ``u`` is
that distance (the exact method maximises it, :mod:`.exact`). The cheap
bounds use three directions, the centre line and each ellipse's minor axis;
:func:`refined_upper_bound` adds a few Newton steps on F.

* A positive gap proves the zones disjoint (so does a positive gap between the
  circumscribed circles, a weaker but cheaper bound). Every method's D is the distance
  between two boundary points (or the true distance), so ``Int = -D <= -gap``.
* Otherwise the overlap lies in the strip where the projections overlap, so
  its area is at most that of either ellipse inside the strip (closed form).
  The paper's area is that of a convex polygon inscribed in the overlap, so
  the bound holds for every method.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .zone import Array, Ellipse


def circle_gap(e1: Ellipse, e2: Ellipse) -> Array:
    """The gap (m) between the ellipses' circumscribed circles, ``<= distance(e1, e2)``:
    where positive, ``Int <= -circle_gap``. The cheapest bound (no trigonometry)."""
    return (
        np.hypot(e2.cx - e1.cx, e2.cy - e1.cy) - np.maximum(e1.rx, e1.ry) - np.maximum(e2.rx, e2.ry)
    )


def gap_lower_bound(e1: Ellipse, e2: Ellipse) -> Array:
    """The largest projection gap (m) of e1 and e2 on the three axes; shape of the
    broadcast batch. ``<= distance(e1, e2)``; positive only if they are disjoint."""
    t, h1, h2 = _axes(e1, e2)
    return np.max(np.abs(t) - h1 - h2, axis=0)


def interaction_upper_bound(e1: Ellipse, e2: Ellipse) -> Array:
    """An upper bound on Int (m or m^2) for every method: ``-gap`` where an axis
    separates the zones (< 0), else the smallest strip area bound (>= 0)."""
    t, h1, h2 = _axes(e1, e2)
    gap = np.max(np.abs(t) - h1 - h2, axis=0)
    bound = np.array(-gap, dtype=np.float64)
    near = np.flatnonzero(gap <= 0)  # only these need the strip bound
    if near.size:
        t, h1, h2 = (v.reshape(3, -1)[:, near] for v in (t, h1, h2))
        e1, e2 = (e.broadcast_to(gap.shape).ravel()[near] for e in (e1, e2))
        bound.reshape(-1)[near] = np.min(_strip_area(e1, e2, t, h1, h2), axis=0)
    return bound


def centre_line_gap(e1: Ellipse, e2: Ellipse) -> Array:
    """The gap (m) between the ellipses' boundaries along their centre line,
    ``|c2 - c1| - rho1(u) - rho2(u)`` with rho the radius in direction u. Not a
    bound (it can exceed the distance, and the published D is neither above nor
    below it), but cheap and close to the published D: an *estimate* that
    orders which pairs to evaluate first."""
    (c1, s1), (c2, s2) = e1.trig(), e2.trig()
    dx, dy = e2.cx - e1.cx, e2.cy - e1.cy
    norm = np.hypot(dx, dy)
    apart = norm > 0
    safe = np.where(apart, norm, 1.0)
    ux, uy = np.where(apart, dx / safe, 1.0), dy / safe  # +x if the centres coincide
    a1, b1 = ux * c1 + uy * s1, uy * c1 - ux * s1
    a2, b2 = ux * c2 + uy * s2, uy * c2 - ux * s2
    rho1 = e1.rx * e1.ry / np.hypot(e1.ry * a1, e1.rx * b1)
    rho2 = e2.rx * e2.ry / np.hypot(e2.ry * a2, e2.rx * b2)
    return norm - rho1 - rho2


def refined_upper_bound(e1: Ellipse, e2: Ellipse, steps: int = 3) -> Array:
    """A tighter upper bound on Int for flat batches (B,): from the best of the centre
    line and the four minor-axis directions, ``steps`` safeguarded Newton steps
    maximise F; ``-F`` where positive, else the strip area bound on that axis."""
    g = ProjectionGap.of(e1, e2)
    half = np.pi / 2
    start = np.stack(
        (
            np.arctan2(e2.cy - e1.cy, e2.cx - e1.cx),
            e1.theta + half,
            e1.theta - half,
            e2.theta + half,
            e2.theta - half,
        ),
        axis=1,
    )
    values = projection_gap(g, start, order=0)[0]
    k = np.argmax(values, axis=1)[:, None]
    phi = np.take_along_axis(start, k, 1)[:, 0]
    phi, f = maximise_projection_gap(g, phi, np.take_along_axis(values, k, 1)[:, 0], 0.3, steps)
    ux, uy = np.cos(phi)[:, None], np.sin(phi)[:, None]
    t = (ux * g.dcx + uy * g.dcy)[:, 0]
    h1 = support(g.c1, g.s1, g.rx1, g.ry1, ux, uy, order=0)[0][:, 0]
    h2 = support(g.c2, g.s2, g.rx2, g.ry2, ux, uy, order=0)[0][:, 0]
    return np.where(f > 0, -f, _strip_area(e1, e2, t, h1, h2))


def _strip_area(e1: Ellipse, e2: Ellipse, t: Array, h1: Array, h2: Array) -> Array:
    """The overlap lies in the strip where the projections on an axis overlap, so
    ``A <= min(area of e1 in the strip, area of e2 in it)`` (m^2).

    t: projection of c2 - c1 on the axis; h1, h2: support radii. In e1's unit
    frame the strip is a strip of the unit disc; its area between x = a and
    x = b is ``G(b) - G(a)``, ``G(x) = x sqrt(1 - x^2) + arcsin x``, times rx ry.
    """
    lo, hi = np.maximum(-h1, t - h2), np.minimum(h1, t + h2)

    def inside(e: Ellipse, centre: Array, h: Array) -> Array:
        a = np.clip((lo - centre) / h, -1.0, 1.0)
        b = np.clip((hi - centre) / h, -1.0, 1.0)
        g = b * np.sqrt(1 - b * b) + np.arcsin(b) - a * np.sqrt(1 - a * a) - np.arcsin(a)
        return e.rx * e.ry * np.maximum(g, 0.0)

    return np.minimum(inside(e1, 0.0, h1), inside(e2, t, h2))


def _axes(e1: Ellipse, e2: Ellipse) -> tuple[Array, Array, Array]:
    """On the centre line and the minor axes of e1 and e2: the projection t of
    c2 - c1 and the support radii h1, h2, each (3, ...), in m."""
    (c1, s1), (c2, s2) = e1.trig(), e2.trig()
    dx, dy = e2.cx - e1.cx, e2.cy - e1.cy
    # centre line u (+x if the centres coincide: any direction is then as good)
    norm = np.hypot(dx, dy)
    apart = norm > 0
    safe = np.where(apart, norm, 1.0)
    ux, uy = np.where(apart, dx / safe, 1.0), dy / safe
    centre1 = np.hypot(e1.rx * (ux * c1 + uy * s1), e1.ry * (uy * c1 - ux * s1))
    centre2 = np.hypot(e2.rx * (ux * c2 + uy * s2), e2.ry * (uy * c2 - ux * s2))
    # minor axis of e1, (-s1, c1): e1's support is ry1, e2 sees it at the relative angle
    sin_rel, cos_rel = s2 * c1 - c2 * s1, c1 * c2 + s1 * s2
    t = np.stack((norm, c1 * dy - s1 * dx, c2 * dy - s2 * dx))
    h1 = np.stack(
        (centre1, np.broadcast_to(e1.ry, norm.shape), np.hypot(e1.rx * sin_rel, e1.ry * cos_rel))
    )
    h2 = np.stack(
        (centre2, np.hypot(e2.rx * sin_rel, e2.ry * cos_rel), np.broadcast_to(e2.ry, norm.shape))
    )
    return t, h1, h2


# --- the projection gap F(u) and its maximisation -------------------------

_ANGLE_TOL = 1e-9


@dataclass(frozen=True)
class ProjectionGap:
    """Per-pair constants of F, as (B, 1) columns that broadcast against (B, K)."""

    dcx: Array
    dcy: Array
    c1: Array
    s1: Array
    c2: Array
    s2: Array
    rx1: Array
    ry1: Array
    rx2: Array
    ry2: Array

    @staticmethod
    def of(e1: Ellipse, e2: Ellipse) -> ProjectionGap:
        col = lambda v: np.asarray(v, dtype=np.float64)[:, None]  # noqa: E731
        (c1, s1), (c2, s2) = e1.trig(), e2.trig()
        return ProjectionGap(
            col(e2.cx - e1.cx),
            col(e2.cy - e1.cy),
            col(c1),
            col(s1),
            col(c2),
            col(s2),
            col(e1.rx**2),
            col(e1.ry**2),
            col(e2.rx**2),
            col(e2.ry**2),
        )

    def take(self, index: np.ndarray) -> ProjectionGap:
        return ProjectionGap(*(getattr(self, f)[index] for f in self.__dataclass_fields__))


def support(c: Array, s: Array, rx2: Array, ry2: Array, ux: Array, uy: Array, order: int):
    """Support radius h = sqrt(u^T M u) of a centred ellipse and (order 2) its first
    two derivatives in the direction angle. u' = perp(u) gives ua' = -ub, ub' = ua."""
    ua = ux * c + uy * s
    ub = uy * c - ux * s
    q = rx2 * ua * ua + ry2 * ub * ub
    h = np.sqrt(q)
    if order == 0:
        return h, None, None
    k = rx2 - ry2
    dq = -2 * k * ua * ub
    ddq = 2 * k * (ub * ub - ua * ua)
    dh = dq / (2 * h)
    return h, dh, ddq / (2 * h) - dh * dh / h


def projection_gap(g: ProjectionGap, phi: Array, order: int = 2):
    """F(phi) = u.(c2 - c1) - h1(u) - h2(-u) and (order 2) its first two derivatives."""
    ux, uy = np.cos(phi), np.sin(phi)
    along = ux * g.dcx + uy * g.dcy
    h1, dh1, ddh1 = support(g.c1, g.s1, g.rx1, g.ry1, ux, uy, order)
    h2, dh2, ddh2 = support(g.c2, g.s2, g.rx2, g.ry2, ux, uy, order)  # h2(-u) = h2(u)
    if order == 0:
        return along - h1 - h2, None, None
    across = ux * g.dcy - uy * g.dcx
    return along - h1 - h2, across - dh1 - dh2, -along - ddh1 - ddh2


def maximise_projection_gap(
    g: ProjectionGap, phi: Array, f: Array, cap0: float, steps: int
) -> tuple[Array, Array]:
    """Maximise F over the direction angle from ``phi`` by Newton steps that are
    accepted only if F grows (else the step bound, first ``cap0``, halves)."""
    phi, f = phi.copy(), f.copy()
    _, df, ddf = (v[:, 0] for v in projection_gap(g, phi[:, None]))
    cap = np.full_like(phi, cap0)
    active = np.arange(phi.size)
    for _ in range(steps):
        ga = g.take(active)
        pa, fa, da, dda, ca = phi[active], f[active], df[active], ddf[active], cap[active]
        step = np.where(dda < 0, -da / np.where(dda < 0, dda, -1.0), np.sign(da) * ca)
        step = np.clip(step, -ca, ca)
        fn, dn, ddn = (v[:, 0] for v in projection_gap(ga, (pa + step)[:, None]))
        ok = fn >= fa
        phi[active] = np.where(ok, pa + step, pa)
        f[active] = np.where(ok, fn, fa)
        df[active] = np.where(ok, dn, da)
        ddf[active] = np.where(ok, ddn, dda)
        cap[active] = np.where(ok, ca, 0.5 * ca)
        # F is quadratic at its maximum: an angle within 1e-9 rad gives F to ~1e-16 m
        done = (np.abs(step) < _ANGLE_TOL) | (ca < _ANGLE_TOL)
        active = active[~done]
        if active.size == 0:
            break
    return phi, f

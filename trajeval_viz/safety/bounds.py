"""Cheap exact bounds on Int from separating axes.

On a unit direction ``u`` the projections of two convex sets are disjoint by
``|u.(c2 - c1)| - h1(u) - h2(u)`` (``h`` the support radius); that gap never
exceeds the distance between the sets. Three directions are used: the centre
line and each ellipse's minor axis.

* A positive gap proves the zones disjoint. Every method's D is the distance
  between two boundary points (or the true distance), so ``Int = -D <= -gap``.
* Otherwise the overlap lies in a strip as wide as the projections' overlap
  and no longer, across, than the narrower zone: ``A <= overlap x width``.
  The paper's area is that of a convex polygon inscribed in the overlap, so
  the bound holds for every method.
"""

from __future__ import annotations

import numpy as np

from .zone import Array, Ellipse


def gap_lower_bound(e1: Ellipse, e2: Ellipse) -> Array:
    """The largest projection gap (m) of e1 and e2 on the three axes; shape of the
    broadcast batch. ``<= distance(e1, e2)``; positive only if they are disjoint."""
    return np.max(_axes(e1, e2)[0], axis=0)


def interaction_upper_bound(e1: Ellipse, e2: Ellipse) -> Array:
    """An upper bound on Int (m or m^2) for every method: ``-gap`` where an axis
    separates the zones (< 0), else an area bound (>= 0)."""
    gaps, widths = _axes(e1, e2)
    gap = np.max(gaps, axis=0)
    area = np.minimum(
        np.min(-gaps * widths, axis=0), np.pi * np.minimum(e1.rx * e1.ry, e2.rx * e2.ry)
    )
    return np.where(gap > 0, -gap, area)


def _axes(e1: Ellipse, e2: Ellipse) -> tuple[Array, Array]:
    """Projection gaps (3, ...) on the centre line and the minor axes of e1 and e2,
    and the width (3, ...) of the narrower ellipse across each axis, in m."""
    c1, s1 = np.cos(e1.theta), np.sin(e1.theta)
    c2, s2 = np.cos(e2.theta), np.sin(e2.theta)
    dx, dy = e2.cx - e1.cx, e2.cy - e1.cy
    # centre line u (+x if the centres coincide: any direction is then as good);
    # (a, b) are u's components along and across each ellipse's heading
    norm = np.hypot(dx, dy)
    apart = norm > 0
    safe = np.where(apart, norm, 1.0)
    ux, uy = np.where(apart, dx / safe, 1.0), dy / safe
    a1, b1 = ux * c1 + uy * s1, uy * c1 - ux * s1
    a2, b2 = ux * c2 + uy * s2, uy * c2 - ux * s2
    centre = norm - np.hypot(e1.rx * a1, e1.ry * b1) - np.hypot(e2.rx * a2, e2.ry * b2)
    across_centre = np.minimum(np.hypot(e1.rx * b1, e1.ry * a1), np.hypot(e2.rx * b2, e2.ry * a2))
    # minor axis of e1, (-s1, c1): e1's support is ry1, e2 sees it at the relative angle
    sin_rel, cos_rel = s2 * c1 - c2 * s1, c1 * c2 + s1 * s2
    minor1 = np.abs(c1 * dy - s1 * dx) - e1.ry - np.hypot(e2.rx * sin_rel, e2.ry * cos_rel)
    minor2 = np.abs(c2 * dy - s2 * dx) - e2.ry - np.hypot(e1.rx * sin_rel, e1.ry * cos_rel)
    # across a minor axis lies the major axis of the same ellipse
    across1 = np.minimum(e1.rx, np.hypot(e2.rx * cos_rel, e2.ry * sin_rel))
    across2 = np.minimum(e2.rx, np.hypot(e1.rx * cos_rel, e1.ry * sin_rel))
    gaps = np.stack((centre, minor1, minor2))
    return gaps, 2.0 * np.stack((across_centre, across1, across2))

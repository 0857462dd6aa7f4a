"""Reference paths with continuous curvature (C2 cubic splines in arc length)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from .safety.zone import Array


class ReferencePath:
    """A path through (K, 2) points, as a C2 cubic spline of its arc length.

    C2 positions give a continuous curvature, so lateral jerk stays bounded
    along the path (a polyline or an arc joined to straights would not).
    """

    def __init__(self, points: ArrayLike):
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError(f"a path needs at least 2 points of (x, y), got shape {pts.shape}")
        if not np.isfinite(pts).all():
            raise ValueError("path points must be finite")
        keep = np.r_[True, np.hypot(*np.diff(pts, axis=0).T) > 1e-9]  # drop repeated points
        pts = pts[keep]
        if len(pts) < 2:
            raise ValueError("a path needs at least 2 distinct points")
        chord = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]
        first = CubicSpline(chord, pts, bc_type="natural")
        # re-parametrise by the spline's own arc length (chord length is only close)
        fine = np.linspace(0.0, chord[-1], 20 * len(pts))
        d = first(fine, 1)
        speed = np.hypot(d[:, 0], d[:, 1])
        arc = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(fine))]
        self._spline = CubicSpline(np.interp(chord, fine, arc), pts, bc_type="natural")
        self.points = pts
        self.length = float(self._spline.x[-1])
        # the pieces' coefficients as one table (4, 2, K-1): power (highest first),
        # coordinate, piece, for _evaluate(): one gather per call, no scipy set-up
        self._breaks = np.ascontiguousarray(self._spline.x)
        self._table = np.ascontiguousarray(np.moveaxis(self._spline.c, 1, 2))

    def pose(self, s: ArrayLike) -> tuple[Array, Array, Array]:
        """x, y (m) and heading (rad, in (-pi, pi]) at arc lengths ``s`` (m, clipped
        to [0, length]); every output has the shape of s."""
        p, d = self._evaluate(self._clip(s))
        return p[0], p[1], np.arctan2(d[1], d[0])

    def _evaluate(self, s: Array) -> tuple[Array, Array]:
        """The spline and its first derivative at ``s`` (within [0, length]), each
        ``(2, *s.shape)`` (x, y first): the piece by a binary search of the breaks,
        then the power sums in the order scipy's PPoly evaluates them, so the values
        are those of ``self._spline(s)`` and ``self._spline(s, 1)`` to the last bit."""
        piece = np.clip(
            np.searchsorted(self._breaks, s, side="right") - 1, 0, self._breaks.size - 2
        )
        c0, c1, c2, c3 = np.take(self._table, piece, axis=2)  # each (2, *s.shape)
        h = s - self._breaks[piece]
        h2 = h * h
        p = c3 + c2 * h + c1 * h2 + c0 * (h2 * h)
        d = c2 + c1 * h * 2.0 + c0 * h2 * 3.0
        return p, d

    def curvature(self, s: ArrayLike) -> Array:
        """Signed curvature (1/m, positive turning left) at arc lengths ``s`` (m)."""
        s = self._clip(s)
        d, dd = self._spline(s, 1), self._spline(s, 2)
        return (d[..., 0] * dd[..., 1] - d[..., 1] * dd[..., 0]) / np.hypot(
            d[..., 0], d[..., 1]
        ) ** 3

    def _clip(self, s: ArrayLike) -> Array:
        return np.clip(np.asarray(s, dtype=np.float64), 0.0, self.length)

    def project(self, points: ArrayLike) -> Array:
        """Arc length of the closest path sample to each point (m), shape (N,)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        s = np.linspace(0.0, self.length, max(200, int(self.length * 10)))
        x, y, _ = self.pose(s)
        d = (pts[:, None, 0] - x[None]) ** 2 + (pts[:, None, 1] - y[None]) ** 2
        return s[np.argmin(d, axis=1)]


def clothoid_turn(
    start: tuple[float, float],
    heading: float,
    segments: list[tuple[float, float, float]],
    step: float = 0.05,
) -> Array:
    """Integrate a piecewise-linear curvature profile into points (K, 2).

    segments: (length m, curvature at start 1/m, curvature at end 1/m); a
    linear ramp of curvature is a clothoid. Points every ``step`` m.
    """
    kappa = [
        np.linspace(k0, k1, max(2, int(round(length / step))) + 1)[:-1]
        for length, k0, k1 in segments
    ]
    k = np.concatenate(kappa + [np.array([segments[-1][2]])])
    theta = heading + np.r_[0.0, np.cumsum(0.5 * (k[1:] + k[:-1]) * step)]
    x = start[0] + np.r_[0.0, np.cumsum(0.5 * (np.cos(theta[1:]) + np.cos(theta[:-1])) * step)]
    y = start[1] + np.r_[0.0, np.cumsum(0.5 * (np.sin(theta[1:]) + np.sin(theta[:-1])) * step)]
    return np.stack((x, y), axis=-1)

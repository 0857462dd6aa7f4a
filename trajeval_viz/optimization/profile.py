"""The decision variable: the ego's speed along its path as a cubic B-spline in time.

``v(t) = sum_k c_k B_k(t)`` with uniform knots ``knot_dt`` apart. A B-spline
lies in the convex hull of its control points, so control points in
``[0, v_max]`` give ``0 <= v(t) <= v_max`` everywhere: the speed box is exact
and a full stop is simply control points at 0. A cubic spline is C2, so the
acceleration is continuous and the jerk bounded (piecewise-constant
acceleration, by contrast, has infinite jerk at every step). The first two
control points are pinned so that the profile starts at the current speed and
acceleration.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import BSpline

from ..safety.zone import Array

_FIT_COLUMNS = 16  # profiles fitted per least-squares call (see SpeedProfile.fit)


@dataclass(frozen=True)
class SpeedProfile:
    """Basis matrices on the planning grid ``t`` (T,) for K control points."""

    t: Array
    knot_dt: float
    basis: Array  # (T, K): v = basis @ c
    d_basis: Array  # (T, K): a = d_basis @ c
    v0: float
    a0: float

    @staticmethod
    def build(horizon: float, dt: float, knot_dt: float, v0: float, a0: float) -> SpeedProfile:
        t = np.arange(0.0, horizon + 1e-9, dt)
        n_seg = int(np.ceil(horizon / knot_dt))
        knots = knot_dt * np.arange(-3, n_seg + 4)  # uniform, extended past both ends
        k = len(knots) - 4
        eye = np.eye(k)
        basis = np.stack([BSpline(knots, eye[i], 3)(t) for i in range(k)], axis=1)
        d_basis = np.stack([BSpline(knots, eye[i], 3).derivative()(t) for i in range(k)], axis=1)
        return SpeedProfile(t, knot_dt, basis, d_basis, float(v0), float(a0))

    @property
    def size(self) -> int:
        """Number of free control points (the decision dimension)."""
        return self.basis.shape[1] - 2

    @cached_property
    def _pinning(self) -> tuple[Array, Array]:
        """The affine map free -> all control points, c = P free + q: the first two
        are set so that v(0) = v0 and a(0) = a0 (computed once: the profile is frozen)."""
        b0, d0 = self.basis[0], self.d_basis[0]
        m = np.array([[b0[0], b0[1]], [d0[0], d0[1]]])
        inv = np.linalg.inv(m)
        k = self.basis.shape[1]
        p = np.zeros((k, k - 2))
        p[2:] = np.eye(k - 2)
        p[:2] = -inv @ np.stack((b0[2:], d0[2:]))
        q = np.zeros(k)
        q[:2] = inv @ np.array([self.v0, self.a0])
        return p, q

    def control_points(self, free: Array) -> Array:
        """All control points (..., K) from the free ones (..., K-2)."""
        p, q = self._pinning
        return np.asarray(free, dtype=np.float64) @ p.T + q

    def speed(self, free: Array) -> tuple[Array, Array]:
        """v (..., T) in m/s and a (..., T) in m/s^2."""
        c = self.control_points(free)
        return c @ self.basis.T, c @ self.d_basis.T

    def fit(self, v: Array) -> Array:
        """Free control points whose spline best matches speeds v (..., T) (least squares)."""
        p, q = self._pinning
        design = self.basis @ p
        target = np.asarray(v, dtype=np.float64) - self.basis @ q
        if target.ndim != 2 or len(target) <= _FIT_COLUMNS:
            return np.linalg.lstsq(design, target.T, rcond=None)[0].T
        # at most _FIT_COLUMNS right-hand sides per call: with more, OpenBLAS runs
        # lstsq on threads that, on a busy machine, took 55-160 ms for the 34 seed
        # profiles (0.4 ms in chunks). BLAS computes the columns in blocks of 4 and a
        # column's rounding depends only on whether it lies in a full block or in
        # the remainder, so chunks of a multiple of 4, the remainder in the last,
        # give every column bit for bit as one call does (tested)
        chunks = [target[i : i + _FIT_COLUMNS] for i in range(0, len(target), _FIT_COLUMNS)]
        return np.concatenate([np.linalg.lstsq(design, c.T, rcond=None)[0].T for c in chunks])


def progress(t: Array, v: Array) -> Array:
    """Arc length s(t) = integral of v (trapezoid), (..., T), starting at 0."""
    ds = 0.5 * (v[..., 1:] + v[..., :-1]) * np.diff(t)
    return np.concatenate((np.zeros(v.shape[:-1] + (1,)), np.cumsum(ds, axis=-1)), axis=-1)

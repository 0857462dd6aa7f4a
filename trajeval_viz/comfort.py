"""Comfort: longitudinal and lateral jerk and the comfort constraints.

The jerk vector of a planar motion with speed v(t) and velocity heading
(course) psi(t), written in the Frenet frame (tangent T, normal N):
``j = (v'' - v psi'^2) T + (2 v' psi' + v psi'') N``. The paper's
``j_long`` and ``j_lat`` are these components, with the derivatives taken by
second-order finite differences on the sample times (central differences,
``(x[i+1] - 2 x[i] + x[i-1]) / dt^2`` on a uniform grid).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .safety.zone import Array

STOP_SPEED = 0.1  # m/s; below it the course is undefined and held


def _check_time(t: Array, name: str = "t") -> None:
    if t.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {t.shape}")
    if t.size < 3:
        raise ValueError(f"{name} needs at least 3 samples for second differences, got {t.size}")
    if not np.isfinite(t).all():
        raise ValueError(f"{name} is not finite at index {int(np.argmin(np.isfinite(t)))}")
    steps = np.diff(t)
    if (steps <= 0).any():
        index = int(np.argmax(steps <= 0)) + 1
        raise ValueError(f"{name} must be strictly increasing; index {index} is {t[index]}")


def first_derivative(x: Array, t: Array) -> Array:
    """Central (second-order) first difference along the last axis."""
    return np.gradient(x, t, axis=-1, edge_order=2)


def second_derivative(x: Array, t: Array) -> Array:
    """Three-point second difference along the last axis; the end values repeat
    their neighbours (the stencil needs both sides)."""
    h = np.diff(t)
    h0, h1 = h[:-1], h[1:]
    dx = np.diff(x, axis=-1)
    inner = 2.0 * (dx[..., 1:] / h1 - dx[..., :-1] / h0) / (h0 + h1)
    return np.concatenate((inner[..., :1], inner, inner[..., -1:]), axis=-1)


def hold_course(speed: Array, course: Array, stop_speed: float = STOP_SPEED) -> Array:
    """Unwrapped course with the value held where the vehicle stands (speed < stop_speed).

    Leading stopped samples take the first moving course; a vehicle that never
    moves keeps course 0 (its heading is then irrelevant: speed is 0).
    """
    moving = speed >= stop_speed
    n = course.shape[-1]
    index = np.where(moving, np.arange(n), -1)
    index = np.maximum.accumulate(index, axis=-1)
    first = np.where(moving.any(axis=-1), np.argmax(moving, axis=-1), 0)
    index = np.where(index < 0, first[..., None], index)
    held = np.take_along_axis(course, index, axis=-1)
    held = np.where(moving.any(axis=-1)[..., None], held, 0.0)
    return np.unwrap(held, axis=-1)


def jerks(
    t: ArrayLike, speed: ArrayLike, course: ArrayLike, stop_speed: float = STOP_SPEED
) -> tuple[Array, Array]:
    """Longitudinal and lateral jerk (m/s^3), each of the shape of ``speed``.

    t: (T,) s, strictly increasing. speed: (..., T) m/s. course: (..., T) rad,
    the velocity heading (wrapped or not; it is unwrapped here, and held
    where speed < stop_speed).
    """
    t = np.asarray(t, dtype=np.float64)
    _check_time(t)
    speed = np.asarray(speed, dtype=np.float64)
    course = np.asarray(course, dtype=np.float64)
    for name, value in (("speed", speed), ("course", course)):
        if value.shape[-1:] != t.shape:
            raise ValueError(f"jerks: {name} has {value.shape[-1:]} samples, t has {t.size}")
        if not np.isfinite(value).all():
            index = tuple(int(i) for i in np.argwhere(~np.isfinite(value))[0])
            raise ValueError(f"jerks: {name} is not finite at index {index}")
    psi = hold_course(speed, np.broadcast_to(course, speed.shape), stop_speed)
    dv, ddv = first_derivative(speed, t), second_derivative(speed, t)
    dpsi, ddpsi = first_derivative(psi, t), second_derivative(psi, t)
    j_long = ddv - speed * dpsi**2
    j_lat = 2.0 * dv * dpsi + speed * ddpsi
    return j_long, j_lat


def comfort_constraints(
    j_long: ArrayLike, j_lat: ArrayLike, tau_long: float = 0.9, tau_lat: float = 0.9
) -> tuple[Array, Array]:
    """C_longi = max_t |j_long| - tau_long and C_lat = max_t |j_lat| - tau_lat (m/s^3),
    reduced over the last axis. Comfortable where <= 0."""
    if tau_long < 0 or tau_lat < 0:
        raise ValueError(f"tau_long and tau_lat must be >= 0, got {tau_long}, {tau_lat}")
    j_long, j_lat = np.asarray(j_long, np.float64), np.asarray(j_lat, np.float64)
    return np.abs(j_long).max(axis=-1) - tau_long, np.abs(j_lat).max(axis=-1) - tau_lat


def _unwrap(p: Array) -> Array:
    """``np.unwrap(p, axis=-1)`` to the last bit, computing the corrections only where
    a step jumps by pi or more (unwrap's are exactly 0 elsewhere) and only on the
    rows that have one. (A row without jumps keeps a -0.0 that unwrap makes +0.0.)"""
    d = np.diff(p, axis=-1)
    jump = np.abs(d) >= np.pi
    if not jump.any():
        return p
    flat, jumps = p.reshape(-1, p.shape[-1]), jump.reshape(-1, d.shape[-1])
    rows = np.flatnonzero(jumps.any(axis=1))
    r, c = np.nonzero(jumps[rows])
    dd = d.reshape(jumps.shape)[rows][r, c]
    period = 2 * np.pi
    low, high = -period / 2, period / 2
    ddmod = np.mod(dd - low, period) + low  # as np.unwrap computes them
    np.copyto(ddmod, high, where=(ddmod == low) & (dd > 0))
    correct = np.zeros((rows.size, d.shape[-1]))
    correct[r, c] = ddmod - dd
    out = flat.copy()
    out[rows, 1:] = flat[rows, 1:] + correct.cumsum(axis=-1)
    return out.reshape(p.shape)


class GridJerks:
    """:func:`jerks` on the first n steps of one fixed time grid ``t`` (T,), for
    many calls: the difference coefficients are computed once per n, the inputs
    are trusted (finite, of the grid's length) and the course is unwrapped only
    where it jumps. The results equal ``jerks(t[:n], speed, course)`` bit for bit.
    """

    def __init__(self, t: ArrayLike):
        self.t = np.asarray(t, dtype=np.float64)
        _check_time(self.t)
        h = np.diff(self.t)
        self._h0, self._h1 = h[:-1], h[1:]
        self._h01 = self._h0 + self._h1
        self._gradient: dict[int, tuple] = {}

    def _first(self, n: int) -> tuple:
        """np.gradient's coefficients for t[:n] (edge_order 2), as it computes them."""
        if n not in self._gradient:
            dx = np.diff(self.t[:n])
            if (dx == dx[0]).all():
                d = dx[0]
                coef = (None, 2.0 * d, (-1.5 / d, 2.0 / d, -0.5 / d), (0.5 / d, -2.0 / d, 1.5 / d))
            else:
                dx1, dx2 = dx[:-1], dx[1:]
                inner = (
                    -(dx2) / (dx1 * (dx1 + dx2)),
                    (dx2 - dx1) / (dx1 * dx2),
                    dx1 / (dx2 * (dx1 + dx2)),
                )
                d1, d2 = dx[0], dx[1]
                head = (
                    -(2.0 * d1 + d2) / (d1 * (d1 + d2)),
                    (d1 + d2) / (d1 * d2),
                    -d1 / (d2 * (d1 + d2)),
                )
                d1, d2 = dx[-2], dx[-1]
                tail = (
                    (d2) / (d1 * (d1 + d2)),
                    -(d2 + d1) / (d1 * d2),
                    (2.0 * d2 + d1) / (d2 * (d1 + d2)),
                )
                coef = (inner, None, head, tail)
            self._gradient[n] = coef
        return self._gradient[n]

    def first(self, f: Array) -> Array:
        """:func:`first_derivative` of f (..., n) on t[:n]."""
        inner, uniform, head, tail = self._first(f.shape[-1])
        out = np.empty_like(f)
        if inner is None:
            out[..., 1:-1] = (f[..., 2:] - f[..., :-2]) / uniform
        else:
            a, b, c = inner
            out[..., 1:-1] = a * f[..., :-2] + b * f[..., 1:-1] + c * f[..., 2:]
        a, b, c = head
        out[..., 0] = a * f[..., 0] + b * f[..., 1] + c * f[..., 2]
        a, b, c = tail
        out[..., -1] = a * f[..., -3] + b * f[..., -2] + c * f[..., -1]
        return out

    def second(self, f: Array) -> Array:
        """:func:`second_derivative` of f (..., n) on t[:n]."""
        m = f.shape[-1] - 2
        h0, h1, h01 = self._h0[:m], self._h1[:m], self._h01[:m]
        dx = np.diff(f, axis=-1)
        out = np.empty_like(f)
        out[..., 1:-1] = 2.0 * (dx[..., 1:] / h1 - dx[..., :-1] / h0) / h01
        out[..., 0] = out[..., 1]
        out[..., -1] = out[..., -2]
        return out

    def __call__(
        self, speed: Array, course: Array, stop_speed: float = STOP_SPEED
    ) -> tuple[Array, Array]:
        """j_long, j_lat (..., n) of speed and course (..., n), n <= T and >= 3."""
        moving = speed >= stop_speed
        n = course.shape[-1]
        index = np.where(moving, np.arange(n), -1)
        np.maximum.accumulate(index, axis=-1, out=index)
        anywhere = moving.any(axis=-1)
        first = np.where(anywhere, np.argmax(moving, axis=-1), 0)
        index = np.where(index < 0, first[..., None], index)
        held = np.take_along_axis(course, index, axis=-1)
        psi = _unwrap(np.where(anywhere[..., None], held, 0.0))
        both = np.stack((speed, psi))  # one pass of each stencil for both
        (dv, dpsi), (ddv, ddpsi) = self.first(both), self.second(both)
        return ddv - speed * dpsi**2, 2.0 * dv * dpsi + speed * ddpsi

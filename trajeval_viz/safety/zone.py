"""Adaptive elliptical safety zones (paper eq. 1) and the ellipse primitives the
overlap and gap computations share.

Conventions: metres, radians, counter-clockwise angles from the +x axis. An
ellipse is centred at ``(cx, cy)`` with semi-axis ``rx`` along its heading
``theta`` and ``ry`` across it. Every field may be a float or an array; fields
broadcast to one batch shape (one ellipse per time step, per particle x time
step, ...).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Ellipse:
    """A batch of ellipses; all fields broadcast to :attr:`shape`.

    cx, cy: centre in m. rx, ry: semi-axes in m (> 0). theta: heading in rad.
    """

    cx: ArrayLike
    cy: ArrayLike
    rx: ArrayLike
    ry: ArrayLike
    theta: ArrayLike = 0.0

    def __post_init__(self) -> None:
        fields = {}
        for name in ("cx", "cy", "rx", "ry", "theta"):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            bad = ~np.isfinite(value)
            if bad.any():
                index = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ValueError(f"Ellipse.{name} is not finite at index {index}")
            fields[name] = value
        for name in ("rx", "ry"):
            bad = fields[name] <= 0
            if bad.any():
                index = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ValueError(
                    f"Ellipse.{name} must be > 0, got {fields[name][index]} at index {index}"
                )
        try:
            shape = np.broadcast_shapes(*(v.shape for v in fields.values()))
        except ValueError as err:
            shapes = ", ".join(f"{k}{v.shape}" for k, v in fields.items())
            raise ValueError(f"Ellipse fields do not broadcast: {shapes}") from err
        for name, value in fields.items():
            object.__setattr__(self, name, np.broadcast_to(value, shape))

    @property
    def shape(self) -> tuple[int, ...]:
        return np.shape(self.cx)

    @property
    def area(self) -> Array:
        """pi * rx * ry, in m^2."""
        return np.pi * self.rx * self.ry

    def __getitem__(self, index) -> Ellipse:
        d = self.__dict__
        e = self.derived(d[f][index] for f in FIELDS)
        trig = d.get("_trig")
        if trig is not None:  # indexing commutes with cos and sin
            e.__dict__["_trig"] = (trig[0][index], trig[1][index])
        return e

    def ravel(self) -> Ellipse:
        return self.derived(np.ravel(getattr(self, f)) for f in FIELDS)

    def trig(self) -> tuple[Array, Array]:
        """cos(theta), sin(theta), computed once per batch and carried along by
        indexing (the bounds, the sampled geometry and the gap all need them)."""
        trig = self.__dict__.get("_trig")
        if trig is None:
            theta = np.asarray(self.theta)
            trig = self.__dict__["_trig"] = (np.cos(theta), np.sin(theta))
        return trig

    def broadcast_to(self, shape: tuple[int, ...]) -> Ellipse:
        if shape == self.shape:
            return self
        return Ellipse(*(np.broadcast_to(getattr(self, f), shape) for f in FIELDS))

    @staticmethod
    def concatenate(ellipses: Sequence[Ellipse]) -> Ellipse:
        """One flat batch (B,) of every ellipse of the given batches (raveled)."""
        return Ellipse.derived(
            np.concatenate([np.ravel(getattr(e, f)) for e in ellipses] + [np.zeros(0)])
            for f in FIELDS
        )

    @staticmethod
    def derived(fields) -> Ellipse:
        """An Ellipse of fields taken from a validated one by the same index or
        reshaping (still finite, positive and of one shape): no checks again."""
        e = object.__new__(Ellipse)
        e.__dict__.update(zip(FIELDS, fields, strict=True))
        return e

    def boundary(self, samples: int) -> Array:
        """The paper's boundary samples at angles 2*pi*n/N; shape ``(*shape, N, 2)``."""
        phi = 2.0 * np.pi * np.arange(samples) / samples
        return self.point_at(phi[(None,) * len(self.shape)], expand=True)

    def point_at(self, t: ArrayLike, expand: bool = False) -> Array:
        """Boundary point at parametric angle ``t``; shape ``(*broadcast, 2)``.

        With ``expand`` the ellipse fields get a trailing axis so that ``t`` of
        shape ``(..., K)`` gives K points per ellipse.
        """
        cx, cy, rx, ry, th = self._fields(expand)
        t = np.asarray(t, dtype=np.float64)
        lx, ly = rx * np.cos(t), ry * np.sin(t)
        c, s = np.cos(th), np.sin(th)
        return np.stack((cx + c * lx - s * ly, cy + s * lx + c * ly), axis=-1)

    def unit_coords(self, points: ArrayLike, expand: bool = False) -> Array:
        """Map points into the frame where this ellipse is the unit circle.

        points: ``(..., 2)`` in m; returns ``(..., 2)`` dimensionless. A point is
        inside the ellipse iff the result has norm <= 1.
        """
        cx, cy, rx, ry, th = self._fields(expand)
        p = np.asarray(points, dtype=np.float64)
        dx, dy = p[..., 0] - cx, p[..., 1] - cy
        c, s = np.cos(th), np.sin(th)
        return np.stack(((c * dx + s * dy) / rx, (-s * dx + c * dy) / ry), axis=-1)

    def level(self, points: ArrayLike, expand: bool = False) -> Array:
        """Implicit function ``|unit_coords|^2``: < 1 inside, 1 on, > 1 outside."""
        u = self.unit_coords(points, expand)
        return u[..., 0] ** 2 + u[..., 1] ** 2

    def contains(self, points: ArrayLike, expand: bool = False) -> NDArray[np.bool_]:
        """Closed containment test (boundary counts as inside)."""
        return self.level(points, expand) <= 1.0

    def _fields(self, expand: bool) -> tuple[Array, ...]:
        values = tuple(np.asarray(getattr(self, f)) for f in FIELDS)
        return tuple(v[..., None] for v in values) if expand else values


FIELDS = ("cx", "cy", "rx", "ry", "theta")


@dataclass(frozen=True)
class IntResult:
    """Overlap flag, overlap area (m²) and gap (m) of a batch of zone pairs; the
    base of the exact and the sampled geometry's results."""

    overlap: np.ndarray
    area: Array
    distance: Array

    @property
    def value(self) -> Array:
        """Int (eq. 2): the overlap area (m²) where the zones overlap, else minus
        their gap (m)."""
        return np.where(self.overlap, self.area, -self.distance)


def safety_zone(
    x: ArrayLike,
    y: ArrayLike,
    heading: ArrayLike,
    speed: ArrayLike,
    length: ArrayLike,
    width: ArrayLike,
    ttc_th: float = 1.5,
    d_safe: float = 0.5,
) -> Ellipse:
    """The paper's eq. (1): ``rx = length/2 + ttc_th*speed``, ``ry = width/2 + d_safe``.

    x, y in m; heading in rad; speed in m/s (>= 0); length, width in m (> 0);
    ttc_th in s (>= 0); d_safe in m (>= 0). Returns an :class:`Ellipse` with
    ``theta = heading`` and the broadcast shape of the inputs.
    """
    speed = np.asarray(speed, dtype=np.float64)
    for name, value in (("speed", speed), ("ttc_th", ttc_th), ("d_safe", d_safe)):
        value = np.asarray(value, dtype=np.float64)
        if (value < 0).any():
            index = tuple(int(i) for i in np.argwhere(value < 0)[0])
            raise ValueError(f"safety_zone: {name} must be >= 0 (index {index})")
    for name, value in (("length", length), ("width", width)):
        value = np.asarray(value, dtype=np.float64)
        if (value <= 0).any():
            index = tuple(int(i) for i in np.argwhere(value <= 0)[0])
            raise ValueError(f"safety_zone: {name} must be > 0 (index {index})")
    rx, ry = semi_axes(length, width, speed, ttc_th, d_safe)
    return Ellipse(x, y, rx, ry, heading)


def semi_axes(
    length: ArrayLike, width: ArrayLike, speed: ArrayLike, ttc_th: float, d_safe: float
) -> tuple[Array, Array]:
    """Eq. (1)'s semi-axes (m): ``rx = length/2 + ttc_th*speed`` along the heading,
    ``ry = width/2 + d_safe`` across it; inputs as :func:`safety_zone` takes them
    (it checks them; this does not)."""
    rx = np.asarray(length, dtype=np.float64) / 2.0 + ttc_th * speed
    ry = np.asarray(width, dtype=np.float64) / 2.0 + d_safe
    return rx, ry

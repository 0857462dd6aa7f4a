"""Surrogate safety measures of two oriented boxes: 2-D TTC and DRAC (closed form).

Model: each vehicle is an oriented box (length along its heading, width across)
moving at the constant velocity ``speed * (cos heading, sin heading)``, heading
fixed. The boxes touch at time t iff the relative position ``d + w t``
(``d = c2 - c1``, ``w = v2 - v1``) lies in their Minkowski difference, an
octagon whose face normals are the four box axes; so the set of contact times is
the intersection of four slabs ``|n . (d + w t)| <= r_n`` (separating axes), one
closed interval per axis, and the contact interval is their intersection. No
time stepping. docs/metrics.md gives the definitions and edge cases.

:func:`ttc` and :func:`drac` take broadcastable arrays ``(x1, y1, heading1,
speed1, length1, width1, x2, y2, heading2, speed2, length2, width2)`` in m, rad,
m/s (one signature for both, :func:`_box_pairs`) and return an array of their
broadcast shape (NaN where an input is NaN).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

Array = np.ndarray
ArrayLike = float | np.ndarray


CHUNK = 1 << 14  # pairs per block: the temporaries of a block stay in the CPU cache


def relative_contact(
    dx: ArrayLike,
    dy: ArrayLike,
    wx: ArrayLike,
    wy: ArrayLike,
    heading1: ArrayLike,
    length1: ArrayLike,
    width1: ArrayLike,
    heading2: ArrayLike,
    length2: ArrayLike,
    width2: ArrayLike,
) -> tuple[Array, Array]:
    """The closed interval ``[t_in, t_out]`` (s, over all real times, past ones
    included) during which the two boxes overlap or touch, from the position
    (dx, dy) (m) and velocity (wx, wy) (m/s) of box 2's centre relative to box
    1's, whatever the boxes' headings; ``t_in > t_out`` when they never do (then
    they are +inf and -inf)."""
    return _chunked(
        _contact_block, (dx, dy, wx, wy, heading1, length1, width1, heading2, length2, width2)
    )


def _chunked(block, args: tuple) -> tuple[Array, Array]:
    """``block`` applied to the broadcast ``args`` in flat blocks of ``CHUNK``."""
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in args))
    shape = arrays[0].shape
    flat = [a.reshape(-1) for a in arrays]
    t_in, t_out = np.empty(flat[0].size), np.empty(flat[0].size)
    for i in range(0, flat[0].size, CHUNK):
        sl = slice(i, i + CHUNK)
        t_in[sl], t_out[sl] = block(*(a[sl] for a in flat))
    return t_in.reshape(shape), t_out.reshape(shape)


def _states_block(x1, y1, h1, v1, len1, wid1, x2, y2, h2, v2, len2, wid2) -> tuple[Array, Array]:
    """The contact interval (:func:`relative_contact`) of two boxes' states, flat
    float arrays of one size."""
    c1, s1, c2, s2 = np.cos(h1), np.sin(h1), np.cos(h2), np.sin(h2)
    wx, wy = _relative_velocity(v1, v2, (c1, s1, c2, s2))
    return _contact_block(
        x2 - x1, y2 - y1, wx, wy, h1, len1, wid1, h2, len2, wid2, (c1, s1, c2, s2)
    )


def _contact_block(
    dx, dy, wx, wy, h1, len1, wid1, h2, len2, wid2, trig: tuple | None = None
) -> tuple[Array, Array]:
    """:func:`relative_contact` of flat float arrays of one size (``trig``: the
    headings' cos and sin when known)."""
    c1, s1, c2, s2 = trig or (np.cos(h1), np.sin(h1), np.cos(h2), np.sin(h2))
    # |cos| and |sin| of the relative heading: the boxes' extents on each other's axes
    cr = np.abs(c1 * c2 + s1 * s2)
    sr = np.abs(c1 * s2 - s1 * c2)
    l1, w1, l2, w2 = 0.5 * len1, 0.5 * wid1, 0.5 * len2, 0.5 * wid2
    axes = (  # (n_x, n_y, half extent of the Minkowski difference on n)
        (c1, s1, l1 + l2 * cr + w2 * sr),
        (-s1, c1, w1 + l2 * sr + w2 * cr),
        (c2, s2, l2 + l1 * cr + w1 * sr),
        (-s2, c2, w2 + l1 * sr + w1 * cr),
    )
    t_in = np.full(dx.size, -np.inf)
    t_out = np.full(dx.size, np.inf)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for nx, ny, r in axes:
            a = nx * dx + ny * dy  # signed distance of the centres on n
            b = nx * wx + ny * wy  # its rate of change
            # |a + b t| <= r; with b == 0 the quotients are +-inf: always in the slab
            # (-inf, inf) or never ([-inf, -inf] or [inf, inf]), and 0/0 on its edge,
            # where the boxes touch for ever
            lo, hi = (-r - a) / b, (r - a) / b
            np.copyto(lo, -np.inf, where=np.isnan(lo))
            np.copyto(hi, np.inf, where=np.isnan(hi))
            np.maximum(t_in, np.minimum(lo, hi), out=t_in)
            np.minimum(t_out, np.maximum(lo, hi), out=t_out)
    never = t_in > t_out
    t_in[never], t_out[never] = np.inf, -np.inf
    nan = np.isnan(dx + dy + wx + wy + l1 + w1 + l2 + w2 + cr)
    t_in[nan], t_out[nan] = np.nan, np.nan
    return t_in, t_out


def _relative_velocity(v1: Array, v2: Array, trig: tuple[Array, ...]) -> tuple[Array, Array]:
    """Box 2's velocity relative to box 1's (m/s) from their speeds (m/s) and the
    cos and sin of their headings ``(c1, s1, c2, s2)``."""
    c1, s1, c2, s2 = trig
    return v2 * c2 - v1 * c1, v2 * s2 - v1 * s1


def _box_pairs(kernel: Callable[..., Array]) -> Callable[..., Array]:
    """The public form of a measure of two boxes' states: it takes broadcastable
    ``(x1, y1, heading1, speed1, length1, width1, x2, y2, heading2, speed2,
    length2, width2)`` (and the kernel's keywords) and returns an array of their
    broadcast shape; ``kernel(states, **options)`` gets the 12 as flat float64
    arrays of one size."""

    def measure(
        x1: ArrayLike,
        y1: ArrayLike,
        heading1: ArrayLike,
        speed1: ArrayLike,
        length1: ArrayLike,
        width1: ArrayLike,
        x2: ArrayLike,
        y2: ArrayLike,
        heading2: ArrayLike,
        speed2: ArrayLike,
        length2: ArrayLike,
        width2: ArrayLike,
        **options: Any,
    ) -> Array:
        box1 = (x1, y1, heading1, speed1, length1, width1)
        box2 = (x2, y2, heading2, speed2, length2, width2)
        arrays = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in box1 + box2))
        flat = tuple(a.reshape(-1) for a in arrays)
        return kernel(flat, **options).reshape(arrays[0].shape)

    measure.__name__ = measure.__qualname__ = kernel.__name__
    measure.__doc__, measure.__module__ = kernel.__doc__, kernel.__module__
    return measure


@_box_pairs
def ttc(states: tuple[Array, ...]) -> Array:
    """2-D time to collision (s): the first time t >= 0 the two boxes touch at
    constant velocity; 0 when they overlap now, inf when they never touch."""
    t_in, t_out = _chunked(_states_block, states)
    return np.where(t_out >= 0, np.maximum(t_in, 0.0), np.where(np.isnan(t_out), np.nan, np.inf))


@_box_pairs
def drac(states: tuple[Array, ...], *, precomputed: ArrayLike | None = None) -> Array:
    """Deceleration rate to avoid the crash (m/s^2): ``|dv|^2 / (2 d)``, with dv the
    relative velocity and ``d = |dv| * TTC`` the distance the relative motion
    covers until contact; 0 when the boxes never touch, inf when they overlap now.
    precomputed: the pairs' :func:`ttc`, when already computed."""
    if precomputed is None:
        t = ttc(*states)
    else:
        t = np.broadcast_to(np.asarray(precomputed, dtype=np.float64), states[0].shape)
    _, _, h1, v1, _, _, _, _, h2, v2, _, _ = states
    dvx, dvy = _relative_velocity(v1, v2, (np.cos(h1), np.sin(h1), np.cos(h2), np.sin(h2)))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.hypot(dvx, dvy) / (2.0 * t)  # |dv|^2 / (2 |dv| t)
    return np.where(t == 0, np.inf, np.where(np.isinf(t), 0.0, out))

"""Geometry that every view draws, whatever draws it (the viser scene, the rerun
recordings, the exported videos and replays): zone outlines, footprints,
heading chevrons, the ticks of the arcsinh Int axis, and the floored log scale
of Q's terms.

Plain numpy: no drawing library is imported here.
"""

from __future__ import annotations

import numpy as np

from .safety.zone import Array, Ellipse

OUTLINE_SAMPLES = 48
ASINH = 1.0  # Int axis: linear within +-1 (m or m^2), logarithmic beyond
INT_TICKS = (-200, -100, -50, -20, -10, -5, -2, -1, 0, 1, 2, 5, 10, 20, 50, 100, 200)
TERM_FLOOR = 1e-3  # terms of Q below it (0 when a constraint holds) are drawn at log10 = -3


def log10_floored(values) -> np.ndarray:
    """log10 of Q or its terms for a log-scaled plot, floored at TERM_FLOOR."""
    return np.log10(np.maximum(np.asarray(values, float), TERM_FLOOR))


def outlines(zones: Ellipse, samples: int = OUTLINE_SAMPLES) -> Array:
    """Closed outlines (N, samples + 1, 2) of a flat batch of ellipses."""
    pts = zones.boundary(samples)
    return np.concatenate((pts, pts[:, :1]), axis=1)


def boxes(x: Array, y: Array, heading: Array, length: float, width: float) -> Array:
    """Closed footprint rectangles (N, 5, 2) of poses x, y (m), heading (rad), each (N,)."""
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * [length / 2, width / 2]
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    return np.stack(
        (
            x[:, None] + c * corners[:, 0] - s * corners[:, 1],
            y[:, None] + s * corners[:, 0] + c * corners[:, 1],
        ),
        axis=-1,
    )


def chevrons(x: Array, y: Array, heading: Array, length: Array, width: Array) -> Array:
    """Heading chevrons (N, 3, 2) drawn on footprints: a 'V' pointing ahead, its tip
    at the front edge, its arms a third of the width out, from a sixth of the
    length ahead of the centre. Every argument (N,) (lengths and widths in m)."""
    c, s = np.cos(heading), np.sin(heading)
    tip = np.stack((x + c * length / 2, y + s * length / 2), -1)
    back = np.stack((x + c * length / 6, y + s * length / 6), -1)
    side = np.stack((-s, c), -1) * (np.asarray(width) / 3)[..., None]
    return np.stack((back + side, tip, back - side), axis=-2)


def int_ticks(lo: float, hi: float, count: int = 7) -> tuple[tuple[float, ...], tuple[str, ...]]:
    """Unit-labelled ticks of the arcsinh Int axis in [lo, hi]: 0, and on each side the
    1-2-5 values from the outermost inwards, each at least 1/count of the axis from
    the ticks kept (so labels never overlap, and the largest magnitudes are named)."""
    pos = lambda v: float(np.arcsinh(v / ASINH))  # noqa: E731
    gap = (pos(hi) - pos(lo)) / count
    kept = [0.0] if lo <= 0 <= hi else []
    for side in (1, -1):
        last = None
        for v in sorted((c for c in INT_TICKS if c * side > 0 and lo <= c <= hi), key=abs)[::-1]:
            far = abs(pos(v)) >= gap and (last is None or abs(pos(v) - pos(last)) >= gap)
            if far:
                kept.append(float(v))
                last = v
    ticks = tuple(sorted(kept))
    names = tuple("0" if v == 0 else (f"{v:g} m²" if v > 0 else f"{v:g} m") for v in ticks)
    return ticks, tuple(n.replace("-", "−") for n in names)

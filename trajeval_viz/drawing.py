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


UNIT_BOX = (
    np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]),
    np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    ),
)  # fmt: skip
"""A unit cube's vertices (8, 3) and triangles (12, 3): an agent's box, scaled."""


def heading_wxyz(heading) -> np.ndarray:
    """Quaternions (..., 4) of rotations by ``heading`` (rad) about the vertical."""
    h = np.asarray(heading, dtype=np.float64) / 2
    return np.stack((np.cos(h), np.zeros_like(h), np.zeros_like(h), np.sin(h)), axis=-1)


def linear_rgb(srgb: np.ndarray) -> np.ndarray:
    """sRGB colours (..., 3) 0-255 as the linear values viser's per-instance colours
    expect (it hands them to three.js as linear, which washes sRGB values out)."""
    c = np.asarray(srgb, float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(255 * lin).astype(np.uint8)


def segments(strips: list[np.ndarray], z: float) -> np.ndarray:
    """Polylines (K_i, 2) -> line segments (N, 2, 3) at height z (one degenerate
    segment at the origin when there is none: viser needs at least one)."""
    parts = [np.stack((s[:-1], s[1:]), axis=1) for s in strips if len(s) > 1]
    if not parts:
        return np.zeros((1, 2, 3))
    seg = np.concatenate(parts)
    return np.concatenate((seg, np.full(seg.shape[:2] + (1,), z)), axis=-1)


def fan_mesh(polys: list[np.ndarray], z: float) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of convex polygons (each (n >= 3, 2), m), each a fan of triangles
    from its first vertex, at height ``z`` (m): vertices (V, 3) float32 and faces
    (V - 2 len(polys), 3) uint32."""
    verts, faces, base = [], [], 0
    for poly in polys:
        n = len(poly)
        verts.append(np.concatenate((poly, np.full((n, 1), z)), axis=1))
        faces.append(
            np.stack((np.zeros(n - 2, int), np.arange(1, n - 1), np.arange(2, n)), 1) + base
        )
        base += n
    return np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32)


def dashes(xy: Array, on: float, off: float) -> list[Array]:
    """A polyline (K, 2) (m) cut into dashes: the pieces (each (k, 2), k >= 2)
    covering arc lengths [j (on + off), j (on + off) + on] for j = 0, 1, ...
    (``on`` and ``off`` in m, > 0), each following the line's bends."""
    xy = np.asarray(xy, float)
    if len(xy) < 2:
        return []
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    period = on + off
    starts = np.arange(0.0, s[-1], period)
    ends = np.minimum(starts + on, s[-1])
    out = []
    for a, b in zip(starts, ends, strict=True):
        if b - a <= 0:
            continue
        inside = np.flatnonzero((s > a) & (s < b))
        at = np.concatenate(([a], s[inside], [b]))
        out.append(np.stack((np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])), -1))
    return out

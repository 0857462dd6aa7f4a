"""Geometry that every view draws, whatever draws it (the viser scene, the rerun
recordings, the exported videos and replays): zone outlines, footprints,
heading chevrons, and the floored log scale of Q's terms.

Plain numpy: no drawing library is imported here.
"""

from __future__ import annotations

import numpy as np

from .safety.zone import Array, Ellipse

OUTLINE_SAMPLES = 48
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

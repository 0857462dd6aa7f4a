"""Headway to a vehicle ahead along the ego's own path.

The path is the polyline of the ego's samples, continued straight for
``EXTEND`` m past its last one. A vehicle is ahead on the path at an ego step
when its centre projects onto the path (nearest point) at an arc length beyond
the ego's and within ``(ego width + its width) / 2`` of the path; the headway is
then the gap from the ego's front to its rear along the path,
``s_other - s_ego - (ego length + its length) / 2`` (m, floored at 0), and the
time headway that gap over the ego's speed (s). Elsewhere both are inf.
"""

from __future__ import annotations

import numpy as np

EXTEND = 100.0  # m of straight path past the ego's last sample
_PRIME = 1_000_003  # cell keys: ix * _PRIME + iy
Array = np.ndarray


def path_arc(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Arc length (m) of the polyline at each of its vertices, (n,)."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])


def headway(
    path_x: np.ndarray,
    path_y: np.ndarray,
    s_ego: np.ndarray,
    ego_length: float,
    ego_width: float,
    x: np.ndarray,
    y: np.ndarray,
    length: np.ndarray,
    width: np.ndarray,
) -> np.ndarray:
    """Headway (m) of the ego at arc ``s_ego`` (m, (m,)) to vehicles at (x, y) of
    footprint length, width (m, (m,)); inf where not ahead on the path."""
    px, py = np.asarray(path_x, float), np.asarray(path_y, float)
    out = np.full(np.shape(x), np.inf)
    if px.size < 2:
        return out
    ux, uy = px[-1] - px[-2], py[-1] - py[-2]
    n = np.hypot(ux, uy)
    if n > 0:  # the straight continuation past the last sample
        px = np.append(px, px[-1] + EXTEND * ux / n)
        py = np.append(py, py[-1] + EXTEND * uy / n)
    arc = path_arc(px, py)
    reach = 0.5 * (ego_width + float(np.max(width, initial=0.0)))
    near = np.flatnonzero(near_polyline(px, py, x, y, reach))  # cheap, then exact pairs
    q, j = near_segments(px, py, np.asarray(x, float)[near], np.asarray(y, float)[near], reach)
    if q.size == 0:
        return out
    q = near[q]
    ax, ay, dx, dy = px[j], py[j], px[j + 1] - px[j], py[j + 1] - py[j]
    seg2 = np.maximum(dx * dx + dy * dy, 1e-300)
    qx, qy = np.asarray(x, float)[q], np.asarray(y, float)[q]
    u = np.clip(((qx - ax) * dx + (qy - ay) * dy) / seg2, 0.0, 1.0)
    ex, ey = qx - (ax + u * dx), qy - (ay + u * dy)
    d2 = ex * ex + ey * ey
    order = np.lexsort((d2, q))  # each point's nearest segment first
    best = order[np.r_[True, q[order][1:] != q[order][:-1]]]
    k, j = q[best], j[best]
    s = arc[j] + u[best] * np.sqrt(seg2[best])
    lateral = np.sqrt(d2[best])
    length, width = np.broadcast_to(length, np.shape(x))[k], np.broadcast_to(width, np.shape(x))[k]
    se = np.asarray(s_ego, float)[k]
    ahead = (s > se) & (lateral <= 0.5 * (ego_width + width))
    gap = np.maximum(s - se - 0.5 * (ego_length + length), 0.0)
    out[k[ahead]] = gap[ahead]
    return out


def _cells(px: Array, py: Array, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The hash keys of the cells a polyline crosses, densified to half a cell (both
    ends of every segment included), and the segment of each."""
    seg = np.hypot(np.diff(px), np.diff(py))
    reps = np.maximum(1, np.ceil(seg / (0.5 * cell))).astype(int) + 1  # vertices per segment
    owner = np.repeat(np.arange(seg.size), reps)
    first = np.repeat(np.cumsum(reps) - reps, reps)
    f = (np.arange(owner.size) - first) / np.repeat(reps - 1, reps)
    vx = px[owner] + f * (px[owner + 1] - px[owner])
    vy = py[owner] + f * (py[owner + 1] - py[owner])
    return _key(vx, vy, cell), owner


def _key(x: Array, y: Array, cell: float) -> np.ndarray:
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    return np.floor(x / cell).astype(np.int64) * _PRIME + np.floor(y / cell).astype(np.int64)


_AROUND = np.array([a * _PRIME + b for a in (-1, 0, 1) for b in (-1, 0, 1)], dtype=np.int64)


def near_segments(
    px: Array, py: Array, x: Array, y: Array, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """A superset of the (point, segment) index pairs (some twice) where the polyline's segment
    lies within ``reach`` (m) of the point (x, y), by spatial hashing: cells 2 reach
    wide, a point paired with the segments crossing the 3 x 3 cells around its own
    (:func:`_cells`)."""
    cell = max(2.0 * reach, 1e-3)
    keys, owner = _cells(px, py, cell)
    n = px.size - 1
    pair = np.unique(keys * n + owner)  # (cell, segment), sorted by cell
    cells, owners = pair // n, pair % n
    around = (_key(x, y, cell)[:, None] + _AROUND).ravel()
    lo = np.searchsorted(cells, around, "left")
    count = np.searchsorted(cells, around, "right") - lo
    point = np.repeat(np.arange(around.size) // 9, count)
    at = np.repeat(lo - (np.cumsum(count) - count), count) + np.arange(int(count.sum()))
    return point, owners[at]  # a pair may repeat: harmless to a nearest-segment search


def near_polyline(px: Array, py: Array, x: Array, y: Array, reach: float) -> np.ndarray:
    """A superset of the points (x, y) within ``reach`` (m) of the polyline: those in
    the 3 x 3 cells around one it crosses (as :func:`near_segments`), per point."""
    cell = max(2.0 * reach, 1e-3)
    keys = np.unique(_cells(px, py, cell)[0])
    return np.isin(_key(x, y, cell), np.unique((keys[:, None] + _AROUND).ravel()))

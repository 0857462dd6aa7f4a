"""Headway to a vehicle ahead along the ego's own path.

The path is the polyline of the ego's samples, continued straight for
``EXTEND`` m past its last one. A vehicle is ahead on the path at an ego step
when its centre projects onto the path (nearest point; of equally near ones,
where the path passes more than once, the one of least arc length) at an arc
length beyond the ego's and within ``(ego width + its width) / 2`` of the
path; the headway is then the gap from the ego's front to its rear along the path,
``s_other - s_ego - (ego length + its length) / 2`` (m, floored at 0), and the
time headway that gap over the ego's speed (s). Elsewhere both are inf.
"""

from __future__ import annotations

import numpy as np

from .runs import first_extreme, run_starts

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
    qx, qy = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    q, j = near_segments(px, py, qx, qy, reach)  # cheap, then exact pairs
    if q.size == 0:
        return out
    ax, ay, dx, dy = px[j], py[j], px[j + 1] - px[j], py[j + 1] - py[j]
    seg2 = np.maximum(dx * dx + dy * dy, 1e-300)
    u = np.clip(((qx[q] - ax) * dx + (qy[q] - ay) * dy) / seg2, 0.0, 1.0)
    ex, ey = qx[q] - (ax + u * dx), qy[q] - (ay + u * dy)
    d2 = ex * ex + ey * ey
    best = first_extreme(d2, run_starts(q), np.fmin)[1]  # each point's nearest segment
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


def _segment_cells(px: Array, py: Array, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The (cell key, segment) pairs of a polyline (:func:`_cells`), each once,
    sorted by cell."""
    keys, owner = _cells(px, py, cell)
    n = px.size - 1
    pair = np.unique(keys * n + owner)
    return pair // n, pair % n


def _in_reach(keys: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Whether each point's cell key is one of the 3 x 3 cells around a cell of
    ``cells`` (sorted)."""
    around = np.unique((np.unique(cells)[:, None] + _AROUND).ravel())
    at = np.minimum(np.searchsorted(around, keys), around.size - 1)
    return around[at] == keys


def near_segments(
    px: Array, py: Array, x: Array, y: Array, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """A superset of the (point, segment) index pairs, each once, points ascending
    and then segments, where the polyline's segment lies within ``reach`` (m) of
    the point (x, y), by spatial hashing: cells 2 reach wide, each segment listed
    in the 3 x 3 cells around every cell it crosses (:func:`_cells`), a point
    paired with the segments listed in its own cell."""
    cell = max(2.0 * reach, 1e-3)
    cells, owners = _segment_cells(px, py, cell)
    n = px.size - 1
    grown = np.unique(((cells[:, None] + _AROUND) * n + owners[:, None]).ravel())
    cells, owners = grown // n, grown % n
    keys = _key(x, y, cell)
    lo = np.searchsorted(cells, keys, "left")
    count = np.searchsorted(cells, keys, "right") - lo
    point = np.repeat(np.arange(keys.size), count)
    at = np.repeat(lo - (np.cumsum(count) - count), count) + np.arange(int(count.sum()))
    return point, owners[at]


def near_polyline(px: Array, py: Array, x: Array, y: Array, reach: float) -> np.ndarray:
    """A superset of the points (x, y) within ``reach`` (m) of the polyline: those in
    the 3 x 3 cells around one it crosses (as :func:`near_segments`), per point."""
    cell = max(2.0 * reach, 1e-3)
    return _in_reach(_key(x, y, cell), _segment_cells(px, py, cell)[0])

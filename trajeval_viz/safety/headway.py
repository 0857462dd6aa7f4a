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
    near = near_polyline(px, py, x, y, reach)
    k = np.flatnonzero(near)
    if k.size == 0:
        return out
    qx, qy = np.asarray(x, float)[k, None], np.asarray(y, float)[k, None]
    ax, ay, dx, dy = px[:-1], py[:-1], np.diff(px), np.diff(py)
    seg2 = np.maximum(dx * dx + dy * dy, 1e-300)
    u = np.clip(((qx - ax) * dx + (qy - ay) * dy) / seg2, 0.0, 1.0)
    ex, ey = qx - (ax + u * dx), qy - (ay + u * dy)
    d2 = ex * ex + ey * ey
    j = np.argmin(d2, axis=1)
    rows = np.arange(k.size)
    s = arc[j] + u[rows, j] * np.sqrt(seg2[j])
    lateral = np.sqrt(d2[rows, j])
    length, width = np.broadcast_to(length, np.shape(x))[k], np.broadcast_to(width, np.shape(x))[k]
    se = np.asarray(s_ego, float)[k]
    ahead = (s > se) & (lateral <= 0.5 * (ego_width + width))
    gap = np.maximum(s - se - 0.5 * (ego_length + length), 0.0)
    out[k[ahead]] = gap[ahead]
    return out


def near_polyline(px: Array, py: Array, x: Array, y: Array, reach: float) -> np.ndarray:
    """A superset of the points (x, y) within ``reach`` (m) of the polyline, by
    spatial hashing: the points in a cell next to one the polyline crosses
    (cells 2 reach wide, the polyline densified to half a cell)."""
    cell = max(2.0 * reach, 1e-3)
    seg = np.hypot(np.diff(px), np.diff(py))
    reps = np.maximum(1, np.ceil(seg / (0.5 * cell))).astype(int)
    i = np.append(np.repeat(np.arange(seg.size), reps), px.size - 1)
    first = np.repeat(np.cumsum(reps) - reps, reps)
    f = np.append((np.arange(first.size) - first) / np.repeat(reps, reps), 0.0)
    nxt = np.minimum(i + 1, px.size - 1)
    vx, vy = px[i] + f * (px[nxt] - px[i]), py[i] + f * (py[nxt] - py[i])
    cx, cy = np.floor(vx / cell).astype(np.int64), np.floor(vy / cell).astype(np.int64)
    keys = np.unique(
        np.concatenate([(cx + a) * _PRIME + (cy + b) for a in (-1, 0, 1) for b in (-1, 0, 1)])
    )
    qx = np.floor(np.asarray(x, float) / cell).astype(np.int64)
    qy = np.floor(np.asarray(y, float) / cell).astype(np.int64)
    return np.isin(qx * _PRIME + qy, keys)

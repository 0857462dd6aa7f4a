"""Headway to a vehicle ahead along an agent's own path.

The path (:func:`agent_path`) is the polyline of the agent's samples (repeated
points dropped), continued straight for ``EXTEND`` m past its last one along
its heading there (a track that stops with a jitter of its position, or never
moves, still looks ahead along its heading). A
vehicle is ahead on the path of the agent at arc length ``s`` when its centre
projects onto the path (nearest point; of equally near ones, where the path
passes more than once, the one of least arc length) at an arc length beyond
``s`` and within ``(agent width + its width) / 2`` of the path; the headway is
then the gap from the agent's front to its rear along the path,
``s_other - s - (agent length + its length) / 2`` (m, floored at 0), and the
time headway that gap over the agent's speed (s). Elsewhere both are inf. The
evaluation's measures take the ego's path; the decision's lead-follow facts
the follower's (:mod:`trajeval_viz.decision`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .runs import first_extreme, run_starts

EXTEND = 100.0  # m of straight path past the last sample
_PRIME = 1_000_003  # cell keys: ix * _PRIME + iy
Array = np.ndarray


def path_arc(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Arc length (m) of the polyline at each of its vertices, (n,)."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])


@dataclass(frozen=True)
class Path:
    """An agent's path: vertices x, y (m, (k,)) and the arc length at each (m, (k,));
    ``sample_arc`` (m, (n,)): the arc length at each of the agent's samples."""

    x: Array
    y: Array
    arc: Array
    sample_arc: Array


def agent_path(x: Array, y: Array, heading: Array, behind: float = 0.0) -> Path:
    """The path of an agent sampled at (x, y) (m, (n,)) with headings (rad, (n,)),
    as the module's docstring says; ``behind`` (m): continued straight as far
    before its first sample too (its arc lengths there negative)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    moved = np.concatenate([[True], np.hypot(np.diff(x), np.diff(y)) > 0])
    px, py = x[moved], y[moved]
    px = np.append(px, px[-1] + EXTEND * np.cos(heading[-1]))
    py = np.append(py, py[-1] + EXTEND * np.sin(heading[-1]))
    arc = path_arc(px, py)
    if behind > 0:
        px = np.insert(px, 0, px[0] - behind * np.cos(heading[0]))
        py = np.insert(py, 0, py[0] - behind * np.sin(heading[0]))
        arc = np.insert(arc, 0, -behind)
    return Path(px, py, arc, path_arc(x, y))


def project(path: Path, x: Array, y: Array, reach: float) -> tuple[Array, Array, Array]:
    """The points (x, y) (m, (m,)) on the path: the arc length (m) of their nearest
    point, their distance from it (m) and the path's direction there (rad); inf,
    inf and NaN for a point farther than ``reach`` (m) from the path."""
    qx, qy = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    s, lateral = np.full(qx.size, np.inf), np.full(qx.size, np.inf)
    direction = np.full(qx.size, np.nan)
    q, j = near_segments(path.x, path.y, qx, qy, reach)  # cheap, then exact pairs
    if q.size == 0:
        return s, lateral, direction
    px, py = path.x, path.y
    ax, ay, dx, dy = px[j], py[j], px[j + 1] - px[j], py[j + 1] - py[j]
    seg2 = np.maximum(dx * dx + dy * dy, 1e-300)
    u = np.clip(((qx[q] - ax) * dx + (qy[q] - ay) * dy) / seg2, 0.0, 1.0)
    ex, ey = qx[q] - (ax + u * dx), qy[q] - (ay + u * dy)
    d2 = ex * ex + ey * ey
    best = first_extreme(d2, run_starts(q), np.fmin)[1]  # each point's nearest segment
    gap = np.sqrt(d2[best])
    near = best[gap <= reach]
    k, j = q[near], j[near]
    s[k] = path.arc[j] + u[near] * np.sqrt(seg2[near])
    lateral[k] = gap[gap <= reach]
    direction[k] = np.arctan2(dy[near], dx[near])
    return s, lateral, direction


def headway(
    path: Path,
    s_own: Array,
    own_length: float,
    own_width: float,
    x: Array,
    y: Array,
    length: Array,
    width: Array,
) -> np.ndarray:
    """Headway (m) of the agent of ``path`` at arc length ``s_own`` (m, (m,)) to
    vehicles at (x, y) (m, (m,)) of footprint length, width (m, (m,)); inf where
    not ahead on the path."""
    out = np.full(np.shape(x), np.inf)
    reach = 0.5 * (own_width + float(np.max(width, initial=0.0)))
    s, lateral, _ = project(path, x, y, reach)
    length, width = np.broadcast_to(length, np.shape(x)), np.broadcast_to(width, np.shape(x))
    s_own = np.asarray(s_own, float)
    ahead = np.flatnonzero((s > s_own) & (lateral <= 0.5 * (own_width + width)))
    gap = s[ahead] - s_own[ahead] - 0.5 * (own_length + length[ahead])
    out[ahead] = np.maximum(gap, 0.0)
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


def _cell_size(reach: float) -> float:
    """The hash's cell (m) for points within ``reach`` (m) of a polyline: such a
    point is within ``reach + cell / 4`` of a sample of the segment (samples at
    most half a cell apart, :func:`_cells`), so within one cell on each axis, in
    the 3 x 3 cells around its own, once ``cell >= 4/3 reach``."""
    return max(4.0 / 3.0 * reach * (1.0 + 1e-9), 1e-3)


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
    the point (x, y), by spatial hashing: cells of :func:`_cell_size`, each segment
    listed in the 3 x 3 cells around every cell it crosses (:func:`_cells`), a
    point paired with the segments listed in its own cell."""
    cell = _cell_size(reach)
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
    cell = _cell_size(reach)
    return _in_reach(_key(x, y, cell), _segment_cells(px, py, cell)[0])

"""Post-encroachment time (PET) of two sampled tracks, SSAM's "same position" definition.

For a position P that both footprints cover during their tracks, let each agent
occupy it from its arrival a(P) to its departure d(P); then
``PET(P) = a_later(P) - d_earlier(P)`` (the agent arriving first is the earlier
one), and ``PET = min over P``: negative when both occupied one position at
once, inf when the footprints never share a position.

Model: the tracks are linearly interpolated between samples (position, and
heading on the shorter arc, as in :mod:`.continuous`); on each step the box is
held at its mid-step heading while it translates, so its contact times with a
fixed box or point are closed form (:func:`.surrogate.relative_contact`).
A step across a gap longer than ``MAX_GAP_STEPS`` usual steps is no motion.

When the boxes never overlap at one time, PET is the least ``|t2 - t1|`` over
the times t1, t2 at which the two footprints (agent 1 at t1, agent 2 at t2)
touch: every position's two occupancy intervals lie on one side of each other,
and their gap is the least such difference over the position. It is found
exactly for every sampled pose of one agent against every step of the other
(both ways round), then again on ``REFINE`` poses between the samples around
the best pair, so the error shrinks as the step over ``REFINE``. When they do
overlap at one time, PET(P) is evaluated at the corners and centres of each box
at its samples, with exact occupancy intervals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .runs import run_starts
from .steps import MAX_GAP_STEPS, AgentStates
from .surrogate import relative_contact

REFINE = 32  # poses per sample step in the refinement around the best pair
CHUNK = 4  # poses or steps per run in the search for candidate pairs
REACH_SLACK = 1e-3  # m: beyond a box's reach in a step, for its rounding
_CORNERS = np.array([(1, 1), (-1, 1), (-1, -1), (1, -1), (0, 0)], dtype=float)


@dataclass(frozen=True)
class Pet:
    """PET (s, signed), the later agent's arrival at the position where it is
    reached (s; None when inf), and which agent passed there first (1 or 2)."""

    value: float
    t: float | None
    first: int | None


NEVER = Pet(float("inf"), None, None)


@dataclass(frozen=True)
class _Steps:
    """The interpolated motion of a track step by step (flat, (k,)): start time (s),
    duration (s), start centre (m), velocity (m/s), mid-step heading (rad)."""

    t: np.ndarray
    dt: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    heading: np.ndarray


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _steps(tr: AgentStates) -> _Steps:
    """The track's steps, but those across a gap longer than ``MAX_GAP_STEPS`` of its
    own usual (median) steps, or of no duration (:func:`_flat`)."""
    return _flat([tr]).moves.st


def _size(tr: AgentStates) -> tuple[float, float]:
    """The footprint (m): the largest length and width of the track."""
    return _largest(tr.length), _largest(tr.width)


def _largest(v: float | np.ndarray) -> float:
    return float(v) if np.isscalar(v) else float(np.max(v))


def _unwrapped(tr: AgentStates) -> np.ndarray:
    """The heading (rad) unwrapped along the track: the shorter arc between samples."""
    return tr.heading[0] + np.concatenate([[0.0], np.cumsum(_wrap(np.diff(tr.heading)))])


@dataclass(frozen=True)
class _Boxes:
    """Boxes at rest, flat: time (s), centre (m), heading (rad), half length and
    half width (m), and the pair (index into the opponents) each belongs to."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    half_l: np.ndarray
    half_w: np.ndarray
    pair: np.ndarray


@dataclass(frozen=True)
class _Moves:
    """Boxes in motion over one step each, flat: :class:`_Steps` with half sizes and
    the pair each belongs to."""

    st: _Steps
    half_l: np.ndarray
    half_w: np.ndarray
    pair: np.ndarray


@dataclass(frozen=True)
class _Chunks:
    """Runs of up to ``CHUNK`` consecutive items of one track, flat (c,): the first
    item, the stop of its track's items and the run's axis-aligned bounds (m: x min,
    y min, x max, y max); per track (n,): its first run and how many it has."""

    item0: np.ndarray
    stop: np.ndarray
    bounds: tuple[np.ndarray, ...]
    first: np.ndarray
    count: np.ndarray


def _chunks(start: np.ndarray, count: np.ndarray, x, y, ex, ey) -> _Chunks:
    """The :class:`_Chunks` of items laid out track by track (``start``, ``count``
    per track, (n,)), each item centred on (x, y) with half extents (ex, ey) (m)."""
    runs = -(-count // CHUNK)
    first = np.cumsum(runs) - runs
    track = np.repeat(np.arange(count.size), runs)
    item0 = start[track] + (np.arange(track.size) - first[track]) * CHUNK
    stop = (start + count)[track]
    if item0.size == 0:
        return _Chunks(item0, stop, (np.zeros(0),) * 4, first, runs)
    bounds = (
        np.minimum.reduceat(x - ex, item0),
        np.minimum.reduceat(y - ey, item0),
        np.maximum.reduceat(x + ex, item0),
        np.maximum.reduceat(y + ey, item0),
    )
    return _Chunks(item0, stop, bounds, first, runs)


@dataclass(frozen=True)
class _Flat:
    """Every track's poses at its samples and moves over its steps, flat and track
    after track (``pair``: the track's index); per track (n,): the start and count
    of its poses and of its moves, its usual move (s, the median of its moves'
    durations) and usual step (s, the median of its sample steps); the runs of
    poses and of moves (:class:`_Chunks`); the poses' half extents (m) and heading
    cos, sin; the moves' half step (m), middle (m), swept half extents (m) and
    heading cos, sin."""

    poses: _Boxes
    moves: _Moves
    pose_start: np.ndarray
    move_start: np.ndarray
    move_count: np.ndarray
    usual: np.ndarray
    step: np.ndarray
    pose_runs: _Chunks
    move_runs: _Chunks
    pose_geom: tuple[np.ndarray, ...]
    move_geom: tuple[np.ndarray, ...]


def _flat(tracks: list[AgentStates]) -> _Flat:
    """The :class:`_Flat` of ``tracks``: each track's steps from its own samples only
    (its own usual step decides its gaps), so a pair's PET depends on that pair."""
    half = np.array([_size(tr) for tr in tracks], dtype=float).reshape(-1, 2) / 2
    n_pose = np.array([tr.t.size for tr in tracks], dtype=int)
    ids = np.arange(len(tracks))
    t, x, y, h = (
        np.concatenate([getattr(tr, f) for tr in tracks]) for f in ("t", "x", "y", "heading")
    )
    pair = np.repeat(ids, n_pose)
    poses = _Boxes(t, x, y, h, half[pair, 0], half[pair, 1], pair)
    dt = np.diff(t)
    same = pair[1:] == pair[:-1]
    step = _group_median(dt[same], pair[1:][same], ids.size)  # each track's usual step (s)
    k = np.flatnonzero(same & (dt > 0) & (dt <= MAX_GAP_STEPS * step[pair[1:]]))
    st = _Steps(
        t[k], dt[k], x[k], y[k], (x[k + 1] - x[k]) / dt[k], (y[k + 1] - y[k]) / dt[k],
        h[k] + 0.5 * _wrap(h[k + 1] - h[k]),
    )  # fmt: skip
    moves = _Moves(st, half[pair[k], 0], half[pair[k], 1], pair[k])
    n_move = np.bincount(pair[k], minlength=ids.size)
    usual = _group_median(st.dt, pair[k], ids.size)
    pose_start, move_start = np.cumsum(n_pose) - n_pose, np.cumsum(n_move) - n_move
    pex, pey, c, s = _extents(poses.heading, poses.half_l, poses.half_w)
    hx, hy = 0.5 * st.vx * st.dt, 0.5 * st.vy * st.dt  # half the step
    mx, my = st.x + hx, st.y + hy  # the step's middle
    mex, mey, cm, sm = _extents(st.heading, moves.half_l, moves.half_w)
    mex, mey = mex + np.abs(hx), mey + np.abs(hy)  # the box swept over its step
    return _Flat(
        poses, moves, pose_start, move_start, n_move, usual, step,
        _chunks(pose_start, n_pose, poses.x, poses.y, pex, pey),
        _chunks(move_start, n_move, mx, my, mex, mey),
        (pex, pey, c, s), (hx, hy, mx, my, mex, mey, cm, sm),
    )  # fmt: skip


def _group_median(v: np.ndarray, group: np.ndarray, n: int) -> np.ndarray:
    """The median of the values ``v`` of each group 0..n-1 (``group``: ascending),
    as :func:`~..scenario.model.median` gives it (the mean of the two middle values
    for an even count); 0 for a group without values. (n,)"""
    counts = np.bincount(group, minlength=n)
    start = np.cumsum(counts) - counts
    v = v[np.lexsort((v, group))]
    out = np.zeros(n)
    mid = start + counts // 2
    odd, even = (counts % 2 == 1), (counts > 0) & (counts % 2 == 0)
    out[odd] = v[mid[odd]]
    out[even] = (v[mid[even] - 1] + v[mid[even]]) / 2
    return out


def _pair_contacts(
    poses: _Boxes, moves: _Moves, i: np.ndarray, j: np.ndarray, group: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Over the candidates (pose i, move j) of each group (``group`` of each
    candidate, 0..n-1): the least ``|t2 - t1|`` at which the moving box touches the
    pose, with its pose time t1 and contact time t2 (inf, nan, nan where none
    touches); among equal gaps the first candidate."""
    best = np.full(n, np.inf)
    t1_best, t2_best = np.full(n, np.nan), np.full(n, np.nan)
    if i.size == 0:
        return best, t1_best, t2_best
    st = moves.st
    s_in, s_out = relative_contact(
        st.x[j] - poses.x[i], st.y[j] - poses.y[i], st.vx[j], st.vy[j], poses.heading[i],
        2 * poses.half_l[i], 2 * poses.half_w[i], st.heading[j], 2 * moves.half_l[j],
        2 * moves.half_w[j],
    )  # fmt: skip
    lo = st.t[j] + np.maximum(s_in, 0.0)
    hi = st.t[j] + np.minimum(s_out, st.dt[j])
    touch = lo <= hi
    i, lo, hi, group = i[touch], lo[touch], hi[touch], group[touch]
    t1 = poses.t[i]
    t2 = np.clip(t1, lo, hi)  # the moving box's contact time nearest the pose's
    gap = np.abs(t2 - t1)
    order = np.lexsort((gap, group))
    first = order[run_starts(group[order])]
    best[group[first]], t1_best[group[first]], t2_best[group[first]] = (
        gap[first], t1[first], t2[first]
    )  # fmt: skip
    return best, t1_best, t2_best


def _extents(heading: np.ndarray, half_l: np.ndarray, half_w: np.ndarray) -> tuple[np.ndarray, ...]:
    """The half extents (m) on x and on y of oriented boxes (their axis-aligned
    bounds about the centre), and the cos and sin of their headings."""
    c, s = np.cos(heading), np.sin(heading)
    ac, as_ = np.abs(c), np.abs(s)
    return ac * half_l + as_ * half_w, as_ * half_l + ac * half_w, c, s


def _tracks_meet(pr: _Chunks, mr: _Chunks, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether the bounds (m) of all poses of track ``a[d]`` meet those of all moves
    of track ``b[d]``, per direction d: where not, no run of the one meets one of
    the other."""
    whole = []
    for r in (pr, mr):
        has = r.count > 0
        lo = np.full((2, r.count.size), np.inf)
        hi = np.full((2, r.count.size), -np.inf)
        if has.any():
            at = r.first[has]
            for k in range(2):
                lo[k, has] = np.minimum.reduceat(r.bounds[k], at)
                hi[k, has] = np.maximum.reduceat(r.bounds[k + 2], at)
        whole.append((lo, hi))
    (plo, phi), (mlo, mhi) = whole
    out = (plo[0][a] <= mhi[0][b]) & (mlo[0][b] <= phi[0][a])
    return out & (plo[1][a] <= mhi[1][b]) & (mlo[1][b] <= phi[1][a])


def _chunk_pairs(fl: _Flat, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, ...]:
    """The (pose item, move item, direction) triples, from the runs of ``CHUNK``
    poses of track ``a[d]`` and moves of track ``b[d]`` (each direction d) whose
    axis-aligned bounds meet; the triples in the order (direction, pose run, move
    run, pose, move)."""
    pr, mr = fl.pose_runs, fl.move_runs
    keep = _tracks_meet(pr, mr, a, b)
    na, nb = np.where(keep, pr.count[a], 0), mr.count[b]
    size = na * nb
    d = np.repeat(np.arange(a.size), size)
    local = np.arange(d.size) - np.repeat(np.cumsum(size) - size, size)
    nbd = nb[d]
    ca = pr.first[a][d] + local // np.maximum(nbd, 1)
    cb = mr.first[b][d] + local % np.maximum(nbd, 1)
    p, m = pr.bounds, mr.bounds
    meet = (p[0][ca] <= m[2][cb]) & (m[0][cb] <= p[2][ca])
    meet &= (p[1][ca] <= m[3][cb]) & (m[1][cb] <= p[3][ca])
    ca, cb, d = ca[meet], cb[meet], d[meet]
    k = np.arange(CHUNK)
    shape = (ca.size, CHUNK, CHUNK)
    i = np.broadcast_to(pr.item0[ca][:, None, None] + k[None, :, None], shape)
    j = np.broadcast_to(mr.item0[cb][:, None, None] + k[None, None, :], shape)
    ok = (i < pr.stop[ca][:, None, None]) & (j < mr.stop[cb][:, None, None])
    return i[ok], j[ok], np.broadcast_to(d[:, None, None], shape)[ok]


def _candidates(fl: _Flat, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, ...]:
    """(pose, move, direction) triples whose boxes may touch, the poses of track
    ``a[d]`` against the moves of track ``b[d]`` for each direction d: runs of
    ``CHUNK`` poses and moves whose axis-aligned bounds meet (the moving box's over
    its step), then each pose and move whose bounds meet, then those whose boxes
    (the moving one swept over its step) are not separated on the pose's two axes."""
    i, j, d = _chunk_pairs(fl, a, b)
    pex, pey, c, s = fl.pose_geom
    hx, hy, mx, my, mex, mey, cm, sm = fl.move_geom
    poses, moves = fl.poses, fl.moves
    dx, dy = mx[j] - poses.x[i], my[j] - poses.y[i]
    ok = (np.abs(dx) <= pex[i] + mex[j]) & (np.abs(dy) <= pey[i] + mey[j])
    i, j, d, dx, dy = i[ok], j[ok], d[ok], dx[ok], dy[ok]
    # separating axes of the pose: the moving box swept over its step (its support
    # plus half the step's) must reach the pose's box on both of the pose's axes
    c, s, cm, sm = c[i], s[i], cm[j], sm[j]
    cr, sr = np.abs(c * cm + s * sm), np.abs(c * sm - s * cm)
    hl, hw, sx, sy = moves.half_l[j], moves.half_w[j], hx[j], hy[j]
    near = np.abs(dx * c + dy * s) <= poses.half_l[i] + hl * cr + hw * sr + np.abs(sx * c + sy * s)
    near &= np.abs(dy * c - dx * s) <= poses.half_w[i] + hl * sr + hw * cr + np.abs(sy * c - sx * s)
    return i[near], j[near], d[near]


def _fine_poses(tr: AgentStates, t: float, pair: int, step: float) -> _Boxes:
    """``2 REFINE + 1`` interpolated poses of a track within one usual ``step`` (s) of
    ``t`` (s)."""
    ts = np.clip(np.linspace(t - step, t + step, 2 * REFINE + 1), tr.t[0], tr.t[-1])
    length, width = _size(tr)
    n = ts.size
    return _Boxes(
        *_poses_at(tr, ts), np.full(n, length / 2), np.full(n, width / 2), np.full(n, pair)
    )


def _near_moves(fl: _Flat, track: int, t: float) -> np.ndarray:
    """Indices of the moves of ``track`` whose middle is within two of its usual
    steps of ``t`` (s)."""
    a = int(fl.move_start[track])
    k = np.arange(a, a + int(fl.move_count[track]))
    st = fl.moves.st
    return k[np.abs(st.t[k] + 0.5 * st.dt[k] - t) <= 2 * fl.usual[track]]


def _overlapping(tracks: list[AgentStates], fl: _Flat, pairs: list[tuple[int, int]]) -> list[Pet]:
    """PET of each pair (agent 1, agent 2: indices into ``tracks``) whose boxes overlap
    at one time, all pairs in one batch: the least PET(P) over the corners and
    centres of both boxes at the samples where they overlap the other's box at
    that time, and the samples next to those (at every sample when the overlap
    falls between samples only); positions both do not cover drop out."""
    px, py, owner = [], [], []
    for q, (one, two) in enumerate(pairs):
        x, y = _overlap_points(tracks[one], tracks[two])
        px.append(x)
        py.append(y)
        owner.append(np.full(x.size, q))
    x, y, owner = np.concatenate(px), np.concatenate(py), np.concatenate(owner)
    counts = np.array([v.size for v in px], dtype=int)
    start = np.cumsum(counts) - counts
    occupied = []
    for side in (0, 1):  # each point against the steps of agent 1, then of agent 2
        blocks = []
        for pair, a, n in zip(pairs, start.tolist(), counts.tolist(), strict=True):
            k = pair[side]
            span = (int(fl.move_start[k]), int(fl.move_count[k]))
            blocks.append(_within_reach(x[a : a + n], y[a : a + n], a, fl.moves.st, span,
                                        _size(tracks[k])))  # fmt: skip
        p, j, dx, dy = (np.concatenate([b[f] for b in blocks]) for f in range(4))
        occupied.append(_arrivals(p, j, dx, dy, fl.moves, x.size))
    (a1, d1), (a2, d2) = occupied
    out = []
    for a, n in zip(start.tolist(), counts.tolist(), strict=True):
        out.append(_least_pet(*(v[a : a + n] for v in (a1, d1, a2, d2))))
    return out


def _overlap_points(tr1: AgentStates, tr2: AgentStates) -> tuple[np.ndarray, np.ndarray]:
    """The corners and centres (m, flat) of each box at the samples where it overlaps
    the other's box at that time, with their neighbours (:func:`_overlap_samples`):
    ``tr1``'s, then ``tr2``'s."""
    points = []
    for tr, other in ((tr1, tr2), (tr2, tr1)):
        k = _overlap_samples(tr, other)
        length, width = _size(tr)
        c, s = np.cos(tr.heading[k])[:, None], np.sin(tr.heading[k])[:, None]
        u, v = 0.5 * length * _CORNERS[:, 0], 0.5 * width * _CORNERS[:, 1]
        points.append((tr.x[k, None] + c * u - s * v, tr.y[k, None] + s * u + c * v))
    px = np.concatenate([p[0].ravel() for p in points])
    py = np.concatenate([p[1].ravel() for p in points])
    return px, py


def _least_pet(a1: np.ndarray, d1: np.ndarray, a2: np.ndarray, d2: np.ndarray) -> Pet:
    """The least PET(P) over points of the arrivals and departures (s) of agent 1
    (a1, d1) and agent 2 (a2, d2) at each; NEVER where no point is held by both."""
    both = np.isfinite(a1) & np.isfinite(a2)
    if not both.any():
        return NEVER
    a1, d1, a2, d2 = a1[both], d1[both], a2[both], d2[both]
    one_first = a1 <= a2
    value = np.where(one_first, a2 - d1, a1 - d2)
    k = int(np.argmin(value))
    later = a2[k] if one_first[k] else a1[k]
    return Pet(float(value[k]), float(later), 1 if one_first[k] else 2)


def _overlap_samples(tr: AgentStates, other: AgentStates) -> np.ndarray:
    """Indices of ``tr``'s samples where its box overlaps ``other``'s at that time
    (interpolated), with their neighbours; all samples when there are none."""
    inside = (tr.t >= other.t[0]) & (tr.t <= other.t[-1])
    t, x, y, h = (v[inside] for v in _poses_at(other, tr.t))
    (l1, w1), (l2, w2) = _size(tr), _size(other)
    s_in, s_out = relative_contact(
        x - tr.x[inside], y - tr.y[inside], 0.0, 0.0, tr.heading[inside], l1, w1, h, l2, w2
    )
    hit = np.flatnonzero(inside)[(s_in <= 0) & (s_out >= 0)]
    if hit.size == 0:
        return np.arange(tr.t.size)
    return np.unique(np.clip(np.concatenate([hit - 1, hit, hit + 1]), 0, tr.t.size - 1))


def _poses_at(tr: AgentStates, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """(t, x, y, heading) of the interpolated track at the times ``t`` (s)."""
    return t, np.interp(t, tr.t, tr.x), np.interp(t, tr.t, tr.y), np.interp(t, tr.t, _unwrapped(tr))


def _occupancy(
    px: np.ndarray, py: np.ndarray, tr: AgentStates, st: _Steps
) -> tuple[np.ndarray, ...]:
    """Arrival and departure times (s) of ``tr``'s box at each point (inf, -inf:
    never), over its steps ``st`` (:func:`_within_reach`, :func:`_arrivals`)."""
    length, width = _size(tr)
    k = st.t.size
    moves = _Moves(st, np.full(k, length / 2), np.full(k, width / 2), np.zeros(k, dtype=int))
    p, j, dx, dy = _within_reach(px, py, 0, st, (0, k), (length, width))
    return _arrivals(p, j, dx, dy, moves, px.size)


def _within_reach(
    px: np.ndarray, py: np.ndarray, base: int, st: _Steps, moves: tuple[int, int],
    size: tuple[float, float],
) -> tuple[np.ndarray, ...]:  # fmt: skip
    """The (point, move) candidates of the points (px, py) (m; numbered from ``base``)
    and the moves [a, a + n) = ``moves`` of ``st`` of a box of ``size`` (length,
    width, m): those within the box's half diagonal plus the step's travel (and
    ``REACH_SLACK``) of each other (the box cannot cover a point farther than that
    during the step), point by point in move order, with the move's start less the
    point (dx, dy, m)."""
    a, n = moves
    x, y, vx, vy, dt = (v[a : a + n] for v in (st.x, st.y, st.vx, st.vy, st.dt))
    dx, dy = x - px[:, None], y - py[:, None]
    reach = 0.5 * np.hypot(*size) + np.hypot(vx, vy) * dt + REACH_SLACK
    p, k = np.nonzero(np.hypot(dx, dy) <= reach)
    return p + base, k + a, dx[p, k], dy[p, k]


def _arrivals(
    p: np.ndarray, j: np.ndarray, dx: np.ndarray, dy: np.ndarray, moves: _Moves, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Arrival and departure times (s) at each of ``n`` points (inf, -inf: never) from
    the (point p, move j) candidates (p ascending, a point's moves in time order)
    with the move's start less the point (dx, dy, m)."""
    arrive, depart = np.full(n, np.inf), np.full(n, -np.inf)
    if p.size == 0:
        return arrive, depart
    st = moves.st

    def contact(sel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """lo, hi (s) and whether they touch, of the candidates ``sel``."""
        k = j[sel]
        s_in, s_out = relative_contact(
            dx[sel], dy[sel], st.vx[k], st.vy[k], 0.0, 0.0, 0.0, st.heading[k],
            2 * moves.half_l[k], 2 * moves.half_w[k],
        )  # fmt: skip
        lo = st.t[k] + np.maximum(s_in, 0.0)
        hi = st.t[k] + np.minimum(s_out, st.dt[k])
        return lo, hi, lo <= hi

    for sel in _ends_first(p, contact):
        lo, hi, touch = sel
        np.minimum.at(arrive, lo[1][touch], lo[0][touch])
        np.maximum.at(depart, hi[1][touch], hi[0][touch])
    return arrive, depart


ENDS = 4  # candidate steps per point tried first from each end (:func:`_ends_first`)


def _ends_first(p: np.ndarray, contact) -> list[tuple]:
    """The contact intervals that decide each point's arrival and departure, from its
    candidate steps (``p``: the point of each candidate, ascending, and within a
    point its steps in time order): the first and last ``ENDS`` of each point's
    candidates, then all the others of the points where those do not decide.

    A point's arrival is the least ``lo`` of its touching steps. Steps follow in
    time and ``lo <= hi <= end of its step <= start of the step after next``, so
    the least is at its first touching step or the next one: when the first
    touching step is among the first ``ENDS - 1``, the first ``ENDS`` hold the
    least. Likewise the departure (the largest ``hi``) at the other end. Returns
    ``((lo, point), (hi, point), touch)`` per batch computed."""
    starts = run_starts(p)
    counts = np.diff(np.append(starts, p.size))
    run = np.repeat(np.arange(starts.size), counts)
    rank = np.arange(p.size) - starts[run]
    back = counts[run] - 1 - rank
    ends = np.flatnonzero((rank < ENDS) | (back < ENDS))
    lo, hi, touch = contact(ends)
    decided = np.zeros(starts.size, dtype=bool)
    np.logical_or.at(decided, run[ends], touch & (rank[ends] < ENDS - 1))
    late = np.zeros(starts.size, dtype=bool)
    np.logical_or.at(late, run[ends], touch & (back[ends] < ENDS - 1))
    out = [((lo, p[ends]), (hi, p[ends]), touch)]
    rest = np.flatnonzero((rank >= ENDS) & (back >= ENDS) & ~(decided & late)[run])
    if rest.size:
        lo, hi, touch = contact(rest)
        out.append(((lo, p[rest]), (hi, p[rest]), touch))
    return out


def pet_pairs(tracks: list[AgentStates], first: np.ndarray, second: np.ndarray) -> list[Pet]:
    """The PET of each pair k of ``tracks``: ``tracks[first[k]]`` (agent 1) against
    ``tracks[second[k]]`` (agent 2), every pair in one batch (``first``, ``second``:
    (p,) indices); each pair's value depends on its two tracks only. Pairs whose
    tracks' bounds never meet (:func:`_may_touch`) are never sharing a position;
    the others are computed over their tracks only (:func:`_pet_batch`)."""
    first, second = np.asarray(first, dtype=int), np.asarray(second, dtype=int)
    out = [NEVER] * first.size
    live = _may_touch(tracks, first, second)
    if live.size == 0:
        return out
    used = np.unique(np.concatenate([first[live], second[live]]))
    got = _pet_batch(
        [tracks[k] for k in used.tolist()],
        np.searchsorted(used, first[live]),
        np.searchsorted(used, second[live]),
    )
    for k, value in zip(live.tolist(), got, strict=True):
        out[k] = value
    return out


def _may_touch(tracks: list[AgentStates], first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """The pairs (indices into ``first``, ``second``) of two tracks of two samples or
    more whose bounds meet: each track's samples' axis-aligned bounds grown by its
    box's half diagonal and ``REACH_SLACK`` (m) hold every pose and step of its box."""
    sizes = np.array([tr.t.size for tr in tracks], dtype=int)
    live = np.flatnonzero((sizes[first] > 1) & (sizes[second] > 1))
    if live.size == 0:
        return live
    has = np.flatnonzero(sizes > 1)
    x = np.concatenate([tracks[k].x for k in has.tolist()])
    y = np.concatenate([tracks[k].y for k in has.tolist()])
    at = np.cumsum(sizes[has]) - sizes[has]
    grow = np.array([0.5 * np.hypot(*_size(tracks[k])) for k in has.tolist()]) + REACH_SLACK
    lo = np.full((2, sizes.size), np.inf)
    hi = np.full((2, sizes.size), -np.inf)
    lo[0, has], lo[1, has] = np.minimum.reduceat(x, at) - grow, np.minimum.reduceat(y, at) - grow
    hi[0, has], hi[1, has] = np.maximum.reduceat(x, at) + grow, np.maximum.reduceat(y, at) + grow
    a, b = first[live], second[live]
    meet = (lo[0, a] <= hi[0, b]) & (lo[0, b] <= hi[0, a])
    meet &= (lo[1, a] <= hi[1, b]) & (lo[1, b] <= hi[1, a])
    return live[meet]


def _pet_batch(tracks: list[AgentStates], first: np.ndarray, second: np.ndarray) -> list[Pet]:
    """:func:`pet_pairs` of pairs of tracks of two samples or more: the poses of each
    agent against the steps of the other, both ways round (:func:`_candidates`),
    then the refinement around each pair's best times (:func:`_refined`), and the
    pairs whose boxes overlap at one time from their points (:func:`_overlapping`)."""
    n = first.size
    out = [NEVER] * n
    fl = _flat(tracks)
    # direction 2 q: agent 1's poses against agent 2's moves; 2 q + 1 the other way
    a = np.stack([first, second], axis=1).ravel()
    b = np.stack([second, first], axis=1).ravel()
    i, j, d = _candidates(fl, a, b)
    best, tp, tm = (v.reshape(n, 2) for v in _pair_contacts(fl.poses, fl.moves, i, j, d, 2 * n))
    one = best[:, 1] < best[:, 0]  # agent 2's pose first
    gap = np.where(one, best[:, 1], best[:, 0])
    t1 = np.where(one, tm[:, 1], tp[:, 0])  # agent 1's time
    t2 = np.where(one, tp[:, 1], tm[:, 0])  # agent 2's
    refine = np.flatnonzero((gap > 0) & (gap < np.inf)).tolist()
    if refine:
        gap, t1, t2 = _refined(fl, tracks, first, second, refine, gap, t1, t2)
    for k in np.flatnonzero(np.isfinite(gap) & (gap != 0.0)).tolist():
        out[k] = Pet(float(gap[k]), float(max(t1[k], t2[k])), 1 if t1[k] < t2[k] else 2)
    together = np.flatnonzero(gap == 0.0).tolist()  # the boxes overlap at one time
    pairs = [(int(first[k]), int(second[k])) for k in together]
    for k, value in zip(together, _overlapping(tracks, fl, pairs) if pairs else [], strict=True):
        out[k] = value
    return out


def _refined(
    fl: _Flat, tracks: list[AgentStates], first: np.ndarray, second: np.ndarray,
    refine: list[int], gap: np.ndarray, t1: np.ndarray, t2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The pairs ``refine`` again with ``2 REFINE + 1`` poses between the samples of
    each agent around its best time (s) against the other's moves near the other's
    best time: the gap (s) and the two agents' times (s) of every pair, (n,) each."""
    n = gap.size
    parts: list[list] = [[], []]  # per side: (fine poses, pose index, move index)
    base = [0, 0]
    for k in refine:
        for side, (me, you, t_me, t_you) in enumerate(
            ((first[k], second[k], t1[k], t2[k]), (second[k], first[k], t2[k], t1[k]))
        ):
            fine = _fine_poses(tracks[me], t_me, k, float(fl.step[me]))
            m = _near_moves(fl, int(you), t_you)
            i = np.repeat(np.arange(fine.t.size) + base[side], m.size)
            parts[side].append((fine, i, np.tile(m, fine.t.size)))
            base[side] += fine.t.size
    for side, got in enumerate(parts):
        poses = _concat_boxes([p[0] for p in got])
        i, j = np.concatenate([p[1] for p in got]), np.concatenate([p[2] for p in got])
        r = _pair_contacts(poses, fl.moves, i, j, poses.pair[i], n)
        better = r[0] < gap
        gap = np.where(better, r[0], gap)
        t1 = np.where(better, r[2] if side else r[1], t1)
        t2 = np.where(better, r[1] if side else r[2], t2)
    return gap, t1, t2


def pet_many(ego: AgentStates, others: list[AgentStates]) -> list[Pet]:
    """The PET of ``ego`` (agent 1) against each of ``others`` (agent 2), all pairs in
    one batch (:func:`pet_pairs`)."""
    n = len(others)
    return pet_pairs([ego, *others], np.zeros(n, dtype=int), np.arange(1, n + 1))


def _concat_boxes(parts: list[_Boxes]) -> _Boxes:
    return _Boxes(
        *(np.concatenate([getattr(b, f) for b in parts]) for f in _Boxes.__dataclass_fields__)
    )


def pet(tr1: AgentStates, tr2: AgentStates) -> Pet:
    """The post-encroachment time of two tracks (see the module's docstring)."""
    return pet_many(tr1, [tr2])[0]

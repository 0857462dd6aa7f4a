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

from ..scenario.model import median
from .headway import near_polyline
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
    dt = np.diff(tr.t)
    ok = dt <= MAX_GAP_STEPS * median(dt) if dt.size else dt.astype(bool)
    vx, vy = np.diff(tr.x) / dt, np.diff(tr.y) / dt
    mid = tr.heading[:-1] + 0.5 * _wrap(np.diff(tr.heading))
    k = np.flatnonzero(ok)
    return _Steps(tr.t[k], dt[k], tr.x[k], tr.y[k], vx[k], vy[k], mid[k])


def _size(tr: AgentStates) -> tuple[float, float]:
    """The footprint (m): the largest length and width of the track."""
    return _largest(tr.length), _largest(tr.width)


def _largest(v: float | np.ndarray) -> float:
    return float(v) if np.isscalar(v) else float(np.max(v))


def _radius(tr: AgentStates) -> float:
    length, width = _size(tr)
    return 0.5 * float(np.hypot(length, width))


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


def _ego_side(tr: AgentStates) -> tuple[_Boxes, _Moves]:
    """The ego's poses at its samples and its steps, once for every pair (pair -1)."""
    length, width = _size(tr)
    st = _steps(tr)
    k = st.t.size
    boxes = _Boxes(
        tr.t, tr.x, tr.y, tr.heading, np.full(tr.t.size, length / 2),
        np.full(tr.t.size, width / 2), np.full(tr.t.size, -1),
    )  # fmt: skip
    return boxes, _Moves(st, np.full(k, length / 2), np.full(k, width / 2), np.full(k, -1))


def _pair_contacts(
    poses: _Boxes, moves: _Moves, i: np.ndarray, j: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Over the candidates (pose i, move j) of each pair (0..n-1, the non-ego side's
    pair): the least ``|t2 - t1|`` at which the moving box touches the pose, with its
    pose time t1 and contact time t2 (inf, nan, nan where none touches)."""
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
    i, j, lo, hi = i[touch], j[touch], lo[touch], hi[touch]
    t1 = poses.t[i]
    t2 = np.clip(t1, lo, hi)  # the moving box's contact time nearest the pose's
    gap = np.abs(t2 - t1)
    pair = np.maximum(poses.pair[i], moves.pair[j])  # the ego's side is -1
    order = np.lexsort((gap, pair))
    first = order[run_starts(pair[order])]
    best[pair[first]], t1_best[pair[first]], t2_best[pair[first]] = gap[first], t1[first], t2[first]
    return best, t1_best, t2_best


def _extents(heading: np.ndarray, half_l: np.ndarray, half_w: np.ndarray) -> tuple[np.ndarray, ...]:
    """The half extents (m) on x and on y of oriented boxes (their axis-aligned
    bounds about the centre), and the cos and sin of their headings."""
    c, s = np.cos(heading), np.sin(heading)
    ac, as_ = np.abs(c), np.abs(s)
    return ac * half_l + as_ * half_w, as_ * half_l + ac * half_w, c, s


def _chunk_bounds(x, y, ex, ey) -> tuple[np.ndarray, ...]:
    """Axis-aligned bounds (m) of consecutive runs of ``CHUNK`` items, each item
    centred on (x, y) with half extents (ex, ey)."""
    starts = np.arange(0, x.size, CHUNK)
    return (
        np.minimum.reduceat(x - ex, starts),
        np.minimum.reduceat(y - ey, starts),
        np.maximum.reduceat(x + ex, starts),
        np.maximum.reduceat(y + ey, starts),
    )


def _candidates(poses: _Boxes, moves: _Moves) -> tuple[np.ndarray, np.ndarray]:
    """(pose, move) index pairs whose boxes may touch: runs of ``CHUNK`` poses and
    moves whose axis-aligned bounds meet (the moving box's over its step), then
    each pose and move whose bounds meet, then those whose boxes (the moving one
    swept over its step) are not separated on the pose's two axes."""
    st = moves.st
    if poses.t.size == 0 or st.t.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    hx, hy = 0.5 * st.vx * st.dt, 0.5 * st.vy * st.dt  # half the step
    mx, my = st.x + hx, st.y + hy  # the step's middle
    pex, pey, c, s = _extents(poses.heading, poses.half_l, poses.half_w)
    mex, mey, cm, sm = _extents(st.heading, moves.half_l, moves.half_w)
    mex, mey = mex + np.abs(hx), mey + np.abs(hy)  # the box swept over its step
    a = _chunk_bounds(poses.x, poses.y, pex, pey)
    b = _chunk_bounds(mx, my, mex, mey)
    ca, cb = np.nonzero(
        (a[0][:, None] <= b[2][None, :])
        & (b[0][None, :] <= a[2][:, None])
        & (a[1][:, None] <= b[3][None, :])
        & (b[1][None, :] <= a[3][:, None])
    )
    k = np.arange(CHUNK)
    i = np.broadcast_to(ca[:, None, None] * CHUNK + k[None, :, None], (ca.size, CHUNK, CHUNK))
    j = np.broadcast_to(cb[:, None, None] * CHUNK + k[None, None, :], (cb.size, CHUNK, CHUNK))
    i, j = i.ravel(), j.ravel()
    ok = (i < poses.t.size) & (j < st.t.size)
    i, j = i[ok], j[ok]
    dx, dy = mx[j] - poses.x[i], my[j] - poses.y[i]
    ok = (np.abs(dx) <= pex[i] + mex[j]) & (np.abs(dy) <= pey[i] + mey[j])
    i, j, dx, dy = i[ok], j[ok], dx[ok], dy[ok]
    # separating axes of the pose: the moving box swept over its step (its support
    # plus half the step's) must reach the pose's box on both of the pose's axes
    c, s, cm, sm = c[i], s[i], cm[j], sm[j]
    cr, sr = np.abs(c * cm + s * sm), np.abs(c * sm - s * cm)
    hl, hw, sx, sy = moves.half_l[j], moves.half_w[j], hx[j], hy[j]
    near = np.abs(dx * c + dy * s) <= poses.half_l[i] + hl * cr + hw * sr + np.abs(sx * c + sy * s)
    near &= np.abs(dy * c - dx * s) <= poses.half_w[i] + hl * sr + hw * cr + np.abs(sy * c - sx * s)
    return i[near], j[near]


def _others_side(others: list[AgentStates], keep: np.ndarray) -> tuple[_Boxes, _Moves]:
    """The poses and steps of the opponents ``keep`` (indices), all in one flat batch."""
    tracks = [others[k] for k in keep]
    sizes = np.array([_size(o) for o in tracks]).reshape(-1, 2)
    counts = np.array([o.t.size for o in tracks], dtype=int)
    pair = np.repeat(keep, counts)
    half_l, half_w = np.repeat(sizes[:, 0] / 2, counts), np.repeat(sizes[:, 1] / 2, counts)
    cat = [np.concatenate([getattr(o, f) for o in tracks]) for f in ("t", "x", "y", "heading")]
    t, x, y, h = cat
    poses = _Boxes(t, x, y, h, half_l, half_w, pair)
    dt = np.diff(t)
    same = pair[1:] == pair[:-1]
    usual = median(dt[same]) if same.any() else 1.0
    k = np.flatnonzero(same & (dt > 0) & (dt <= MAX_GAP_STEPS * usual))
    st = _Steps(
        t[k], dt[k], x[k], y[k], (x[k + 1] - x[k]) / dt[k], (y[k + 1] - y[k]) / dt[k],
        h[k] + 0.5 * _wrap(h[k + 1] - h[k]),
    )  # fmt: skip
    return poses, _Moves(st, half_l[k], half_w[k], pair[k])


def _fine_poses(tr: AgentStates, t: float, pair: int) -> _Boxes:
    """``2 REFINE + 1`` interpolated poses of a track within one usual step of ``t``."""
    step = float(median(np.diff(tr.t)))
    ts = np.clip(np.linspace(t - step, t + step, 2 * REFINE + 1), tr.t[0], tr.t[-1])
    length, width = _size(tr)
    n = ts.size
    return _Boxes(
        *_poses_at(tr, ts), np.full(n, length / 2), np.full(n, width / 2), np.full(n, pair)
    )


def _near_moves(moves: _Moves, pair: int, t: float) -> np.ndarray:
    """Indices of the moves of ``pair`` (-1: the ego's) starting within two usual
    steps of ``t``."""
    k = np.flatnonzero(moves.pair == pair)
    if k.size == 0:
        return k
    usual = float(median(moves.st.dt[k]))
    return k[np.abs(moves.st.t[k] + 0.5 * moves.st.dt[k] - t) <= 2 * usual]


def _overlapping(tr1: AgentStates, tr2: AgentStates) -> Pet:
    """PET when the boxes overlap at one time: the least PET(P) over the corners and
    centres of both boxes at the samples where they overlap the other's box at
    that time, and the samples next to those (at every sample when the overlap
    falls between samples only); positions both do not cover drop out."""
    points = []
    for tr, other in ((tr1, tr2), (tr2, tr1)):
        k = _overlap_samples(tr, other)
        length, width = _size(tr)
        c, s = np.cos(tr.heading[k])[:, None], np.sin(tr.heading[k])[:, None]
        u, v = 0.5 * length * _CORNERS[:, 0], 0.5 * width * _CORNERS[:, 1]
        points.append((tr.x[k, None] + c * u - s * v, tr.y[k, None] + s * u + c * v))
    px = np.concatenate([p[0].ravel() for p in points])
    py = np.concatenate([p[1].ravel() for p in points])
    a1, d1 = _occupancy(px, py, tr1, _steps(tr1))
    a2, d2 = _occupancy(px, py, tr2, _steps(tr2))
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
    """Arrival and departure times (s) of ``tr``'s box at each point (inf, -inf: never).

    Only the (point, step) pairs within the box's half diagonal plus the step's
    travel (and ``REACH_SLACK``) of each other take part: the box cannot cover a
    point farther than that during the step."""
    length, width = _size(tr)
    dx, dy = st.x - px[:, None], st.y - py[:, None]
    reach = 0.5 * np.hypot(length, width) + np.hypot(st.vx, st.vy) * st.dt + REACH_SLACK
    p, k = np.nonzero(np.hypot(dx, dy) <= reach)
    arrive, depart = np.full(px.size, np.inf), np.full(px.size, -np.inf)
    if p.size == 0:
        return arrive, depart

    def contact(sel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """lo, hi (s) and whether they touch, of the candidates ``sel``."""
        q, j = p[sel], k[sel]
        s_in, s_out = relative_contact(
            dx[q, j], dy[q, j], st.vx[j], st.vy[j], 0.0, 0.0, 0.0, st.heading[j], length, width
        )
        lo = st.t[j] + np.maximum(s_in, 0.0)
        hi = st.t[j] + np.minimum(s_out, st.dt[j])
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


def pet_many(ego: AgentStates, others: list[AgentStates]) -> list[Pet]:
    """The PET of ``ego`` (agent 1) against each of ``others`` (agent 2), all pairs in
    one batch. Only the opponents' poses and steps that come within reach of the
    ego's path (its sample polyline: the ego's box is centred on it) take part
    (:func:`.headway.near_polyline`, one spatial hash for all)."""
    n = len(others)
    out = [NEVER] * n
    keep = np.array([k for k in range(n) if others[k].t.size > 1], dtype=int)
    if keep.size == 0 or ego.t.size < 2:
        return out
    ego_poses, ego_moves = _ego_side(ego)
    opp_poses, opp_moves = _others_side(others, keep)
    reach = _radius(ego) + float(np.hypot(opp_poses.half_l, opp_poses.half_w).max())
    st = opp_moves.st
    half_step = 0.5 * np.hypot(st.vx, st.vy) * st.dt
    opp_poses = _take(opp_poses, near_polyline(ego.x, ego.y, opp_poses.x, opp_poses.y, reach))
    mid_x, mid_y = st.x + 0.5 * st.vx * st.dt, st.y + 0.5 * st.vy * st.dt
    grown = reach + float(half_step.max(initial=0.0))
    opp_moves = _take(opp_moves, near_polyline(ego.x, ego.y, mid_x, mid_y, grown))
    # ego poses against the opponents' steps, and the opponents' poses against the ego's
    g1 = _pair_contacts(ego_poses, opp_moves, *_candidates(ego_poses, opp_moves), n)
    g2 = _pair_contacts(opp_poses, ego_moves, *_candidates(opp_poses, ego_moves), n)
    first = g2[0] < g1[0]
    gap = np.where(first, g2[0], g1[0])
    t1 = np.where(first, g2[2], g1[1])  # the ego's time
    t2 = np.where(first, g2[1], g1[2])  # the opponent's
    refine = np.flatnonzero((gap > 0) & (gap < np.inf)).tolist()
    if refine:  # again with poses between the samples, around each pair's best times
        fine_ego = [_fine_poses(ego, t1[k], k) for k in refine]
        fine_opp = [_fine_poses(others[k], t2[k], k) for k in refine]
        i1, j1, i2, j2 = [], [], [], []
        base1 = base2 = 0
        for k, fe, fo in zip(refine, fine_ego, fine_opp, strict=True):
            m = _near_moves(opp_moves, k, t2[k])
            i1.append(np.repeat(np.arange(fe.t.size) + base1, m.size))
            j1.append(np.tile(m, fe.t.size))
            m = _near_moves(ego_moves, -1, t1[k])
            i2.append(np.repeat(np.arange(fo.t.size) + base2, m.size))
            j2.append(np.tile(m, fo.t.size))
            base1, base2 = base1 + fe.t.size, base2 + fo.t.size
        cat = _concat_boxes
        r1 = _pair_contacts(cat(fine_ego), opp_moves, np.concatenate(i1), np.concatenate(j1), n)
        r2 = _pair_contacts(cat(fine_opp), ego_moves, np.concatenate(i2), np.concatenate(j2), n)
        for r, ego_pose in ((r1, True), (r2, False)):
            better = r[0] < gap
            gap = np.where(better, r[0], gap)
            t1 = np.where(better, r[1] if ego_pose else r[2], t1)
            t2 = np.where(better, r[2] if ego_pose else r[1], t2)
    for k in np.flatnonzero(np.isfinite(gap)).tolist():
        if gap[k] == 0.0:  # the boxes overlap at one time
            out[k] = _overlapping(ego, others[k])
        else:
            out[k] = Pet(float(gap[k]), float(max(t1[k], t2[k])), 1 if t1[k] < t2[k] else 2)
    return out


def _take(items, keep: np.ndarray):
    """The ``keep`` (boolean) items of a :class:`_Boxes` or :class:`_Moves`."""
    if isinstance(items, _Moves):
        st = items.st
        return _Moves(
            _Steps(*(getattr(st, f)[keep] for f in _Steps.__dataclass_fields__)),
            items.half_l[keep], items.half_w[keep], items.pair[keep],
        )  # fmt: skip
    return _Boxes(*(getattr(items, f)[keep] for f in _Boxes.__dataclass_fields__))


def _concat_boxes(parts: list[_Boxes]) -> _Boxes:
    return _Boxes(
        *(np.concatenate([getattr(b, f) for b in parts]) for f in _Boxes.__dataclass_fields__)
    )


def pet(tr1: AgentStates, tr2: AgentStates) -> Pet:
    """The post-encroachment time of two tracks (see the module's docstring)."""
    return pet_many(tr1, [tr2])[0]

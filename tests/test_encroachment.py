"""PET against a dense-sampling reference: a fine grid of positions, a fine grid of
times, and an exact point-in-box test of the linearly interpolated tracks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trajeval_viz.safety.encroachment import pet
from trajeval_viz.safety.steps import AgentStates as Track


def track(x0, y0, heading, speed, t_end=10.0, dt=0.1, turn=0.0, length=4.0, width=2.0):
    """A sampled track: constant speed, heading changing at ``turn`` rad/s."""
    t = np.arange(0.0, t_end + 1e-9, dt)
    h = heading + turn * t
    # positions integrated exactly for a constant turn rate (a straight line when 0)
    if turn:
        x = x0 + speed / turn * (np.sin(h) - math.sin(heading))
        y = y0 - speed / turn * (np.cos(h) - math.cos(heading))
    else:
        x, y = x0 + speed * math.cos(heading) * t, y0 + speed * math.sin(heading) * t
    return Track(t, x, y, h, np.full(t.size, speed), np.float64(length), np.float64(width))


def dense_pet(a: Track, b: Track, spacing: float = 0.1, dt: float = 0.004) -> float:
    """PET by brute force: occupancy of every grid position at every fine time."""

    def sampled(tr):
        t = np.arange(tr.t[0], tr.t[-1] + 1e-12, dt)
        h = np.interp(t, tr.t, np.unwrap(tr.heading))
        return t, np.interp(t, tr.t, tr.x), np.interp(t, tr.t, tr.y), h

    sa, sb = sampled(a), sampled(b)
    r = 0.5 * math.hypot(4.0, 2.0) + 0.1
    lo = np.maximum([sa[1].min(), sa[2].min()], [sb[1].min(), sb[2].min()]) - r
    hi = np.minimum([sa[1].max(), sa[2].max()], [sb[1].max(), sb[2].max()]) + r
    if np.any(lo > hi):
        return math.inf
    gx, gy = np.meshgrid(*(np.arange(lo[k], hi[k], spacing) for k in (0, 1)))
    px, py = gx.ravel(), gy.ravel()

    def occupancy(tr, s):
        t, x, y, h = s
        arrive = np.full(px.size, np.inf)
        depart = np.full(px.size, -np.inf)
        for k in range(t.size):
            dx, dy = px - x[k], py - y[k]
            along = dx * math.cos(h[k]) + dy * math.sin(h[k])
            across = -dx * math.sin(h[k]) + dy * math.cos(h[k])
            inside = (np.abs(along) <= tr.length / 2) & (np.abs(across) <= tr.width / 2)
            arrive[inside] = np.minimum(arrive[inside], t[k])
            depart[inside] = t[k]
        return arrive, depart

    a1, d1 = occupancy(a, sa)
    a2, d2 = occupancy(b, sb)
    both = np.isfinite(a1) & np.isfinite(a2)
    if not both.any():
        return math.inf
    value = np.where(a1 <= a2, a2 - d1, a1 - d2)[both]
    return float(value.min())


CASES = {
    # ego eastbound through the origin; the other northbound, 1-2 s behind
    "crossing, ego first": (track(-30, 0, 0, 10), track(0, -40, math.pi / 2, 8)),
    "crossing, other first": (track(-40, 0, 0, 8), track(0, -25, math.pi / 2, 10)),
    "following on one path": (track(-20, 0, 0, 10, t_end=5), track(-45, 0, 0, 10, t_end=5)),
    "collision": (track(-30, 0, 0, 10), track(0, -30, math.pi / 2, 10)),
    "turning across": (track(-30, -3, 0, 8, turn=0.1), track(5, -30, math.pi / 2, 9)),
    "oblique": (track(-20, -3, 0.3, 9, t_end=5), track(10, -15, 2.0, 7, t_end=5)),
}


@pytest.mark.parametrize("name", CASES)
def test_pet_matches_the_dense_reference(name):
    a, b = CASES[name]
    got, ref = pet(a, b), dense_pet(a, b)
    # the reference resolves positions to 0.1 m and times to 4 ms, and its grid misses
    # the extreme position by up to a spacing: at ~10 m/s it reads up to 0.02 s high
    assert ref - 0.025 <= got.value <= ref + 0.005, (got, ref)
    assert pet(b, a).value == pytest.approx(got.value, abs=1e-9)  # symmetric


def test_pet_signs_and_who_came_first():
    ego_first = pet(*CASES["crossing, ego first"])
    assert ego_first.value > 0 and ego_first.first == 1
    other_first = pet(*CASES["crossing, other first"])
    assert other_first.value > 0 and other_first.first == 2
    assert pet(*CASES["collision"]).value < 0
    # following 25 m behind at the same speed: the gap (25 m less one 4 m length) / 10 m/s
    assert pet(*CASES["following on one path"]).value == pytest.approx(2.1, abs=1e-6)


def test_pet_is_inf_when_the_footprints_never_share_a_position():
    lanes = pet(track(-30, 0, 0, 10), track(-30, 3.5, 0, 12))
    assert lanes.value == math.inf and lanes.t is None
    short = track(0, 0, 0, 0, t_end=0.0)  # one sample: no motion to speak of
    assert pet(short, track(0, 0, 0, 1)).value == math.inf


def test_the_candidate_search_drops_no_touching_pose_and_step():
    """The pruned search for (pose, step) pairs that touch (bounds of whole tracks,
    of runs, then of each pair, then the pose's separating axes) gives the least gap
    of every pair that all (pose, step) pairs give, on random tracks around one
    another, both ways round."""
    from trajeval_viz.safety.encroachment import _candidates, _flat, _pair_contacts

    rng = np.random.default_rng(7)
    for _ in range(20):
        ego = track(*rng.uniform(-20, 0, 2), rng.uniform(-np.pi, np.pi), rng.uniform(0, 12),
                    t_end=4, turn=rng.uniform(-0.4, 0.4))  # fmt: skip
        others = [
            track(*rng.uniform(-15, 15, 2), rng.uniform(-np.pi, np.pi), rng.uniform(0, 12),
                  t_end=rng.uniform(1, 4), turn=rng.uniform(-0.4, 0.4),
                  length=rng.uniform(0.5, 12), width=rng.uniform(0.5, 3))
            for _ in range(6)
        ]  # fmt: skip
        fl = _flat([ego, *others])
        n = len(others) + 1
        a = np.concatenate([np.zeros(n - 1, dtype=int), np.arange(1, n)])
        b = np.concatenate([np.arange(1, n), np.zeros(n - 1, dtype=int)])
        i, j, d = _candidates(fl, a, b)
        pruned = _pair_contacts(fl.poses, fl.moves, i, j, d, a.size)[0]
        i, j = np.meshgrid(np.arange(fl.poses.t.size), np.arange(fl.moves.st.t.size))
        i, j = i.ravel(), j.ravel()
        for d in range(a.size):  # every pose of a[d] against every move of b[d]
            k = (fl.poses.pair[i] == a[d]) & (fl.moves.pair[j] == b[d])
            every = _pair_contacts(fl.poses, fl.moves, i[k], j[k], np.zeros(k.sum(), int), 1)
            assert pruned[d] == every[0][0]


def test_a_pairs_pet_depends_on_that_pair_only():
    """An opponent's gap in its samples (2 s, more than ``MAX_GAP_STEPS`` of its
    0.1 s steps: no motion across it) stays a gap when a third agent sampled once a
    second joins the batch; the pair's PET is the same with and without it, and
    in every batch order (it was taken over the usual step of all opponents)."""
    from trajeval_viz.safety.encroachment import pet_many, pet_pairs

    ego = track(-30, 0, 0, 5)  # along y = 0, at x = 0 at t = 6 s
    crossing = track(0, -12, math.pi / 2, 4)  # across the ego's path about t = 3 s
    keep = (crossing.t < 2.0) | (crossing.t > 4.0)  # no samples near the crossing
    gappy = Track(*(v[keep] for v in (crossing.t, crossing.x, crossing.y, crossing.heading,
                                     crossing.speed)), crossing.length, crossing.width)  # fmt: skip
    coarse = track(40, 40, 0, 1, dt=1.0, t_end=200.0)  # far away, sampled once a second
    alone = pet_many(ego, [gappy])[0]
    assert alone.value == math.inf  # no motion across the gap
    assert pet_many(ego, [gappy, coarse])[0] == alone
    assert pet_many(ego, [coarse, gappy])[1] == alone
    both = pet_pairs([coarse, ego, gappy], np.array([1, 1, 0]), np.array([2, 0, 2]))
    assert both[0] == alone


def test_one_batch_of_all_pairs_gives_each_pairs_own_pet():
    """pet_pairs over every ordered pair of random tracks crossing, following and
    overlapping one another (of 0.1 s and 0.25 s steps, one with a gap) gives what
    each pair gives alone, value, time and who came first."""
    from trajeval_viz.safety.encroachment import pet_pairs

    rng = np.random.default_rng(11)
    tracks = [
        track(*rng.uniform(-8, 8, 2), rng.uniform(-np.pi, np.pi), rng.uniform(0, 10),
              t_end=rng.uniform(2, 6), dt=rng.choice([0.1, 0.25]), turn=rng.uniform(-0.4, 0.4),
              length=rng.uniform(1, 8), width=rng.uniform(1, 3))
        for _ in range(9)
    ]  # fmt: skip
    one = tracks[0]
    keep = (one.t < 1.0) | (one.t > 1.6)  # a gap in the first track
    tracks[0] = Track(*(v[keep] for v in (one.t, one.x, one.y, one.heading, one.speed)),
                      one.length, one.width)  # fmt: skip
    first, second = (v.ravel() for v in np.meshgrid(np.arange(9), np.arange(9), indexing="ij"))
    off = first != second
    got = pet_pairs(tracks, first[off], second[off])
    alone = [pet(tracks[a], tracks[b]) for a, b in zip(first[off], second[off], strict=True)]
    assert got == alone
    assert sum(math.isfinite(p.value) for p in got) >= 10  # the tracks do meet
    assert any(p.value < 0 for p in got)  # some overlap at one time


def test_occupancy_reach_filter_drops_no_touching_step():
    """_occupancy (only the point-steps within a box's reach of a step) gives the
    arrival and departure times of every (point, step) pair computed whole."""
    from trajeval_viz.safety.encroachment import _occupancy, _steps
    from trajeval_viz.safety.surrogate import relative_contact

    rng = np.random.default_rng(7)
    covered = 0
    for seed in range(20):
        tr = track(
            *rng.uniform(-20, 20, 2), rng.uniform(-math.pi, math.pi), rng.uniform(0, 15),
            t_end=5.0, turn=rng.uniform(-0.5, 0.5),
            length=rng.uniform(1, 12), width=rng.uniform(1, 3),
        )  # fmt: skip
        st = _steps(tr)
        # points anywhere, and points near the track (some covered, some just outside)
        near = rng.integers(0, tr.t.size, 200)
        px = np.concatenate((rng.uniform(-60, 60, 200), tr.x[near] + rng.normal(0, 3, 200)))
        py = np.concatenate((rng.uniform(-60, 60, 200), tr.y[near] + rng.normal(0, 3, 200)))
        s_in, s_out = relative_contact(
            st.x - px[:, None], st.y - py[:, None], st.vx, st.vy, 0.0, 0.0, 0.0,
            st.heading, tr.length, tr.width,
        )  # fmt: skip
        lo, hi = st.t + np.maximum(s_in, 0.0), st.t + np.minimum(s_out, st.dt)
        touch = lo <= hi
        arrive, depart = _occupancy(px, py, tr, st)
        assert np.array_equal(arrive, np.where(touch, lo, np.inf).min(axis=1)), seed
        assert np.array_equal(depart, np.where(touch, hi, -np.inf).max(axis=1)), seed
        covered += int(np.isfinite(arrive).sum())
    assert covered > 1000  # the comparison covers points the box reaches

"""2-D TTC and DRAC of two oriented boxes against a brute-force reference.

The reference steps time finely and tests the exact overlap of the two boxes as
shapely polygons (touching counts), then bisects the first step that overlaps;
nothing of the library's separating-axis algebra is used.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import trajeval_viz as tv

Pair = tuple[float, ...]  # x1, y1, h1, v1, l1, w1, x2, y2, h2, v2, l2, w2


def polygons(x, y, h, v, length, width, t: np.ndarray):
    """The box at each time of ``t`` (constant velocity), as shapely polygons."""
    cx, cy = x + v * math.cos(h) * t, y + v * math.sin(h) * t
    u = np.array([math.cos(h), math.sin(h)])
    p = np.array([-math.sin(h), math.cos(h)])
    corners = np.array([(a, b) for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))], float)
    offs = corners[:, :1] * u * length / 2 + corners[:, 1:] * p * width / 2  # (4, 2)
    ring = np.stack([cx, cy], -1)[:, None, :] + offs[None]
    return shapely.polygons(ring)


def brute_ttc(pair: Pair, horizon: float = 40.0, steps: int = 40_001) -> float:
    """First time in [0, horizon] the boxes overlap or touch, by stepping and bisection."""
    t = np.linspace(0.0, horizon, steps)
    hit = shapely.intersects(polygons(*pair[:6], t), polygons(*pair[6:], t))
    if not hit.any():
        return math.inf
    k = int(np.argmax(hit))
    if k == 0:
        return 0.0
    lo, hi = t[k - 1], t[k]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        a, b = polygons(*pair[:6], np.array([mid])), polygons(*pair[6:], np.array([mid]))
        if shapely.intersects(a, b)[0]:
            hi = mid
        else:
            lo = mid
    return hi


def distance_at(pair: Pair, t: float) -> float:
    a, b = polygons(*pair[:6], np.array([t])), polygons(*pair[6:], np.array([t]))
    return float(shapely.distance(a, b)[0])


def call(f, pair: Pair) -> float:
    return float(f(*pair))


ADVERSARIAL = {  # name: (pair, expected TTC)
    # B slides along A's top edge, exactly touching it: contact when the x extents meet
    "grazing": ((0, 0, 0, 0, 4, 2, -10, 2, 0, 2, 4, 2), 3.0),
    "parallel, same speed": ((0, 0, 0, 10, 4, 2, 10, 0, 0, 10, 4, 2), math.inf),
    "parallel, follower faster": ((0, 0, 0, 15, 4, 2, 20, 0, 0, 10, 4, 2), 16 / 5),
    "parallel lanes": ((0, 0, 0, 15, 4, 2, 20, 2.5, 0, 10, 4, 2), math.inf),
    "head-on": ((0, 0, 0, 10, 4, 2, 54, 0, math.pi, 15, 4, 2), 2.0),
    "one standing": ((0, 0, 0, 10, 4, 2, 34, 0, 1.0, 0, 4, 2), None),
    "both standing apart": ((0, 0, 0, 0, 4, 2, 10, 0, 0, 0, 4, 2), math.inf),
    "overlapping now": ((0, 0, 0, 5, 4, 2, 1, 0.5, 2.0, 5, 4, 2), 0.0),
    "touching now": ((0, 0, 0, 0, 4, 2, 4, 0, 0, 3, 4, 2), 0.0),
    "rotated 90 degrees": ((0, 0, 0, 10, 4, 2, 30, -20, math.pi / 2, 10, 4, 2), None),
    "diverging": ((0, 0, 0, -5, 4, 2, 10, 0, 0, 5, 4, 2), math.inf),
    "corner first": ((0, 0, math.pi / 4, 0, 4, 2, 10, 0, math.pi, 3, 4, 2), None),
    "points": ((0, 0, 0, 1, 0, 0, 5, 0, 0, 0, 0, 0), 5.0),
}


@pytest.mark.parametrize("name", ADVERSARIAL)
def test_ttc_of_adversarial_pairs_matches_the_brute_force(name):
    pair, expected = ADVERSARIAL[name]
    got = call(tv.ttc, pair)
    ref = brute_ttc(pair)
    if expected is not None:
        assert got == pytest.approx(expected, abs=1e-9)
    assert got == pytest.approx(ref, abs=1e-8) or (math.isinf(got) and math.isinf(ref))


def test_ttc_of_random_pairs_matches_the_brute_force():
    rng = np.random.default_rng(7)
    finite = 0
    for i in range(300):
        pair = [
            *rng.uniform(-20, 20, 2),
            rng.uniform(-np.pi, np.pi),
            rng.uniform(0, 15),
            *rng.uniform(0.5, 6, 2),
            *rng.uniform(-20, 20, 2),
            rng.uniform(-np.pi, np.pi),
            rng.uniform(0, 15),
            *rng.uniform(0.5, 6, 2),
        ]
        if i % 2:  # aim the second box at the first, give or take 0.3 rad
            pair[8] = math.atan2(pair[1] - pair[7], pair[0] - pair[6]) + rng.normal(0, 0.3)
        pair = tuple(pair)
        got, ref = call(tv.ttc, pair), brute_ttc(pair, steps=8001)
        if math.isinf(ref) and not math.isinf(got):
            # a contact shorter than the reference's step: it must be a true touch
            assert got > 0 and distance_at(pair, got) < 1e-7, pair
            continue
        assert got == pytest.approx(ref, abs=1e-7) or (math.isinf(got) and math.isinf(ref)), pair
        if math.isfinite(got) and got > 0:
            finite += 1
            assert distance_at(pair, got) < 1e-7
            assert distance_at(pair, got - 1e-4) > 0
    assert finite > 40  # the sample holds enough real contacts to mean something


def test_ttc_broadcasts_and_propagates_nan():
    x2 = np.array([[10.0], [20.0], [np.nan]])
    v1 = np.array([0.0, 5.0, 10.0])
    out = tv.ttc(0, 0, 0, v1, 4, 2, x2, 0, 0, 0, 4, 2)
    assert out.shape == (3, 3)
    assert np.isinf(out[0, 0]) and out[0, 1] == pytest.approx(6 / 5) and out[1, 2] == 1.6
    assert np.isnan(out[2]).all()


def test_drac_is_the_relative_speed_over_twice_ttc():
    # follower 15 m/s, leader 10 m/s, 16 m bumper gap: dv = 5, TTC = 3.2 s, d = 16 m
    follow = (0, 0, 0, 15, 4, 2, 20, 0, 0, 10, 4, 2)
    assert call(tv.drac, follow) == pytest.approx(5**2 / (2 * 16))
    assert call(tv.drac, ADVERSARIAL["overlapping now"][0]) == math.inf
    assert call(tv.drac, ADVERSARIAL["parallel lanes"][0]) == 0.0
    assert call(tv.drac, ADVERSARIAL["both standing apart"][0]) == 0.0
    # a standing obstacle: the ego's own braking distance to it
    wall = (0, 0, 0, 10, 4, 2, 34, 0, 0, 0, 4, 2)
    assert call(tv.drac, wall) == pytest.approx(100 / (2 * 30))


finite = st.floats(-50, 50, allow_nan=False)
box = st.tuples(
    finite,
    finite,
    st.floats(-4, 4),
    st.floats(0, 20),
    st.floats(0.5, 6),
    st.floats(0.5, 3),
)


@settings(max_examples=300, deadline=None)
@given(box, box)
def test_ttc_is_symmetric(a, b):
    assert call(tv.ttc, (*a, *b)) == pytest.approx(call(tv.ttc, (*b, *a)), rel=1e-9, abs=1e-9)


@settings(max_examples=300, deadline=None)
@given(box, box, finite, finite, st.floats(-math.pi, math.pi))
def test_ttc_is_invariant_under_a_rigid_motion(a, b, ox, oy, phi):
    def moved(s):
        x, y, h, v, length, width = s
        c, sn = math.cos(phi), math.sin(phi)
        return (c * x - sn * y + ox, sn * x + c * y + oy, h + phi, v, length, width)

    before, after = call(tv.ttc, (*a, *b)), call(tv.ttc, (*moved(a), *moved(b)))
    if math.isinf(before):  # a grazing miss may become a touch under rounding: compare gaps
        assert math.isinf(after) or distance_at((*a, *b), after) < 1e-6
    elif math.isinf(after):  # and a touch (boxes edge to edge) a grazing miss
        assert distance_at((*moved(a), *moved(b)), before) < 1e-6
    else:
        assert after == pytest.approx(before, rel=1e-6, abs=1e-6)


@settings(max_examples=300, deadline=None)
@given(box, box, st.floats(0, 1))
def test_ttc_counts_down_as_the_boxes_move(a, b, frac):
    t = call(tv.ttc, (*a, *b))
    if not math.isfinite(t) or t > 100:
        return
    s = frac * t  # both boxes advanced by s seconds: the contact is s nearer

    def advance(v):
        x, y, h, sp, length, width = v
        return (x + sp * math.cos(h) * s, y + sp * math.sin(h) * s, h, sp, length, width)

    assert call(tv.ttc, (*advance(a), *advance(b))) == pytest.approx(t - s, abs=1e-6 * (1 + t))

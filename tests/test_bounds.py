"""The separating-axis bounds on Int, and the pruned maximum that relies on them."""

import math

import numpy as np
import pytest
from cases import ELLIPSES as ellipses
from cases import PINNED, SEPARATED_PAIRS, generate
from hypothesis import given

import trajeval_viz as tv
from trajeval_viz.safety.bounds import (
    circle_gap,
    gap_lower_bound,
    interaction_upper_bound,
    refined_upper_bound,
)
from trajeval_viz.safety.interaction import max_interaction
from trajeval_viz.safety.paper import radial_gap

CASES = generate()
_batch = tv.Ellipse.concatenate


def test_gap_bound_is_below_the_exact_gap_on_the_generated_cases():
    e1, e2 = _batch([c.e1 for c in CASES]), _batch([c.e2 for c in CASES])
    exact = tv.interaction(e1, e2, method="exact")
    bound = gap_lower_bound(e1, e2)
    assert np.all(bound <= exact.distance + 1e-9)
    assert not np.any(exact.overlap & (bound > 0))  # a positive bound proves separation
    # the bound is a real one: it proves most clearly separated cases
    apart = exact.distance > 0.5
    assert np.mean(bound[apart] > 0) > 0.9


@pytest.mark.parametrize("method", tv.METHODS)
def test_upper_bound_holds_for_every_method(method):
    pairs = [(c.e1, c.e2) for c in CASES]
    rng = np.random.default_rng(0)
    for _ in range(2000):  # car-like zones, overlapping about half the time
        a = tv.Ellipse(0, 0, rng.uniform(2, 25), rng.uniform(0.9, 1.6), rng.uniform(-4, 4))
        r, phi = rng.uniform(0, 30), rng.uniform(-4, 4)
        b = tv.Ellipse(r * math.cos(phi), r * math.sin(phi), rng.uniform(2, 25), 1.4, phi)
        pairs.append((a, b))
    e1, e2 = _batch([p[0] for p in pairs]), _batch([p[1] for p in pairs])
    value = tv.interaction(e1, e2, method=method).value
    bound = interaction_upper_bound(e1, e2)
    assert np.all(value <= bound + 1e-9 * (1 + np.abs(bound)))
    assert np.mean(value > 0) > 0.2 and np.mean(value < 0) > 0.2


@given(ellipses, ellipses)
def test_bounds_hold_for_any_pair(a, b):
    """Both sides are computed from the same coordinates, each rounded by a few eps
    R (R the largest coordinate or semi-axis): a gap by ~2 eps R, an area by the two
    perimeters P1 + P2 times that (see test_exact._tolerances: 64 eps for margin)."""
    from test_exact import _tolerances

    e1, e2 = tv.Ellipse(*a), tv.Ellipse(*b)
    gap_tol, area_tol, _ = _tolerances(a, b)
    exact = tv.interaction(e1, e2, method="exact")
    assert gap_lower_bound(e1, e2) <= exact.distance + gap_tol
    bound = interaction_upper_bound(e1, e2)
    for method in tv.METHODS:
        res = exact if method == "exact" else tv.interaction(e1, e2, method=method)
        assert res.value <= bound + (area_tol if res.overlap else gap_tol)


@pytest.mark.parametrize("samples", [16, 64, 129])
@PINNED
@given(SEPARATED_PAIRS)
def test_published_gap_respects_the_pruning_bounds(samples, pair):
    """N_v and N_o are boundary points, so the published D is at least the true gap,
    and Int = -D stays below every bound max_interaction prunes with; the gap of
    pairs proven separated (radial_gap) is the one interaction() returns."""
    e1, e2 = _batch([tv.Ellipse(*pair[0])]), _batch([tv.Ellipse(*pair[1])])
    exact = tv.interaction(e1, e2, method="exact")
    tol = 1e-12 * (1 + max(abs(v) for v in pair[0] + pair[1]))  # rounding of coordinates
    for method in ("paper", "paper-literal"):
        res = tv.interaction(e1, e2, samples, method)
        assert not res.overlap[0]
        assert res.distance[0] >= exact.distance[0] - tol
        assert res.value[0] <= interaction_upper_bound(e1, e2)[0] + tol
        assert res.value[0] <= refined_upper_bound(e1, e2)[0] + tol
        assert circle_gap(e1, e2)[0] <= 0 or res.value[0] <= -circle_gap(e1, e2)[0] + tol
        assert radial_gap(e1, e2, samples)[0][0] == res.distance[0]


def _passing_tracks(rng: np.random.Generator, groups: int, steps: int):
    """An ego zone driving past a crossing opponent, one group per run: some runs
    collide (Int > 0 somewhere), others pass at a distance, a few never get near."""
    t = np.arange(steps) * 0.1
    ego, opp, group = [], [], []
    for g in range(groups):
        v = rng.uniform(0, 12)
        late = rng.uniform(-3, 3)
        ego.append(tv.safety_zone(-20 + v * t, 0 * t, 0 * t, np.full(steps, v), 4.5, 1.8))
        y = -30 + 8 * (t - late)
        opp.append(
            tv.safety_zone(rng.uniform(-5, 25) + 0 * t, y, np.pi / 2 + 0 * t, 8 + 0 * t, 4.5, 1.8)
        )
        group.append(np.full(steps, g))
    return _batch(ego), _batch(opp), np.concatenate(group)


@pytest.mark.parametrize("method", tv.METHODS)
def test_pruned_maximum_equals_the_maximum_of_every_pair(method):
    rng = np.random.default_rng(1)
    ego, opp, group = _passing_tracks(rng, 60, 80)
    order = rng.permutation(group.size)  # groups need not be contiguous
    ego, opp, group = ego[order], opp[order], group[order]
    groups = 62  # the last two are empty
    expected = np.full(groups, -np.inf)
    np.maximum.at(expected, group, tv.interaction(ego, opp, 64, method).value)
    got = max_interaction(ego, opp, group, groups, 64, method)
    assert np.sum(expected > 0) >= 10 and np.sum(np.isfinite(expected) & (expected < 0)) >= 10
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    assert np.all(got[-2:] == -np.inf)


def test_pruned_maximum_of_nothing():
    empty = tv.Ellipse(np.zeros(0), np.zeros(0), np.ones(0), np.ones(0))
    assert np.all(max_interaction(empty, empty, np.zeros(0, int), 3) == -np.inf)


def test_pruned_maximum_rejects_bad_groups():
    e = tv.Ellipse(np.zeros(3), np.zeros(3), np.ones(3), np.ones(3))
    with pytest.raises(ValueError, match=r"integers in \[0, 2\)"):
        max_interaction(e, e, np.array([0, 1, 2]), 2)
    with pytest.raises(ValueError, match="one length"):
        max_interaction(e, e, np.array([0, 1]), 2)
    with pytest.raises(ValueError, match="at_least"):
        max_interaction(e, e, np.array([0, 1, 1]), 2, at_least=np.zeros(3))

"""The paper's sampled algorithm: equal to a plain transcription, and its known failures."""

import math

import numpy as np
import pytest
from cases import PINNED, SEPARATED_PAIRS, generate
from hypothesis import given
from reference import (
    argsort_polygon,
    paper_gap_alternatives,
    paper_polygon,
    paper_transcription,
)

import trajeval_viz as tv
from trajeval_viz.safety.paper import _Frames, _inside_polygon, _sample_basis, _sample_levels


def _random_pairs(n: int, seed: int):
    rng = np.random.default_rng(seed)

    def zone():
        return tv.safety_zone(
            rng.uniform(-8, 8, n),
            rng.uniform(-8, 8, n),
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(0, 15, n),
            4.5,
            1.8,
            ttc_th=rng.uniform(0.5, 3.0),
            d_safe=0.3,
        )

    ego, opp = zone(), zone()
    return ego, opp


@pytest.mark.parametrize("literal", [False, True])
@pytest.mark.parametrize("samples", [16, 64, 129])
def test_matches_plain_transcription(samples, literal):
    ego, opp = _random_pairs(300, seed=samples)
    method = "paper-literal" if literal else "paper"
    res = tv.interaction(ego, opp, samples=samples, method=method)
    for i in range(300):
        overlap, area, dist = paper_transcription(ego[i], opp[i], samples, literal)
        assert bool(res.overlap[i]) == overlap
        assert res.area[i] == pytest.approx(area, rel=1e-12, abs=1e-12)
        assert res.distance[i] == pytest.approx(dist, rel=1e-12, abs=1e-12)


def test_literal_test_misses_ego_inside_opponent():
    ego = tv.Ellipse(0.0, 0.0, 2.0, 1.0)
    opp = tv.Ellipse(0.0, 0.0, 30.0, 2.0)
    literal = tv.interaction(ego, opp, method="paper-literal")
    corrected = tv.interaction(ego, opp, method="paper")
    exact = tv.interaction(ego, opp, method="exact")
    assert not literal.overlap and literal.value < 0
    assert corrected.overlap and exact.overlap
    assert exact.area == pytest.approx(np.pi * 2.0)
    assert corrected.area == pytest.approx(exact.area, rel=0.01)


@pytest.mark.parametrize("samples", [16, 64, 129])
@PINNED
@given(SEPARATED_PAIRS)
def test_published_gap_matches_the_equations(samples, pair):
    """On separated pairs, D, N_v and N_o are the published ones; where an argmin is
    tied up to rounding (mirror-symmetric pairs) D is one of the tied choices'."""
    ego, opp = tv.Ellipse(*pair[0]), tv.Ellipse(*pair[1])
    expected = paper_gap_alternatives(ego, opp, samples)
    for method in ("paper", "paper-literal"):
        res = tv.interaction(ego, opp, samples=samples, method=method)
        assert not res.overlap
        d = float(res.distance)
        assert min(abs(d - e) for e in expected) <= 1e-12 * max(1.0, d)
        assert float(ego.level(res.n_v)) == pytest.approx(1.0, abs=1e-12)
        assert float(opp.level(res.n_o)) == pytest.approx(1.0, abs=1e-12)
        assert math.hypot(*(res.n_v - res.n_o)) == pytest.approx(d, rel=1e-14)


def test_sample_at_the_other_centre_is_skipped():
    """The published test misses this pair (no opponent sample inside the small ego
    zone) and ego sample 0 sits on the opponent's centre, where the radial
    projection is undefined: that sample is left out of the argmin for N_o."""
    ego, opp = tv.Ellipse(0.0, 0.0, 1.0, 1.0), tv.Ellipse(1.0, 0.0, 30.0, 20.0)
    for samples in (16, 64):
        res = tv.interaction(ego, opp, samples=samples, method="paper-literal")
        assert not res.overlap and np.all(np.isfinite(res.n_o))
        overlap, _, dist = paper_transcription(ego, opp, samples, literal=True)
        assert not overlap and float(res.distance) == pytest.approx(dist, rel=1e-12)
        assert float(opp.level(res.n_o)) == pytest.approx(1.0, abs=1e-12)


def test_published_gap_of_long_ellipses_side_by_side():
    """Parallel 40 m x 1 m zones 2.5 m apart across, 30 m along: the true gap (0.65 m)
    is between the flanks. Each zone's sample nearest its radial projection onto the
    other is on the other's flank, near the middle (the ray from the other's centre
    is nearly square to it), so N_v, N_o lie near the two centres, about 30 m apart,
    at every N: the published D does not converge to the gap."""
    ego = tv.Ellipse(0.0, 0.0, 40.0, 1.0)
    opp = tv.Ellipse(30.0, 2.5, 40.0, 1.0)
    exact = tv.interaction(ego, opp, method="exact")
    assert exact.distance == pytest.approx(0.6459, abs=1e-4)
    for samples in (64, 1024, 4096):
        paper = tv.interaction(ego, opp, samples=samples, method="paper")
        assert not paper.overlap
        assert 29 < float(paper.distance) < 31
        assert abs(paper.n_v[0]) < 1 and abs(paper.n_o[0] - 30) < 1


def _identity_cases():
    """Overlapping (and some separated) pairs: the generated cases (slivers,
    near-touching, nested, coincident centres, identical, 40:1) and random car zones."""
    cases = generate()
    e1 = [c.e1 for c in cases] + [c.e2 for c in cases]
    e2 = [c.e2 for c in cases] + [c.e1 for c in cases]
    ego, opp = _random_pairs(400, seed=5)
    return tv.Ellipse.concatenate(e1 + [ego]), tv.Ellipse.concatenate(e2 + [opp])


@pytest.mark.parametrize("samples", [16, 64, 129])
def test_merged_polygon_is_the_sorted_polygon(samples):
    """The arc merge gives the full sort's polygon: the same vertices in the same
    order (from the smallest atan2 angle) and the same area, for the same masks."""
    ego, opp = _identity_cases()
    basis = _sample_basis(samples)
    inside = _sample_levels(_Frames.of(ego, opp).m, basis) <= 1
    opp_in, ego_in = inside[: ego.shape[0]], inside[ego.shape[0] :]
    area, poly, count = _inside_polygon(ego, opp, ego_in, opp_in, basis)
    pts = np.concatenate((ego.boundary(samples), opp.boundary(samples)), axis=1)
    ref_area, ref_poly, ref_count = argsort_polygon(pts, np.concatenate((ego_in, opp_in), 1))
    assert np.sum(count >= 3) > 150 and np.any(count >= samples)  # overlaps, nested pairs
    np.testing.assert_array_equal(count, ref_count)
    np.testing.assert_allclose(area, ref_area, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(poly, ref_poly, rtol=0, atol=1e-12)


def test_merged_polygon_of_arbitrary_masks():
    """Masks no overlap produces (samples far from the other ellipse, so not in cyclic
    order around the centroid) take the full sort; the result is still the sorted one."""
    rng = np.random.default_rng(2)
    ego = tv.Ellipse(
        rng.uniform(-5, 5, 50), 0.0, rng.uniform(1, 9, 50), 1.0, rng.uniform(-3, 3, 50)
    )
    opp = tv.Ellipse(
        30.0, rng.uniform(-5, 5, 50), 2.0, rng.uniform(1, 9, 50), rng.uniform(-3, 3, 50)
    )
    ego_in, opp_in = rng.random((50, 16)) < 0.4, rng.random((50, 16)) < 0.4
    basis = _sample_basis(16)
    area, poly, count = _inside_polygon(ego, opp, ego_in, opp_in, basis)
    pts = np.concatenate((ego.boundary(16), opp.boundary(16)), axis=1)
    ref_area, ref_poly, ref_count = argsort_polygon(pts, np.concatenate((ego_in, opp_in), 1))
    np.testing.assert_array_equal(count, ref_count)
    np.testing.assert_allclose(area, ref_area, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(poly, ref_poly, rtol=0, atol=1e-12)


@pytest.mark.parametrize("samples", [16, 64])
def test_polygon_is_the_transcription_polygon(samples):
    ego, opp = _random_pairs(200, seed=samples + 1)
    res = tv.interaction(ego, opp, samples=samples, method="paper")
    for i in np.flatnonzero(res.overlap):
        expected = np.array(paper_polygon(ego[i], opp[i], samples)).reshape(-1, 2)
        np.testing.assert_allclose(res.polygon(int(i)), expected, rtol=0, atol=1e-12)


def test_polygon_is_ccw_and_area_is_its_shoelace():
    ego = tv.Ellipse(0.0, 0.0, 5.0, 2.0, 0.2)
    opp = tv.Ellipse(3.0, 1.0, 4.0, 1.5, 1.1)
    res = tv.interaction(ego, opp, method="paper")
    poly = res.polygon()
    x, y = poly[:, 0], poly[:, 1]
    shoelace = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert shoelace > 0
    assert shoelace == pytest.approx(float(res.area), rel=1e-12)
    exact = tv.interaction(ego, opp, method="exact")
    assert len(exact.polygon()) > 3

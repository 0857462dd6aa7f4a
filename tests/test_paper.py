"""The paper's sampled algorithm: equal to a plain transcription, and its known failures."""

import numpy as np
import pytest
from reference import paper_transcription

import trajeval_viz as tv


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


def test_radial_gap_overestimates_long_ellipses():
    """Side by side long ellipses offset along their axis: the true gap is across
    the flanks, the radial projection runs along the offset centre line."""
    ego = tv.Ellipse(0.0, 0.0, 40.0, 1.0)
    opp = tv.Ellipse(30.0, 2.5, 40.0, 1.0)
    paper = tv.interaction(ego, opp, samples=4096, method="paper")
    exact = tv.interaction(ego, opp, method="exact")
    assert not paper.overlap and not exact.overlap
    assert exact.distance < 1.0 and paper.distance > 2 * exact.distance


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

"""Two identical zones (one agent on top of another, a duplicated track) overlap
completely, by every method. Found by the hypothesis dev profile: the paper method's
boundary samples lie on the other ellipse's boundary, and rounding put some of them
at a level just above 1, outside, so a few percent of identical pairs got area 0."""

import math

import numpy as np
import pytest

import trajeval_viz as tv


@pytest.mark.parametrize("samples", [16, 64, 129])
@pytest.mark.parametrize("circle", [True, False], ids=["circles", "ellipses"])
def test_identical_zones_overlap_by_their_whole_sampled_area(samples, circle):
    """The N samples of an ellipse at equal parameter steps are the affine image of a
    regular N-gon in the unit circle, of area (N/2) sin(2 pi / N) rx ry: the paper's
    polygon of two identical ellipses. The exact area is pi rx ry."""
    rng = np.random.default_rng(11)
    rx = rng.uniform(0.5, 20.0, 400)
    ry = rx if circle else rx / rng.uniform(1.0, 40.0, 400)
    e = tv.Ellipse(
        rng.uniform(-50, 50, 400),
        rng.uniform(-50, 50, 400),
        rx,
        ry,
        rng.uniform(-math.pi, math.pi, 400),
    )
    polygon = samples / 2 * math.sin(2 * math.pi / samples) * rx * ry
    for method in ("paper", "paper-literal"):
        res = tv.interaction(e, e, samples, method)
        assert res.overlap.all()
        # shoelace over 2N points of magnitude ~70 m: rounding ~1e-13 of the area
        np.testing.assert_allclose(res.area, polygon, rtol=1e-9)
        np.testing.assert_array_equal(res.value, res.area)
    exact = tv.interaction(e, e, method="exact")
    np.testing.assert_allclose(exact.area, np.pi * rx * ry, rtol=1e-12)

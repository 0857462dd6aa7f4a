import numpy as np
import pytest

import trajeval_viz as tv


def test_safety_zone_is_equation_one():
    z = tv.safety_zone(1.0, 2.0, 0.5, np.array([0.0, 10.0]), 4.5, 1.8, ttc_th=1.5, d_safe=0.4)
    np.testing.assert_allclose(z.rx, [2.25, 2.25 + 15.0])
    np.testing.assert_allclose(z.ry, [0.9 + 0.4] * 2)
    np.testing.assert_allclose(z.theta, 0.5)
    assert z.shape == (2,)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(speed=-1.0), "speed"),
        (dict(length=0.0), "length"),
        (dict(width=-1.0), "width"),
        (dict(ttc_th=-0.1), "ttc_th"),
        (dict(d_safe=-0.1), "d_safe"),
    ],
)
def test_safety_zone_rejects_bad_values(kwargs, message):
    args = dict(x=0.0, y=0.0, heading=0.0, speed=1.0, length=4.5, width=1.8) | kwargs
    with pytest.raises(ValueError, match=message):
        tv.safety_zone(**args)


def test_ellipse_rejects_nan_and_bad_axes_with_index():
    with pytest.raises(ValueError, match=r"cx is not finite at index \(1,\)"):
        tv.Ellipse([0.0, np.nan], 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"ry must be > 0"):
        tv.Ellipse(0.0, 0.0, 1.0, [1.0, 0.0])
    with pytest.raises(ValueError, match="do not broadcast"):
        tv.Ellipse([0.0, 1.0], [0.0, 1.0, 2.0], 1.0, 1.0)


def test_interaction_rejects_bad_arguments():
    e = tv.Ellipse(0.0, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="method must be one of"):
        tv.interaction(e, e, method="fast")
    with pytest.raises(ValueError, match="samples"):
        tv.interaction(e, e, samples=2)


def test_contains_and_boundary():
    e = tv.Ellipse(1.0, -1.0, 3.0, 1.0, np.pi / 2)
    pts = e.boundary(16)
    np.testing.assert_allclose(e.level(pts, expand=False), 1.0)
    assert e.contains([1.0, 1.5]) and not e.contains([2.5, -1.0])

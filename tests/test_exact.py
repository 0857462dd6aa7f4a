"""Exact overlap, area and gap against independent references and closed forms."""

import math

import numpy as np
import pytest
from cases import ELLIPSES as ellipses
from cases import generate
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import reference_area, reference_gap

import trajeval_viz as tv

CASES = generate()


@pytest.fixture(scope="module")
def batch():
    """All generated cases evaluated in one batch, as the library is meant to be used."""
    e1 = tv.Ellipse.concatenate([c.e1 for c in CASES])
    e2 = tv.Ellipse.concatenate([c.e2 for c in CASES])
    return tv.interaction(e1, e2, method="exact")


@pytest.mark.parametrize("index", range(len(CASES)), ids=[c.name for c in CASES])
def test_generated_case_matches_reference(batch, index):
    case = CASES[index]
    ref_area = reference_area(case.e1, case.e2)
    if case.overlap is not None:
        assert bool(batch.overlap[index]) == case.overlap
    if batch.overlap[index]:
        assert ref_area > 0 or case.overlap  # the reference agrees there is an overlap
        assert batch.area[index] == pytest.approx(ref_area, rel=1e-9, abs=1e-12)
        assert batch.distance[index] == 0
        assert batch.value[index] == batch.area[index]
    else:
        assert ref_area == 0.0
        ref_gap = reference_gap(case.e1, case.e2)[0] if case.gap is None else case.gap
        assert batch.distance[index] == pytest.approx(ref_gap, abs=1e-9)
        assert batch.value[index] == -batch.distance[index]
        # the closest points lie on their ellipses and are the gap apart
        n_v, n_o = batch.n_v[index], batch.n_o[index]
        assert case.e1.level(n_v) == pytest.approx(1.0, abs=1e-9)
        assert case.e2.level(n_o) == pytest.approx(1.0, abs=1e-9)
        assert np.hypot(*(n_o - n_v)) == pytest.approx(batch.distance[index], abs=1e-9)


def lens_area(r1: float, r2: float, d: float) -> float:
    """Closed-form circle-circle intersection area."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = r1**2 * math.acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
    a2 = r2**2 * math.acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2))
    tri = 0.5 * math.sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2))
    return a1 + a2 - tri


@pytest.mark.parametrize("method", ["exact"])
def test_circle_lens_closed_form(method):
    rng = np.random.default_rng(3)
    r1, r2 = rng.uniform(0.5, 5, 500), rng.uniform(0.5, 5, 500)
    d = rng.uniform(0.0, 1.0, 500) * (r1 + r2) * 1.1
    ang = rng.uniform(-np.pi, np.pi, 500)
    res = tv.interaction(
        tv.Ellipse(0, 0, r1, r1, rng.uniform(-3, 3, 500)),
        tv.Ellipse(d * np.cos(ang), d * np.sin(ang), r2, r2, 0.0),
        method=method,
    )
    expected = np.array([lens_area(a, b, c) for a, b, c in zip(r1, r2, d, strict=True)])
    np.testing.assert_allclose(res.area, expected, rtol=1e-9, atol=1e-12)
    gap = np.maximum(d - r1 - r2, 0)
    np.testing.assert_allclose(res.distance, gap, atol=1e-9)
    assert (res.overlap == (d <= r1 + r2)).all()


def test_concentric_circles_and_identical():
    res = tv.interaction(
        tv.Ellipse(1, 2, [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]),
        tv.Ellipse(1, 2, 2.0, 2.0),
        method="exact",
    )
    np.testing.assert_allclose(res.area, np.pi * np.array([1.0, 4.0, 4.0]), rtol=1e-12)
    assert res.overlap.all()
    e = tv.Ellipse(3.0, -1.0, 25.0, 1.4, 0.7)
    same = tv.interaction(e, e, method="exact")
    assert same.area == pytest.approx(np.pi * 25.0 * 1.4, rel=1e-12)


def test_aligned_ellipses_closed_form():
    """Two axis-aligned ellipses with a common centre: the overlap is bounded by four
    crossings at x0 = ab' sqrt((b^2-b'^2)/(a^2 b^2 - a'^2 b'^2)) ..., integrated in closed form."""
    a, b, a2, b2 = 5.0, 1.0, 2.0, 3.0
    # crossing in the first quadrant: x^2/a^2 + y^2/b^2 = 1 = x^2/a2^2 + y^2/b2^2
    x0 = math.sqrt((1 / b**2 - 1 / b2**2) / (1 / (a2**2 * b**2) - 1 / (a**2 * b2**2)))
    t1 = math.acos(x0 / a)  # parameter on ellipse 1 of the crossing
    t2 = math.acos(x0 / a2)
    # quarter area: ellipse 2's sector up to t2 plus ellipse 1's from t1 to pi/2, in polar sectors
    quarter = 0.5 * a2 * b2 * t2 + 0.5 * a * b * (math.pi / 2 - t1)
    res = tv.interaction(tv.Ellipse(0, 0, a, b), tv.Ellipse(0, 0, a2, b2), method="exact")
    assert res.area == pytest.approx(4 * quarter, rel=1e-12)


def _pair(a, b):
    return tv.Ellipse(*a), tv.Ellipse(*b)


EPS = np.finfo(float).eps


def _tolerances(a, b, reach: float = 0.0) -> tuple[float, float, float]:
    """(gap, area, touching) tolerances of an invariance check on the pair (a, b),
    from its conditioning. Moving the pair (a rotation, a shift of ``reach`` m) rounds
    each centre by a few eps * R, R the largest coordinate or semi-axis involved. The
    gap is 1-Lipschitz in each boundary's displacement, so it moves by ~2 eps R; the
    area by at most the two perimeters times it. Measured on 3,000 random pairs up to
    40:1: at most 1.7 eps R and 1.3 eps R (P1 + P2); 64 eps leaves margin for the
    solver's own rounding. Near tangency the classification is decided below
    ~1e-9 m relative to the sizes (exact.py, ROOT_IMAG_TOL): a pair closer than that
    to touching may be an overlap one way and a gap the other."""
    size = max(a[2], a[3], b[2], b[3])
    scale = max(abs(a[0]), abs(a[1]), abs(b[0]), abs(b[1])) + size + reach
    perimeters = 2 * math.pi * (max(a[2], a[3]) + max(b[2], b[3]))
    return 64 * EPS * scale, 64 * EPS * scale * perimeters, 1e-9 * size


def _same_up_to(r0, r1, gap_tol: float, area_tol: float, touching: float) -> None:
    if bool(r0.overlap) != bool(r1.overlap):  # touching, within the classification limit
        assert abs(float(r0.value)) <= touching and abs(float(r1.value)) <= touching
        return
    assert abs(float(r1.area) - float(r0.area)) <= area_tol
    assert abs(float(r1.distance) - float(r0.distance)) <= gap_tol


@given(ellipses, ellipses)
def test_swap_invariance(a, b):
    e1, e2 = _pair(a, b)
    r12 = tv.interaction(e1, e2, method="exact")
    r21 = tv.interaction(e2, e1, method="exact")
    _same_up_to(r12, r21, *_tolerances(a, b))
    assert 0.0 <= float(r12.area) <= min(float(e1.area), float(e2.area)) * (1 + 1e-12)


@given(ellipses, ellipses, st.floats(-100, 100), st.floats(-100, 100), st.floats(-math.pi, math.pi))
def test_rigid_motion_invariance(a, b, dx, dy, rot):
    e1, e2 = _pair(a, b)
    c, s = math.cos(rot), math.sin(rot)

    def move(e):
        x, y = float(e.cx), float(e.cy)
        return tv.Ellipse(c * x - s * y + dx, s * x + c * y + dy, e.rx, e.ry, float(e.theta) + rot)

    r0 = tv.interaction(e1, e2, method="exact")
    r1 = tv.interaction(move(e1), move(e2), method="exact")
    _same_up_to(r0, r1, *_tolerances(a, b, reach=math.hypot(dx, dy)))


@settings(max_examples=max(20, settings.default.max_examples // 2))  # 8192 samples each
@given(ellipses, ellipses)
def test_exact_area_is_the_limit_of_fine_sampling(a, b):
    """The paper's sampled area converges to the exact area as N grows (a loose,
    independent consistency check across methods)."""
    e1, e2 = _pair(a, b)
    exact = tv.interaction(e1, e2, method="exact")
    fine = tv.interaction(e1, e2, samples=8192, method="paper")
    scale = min(float(e1.area), float(e2.area))
    assert float(fine.area) == pytest.approx(float(exact.area), abs=2e-3 * scale)


def test_batch_shapes_broadcast():
    ego = tv.Ellipse(np.zeros((3, 1)), 0.0, 5.0, 1.5, 0.0)
    opp = tv.Ellipse(np.linspace(0, 20, 4)[None, :], 1.0, 5.0, 1.5, 0.3)
    for method in tv.METHODS:
        res = tv.interaction(ego, opp, method=method)
        assert res.value.shape == (3, 4)
        assert res.n_v.shape == (3, 4, 2)
        poly = res.polygon((0, 0))
        assert poly.ndim == 2 and poly.shape[1] == 2 and len(poly) >= 3
    with pytest.raises(ValueError, match=r"ego \(3, 1\) and opp \(2, 1\) batches do not"):
        tv.interaction(ego, tv.Ellipse(np.zeros((2, 1)), 0.0, 1.0, 1.0))

"""beta, psi, jerks, comfort constraints, travel time and the objective Q."""

import numpy as np
import pytest

import trajeval_viz as tv


@pytest.mark.parametrize("M, p, alpha", [(1.0, 5.0, 0.5), (2.0, 1.5, 2.0), (0.3, 10.0, 0.1)])
def test_beta_value_and_slope_at_zero(M, p, alpha):
    h = 1e-9
    assert tv.beta(0.0, M, p, alpha) == pytest.approx(M)
    left = (tv.beta(0.0, M, p, alpha) - tv.beta(-h, M, p, alpha)) / h
    right = (tv.beta(h, M, p, alpha) - tv.beta(0.0, M, p, alpha)) / h
    assert left == pytest.approx(p, rel=1e-5)
    assert right == pytest.approx(p, rel=1e-5)
    assert tv.beta(-1e200, M, p, alpha) < 1e-15 * M  # -> 0 at -inf
    assert np.all(np.diff(tv.beta(np.linspace(-50, 5, 1000), M, p, alpha)) > 0)


def test_beta_stays_finite_for_huge_overlaps_and_rejects_bad_params():
    assert np.isfinite(tv.beta(1e6))
    with pytest.raises(ValueError, match="alpha"):
        tv.beta(0.0, alpha=0.0)
    with pytest.raises(ValueError, match="M"):
        tv.beta(0.0, M=-1.0)


def test_c_safe_is_beta_of_the_maximum():
    values = np.array([[-3.0, -1.0, 0.5], [-9.0, -8.0, -7.0]])
    np.testing.assert_allclose(tv.c_safe(values), tv.beta(np.array([0.5, -7.0])))
    with pytest.raises(ValueError, match="NaN"):
        tv.c_safe([0.0, np.nan])
    assert tv.c_safe(-2.0) == tv.beta(-2.0)  # one value


def test_nan_never_passes_silently_through_beta_psi_and_q():
    with pytest.raises(ValueError, match=r"beta: x is NaN at index \(1,\)"):
        tv.beta([0.0, np.nan])
    with pytest.raises(ValueError, match=r"psi: x is NaN at index \(\)"):
        tv.psi(np.nan)
    with pytest.raises(ValueError, match="objective: c_lat is NaN"):
        tv.objective(10.0, 0.1, -0.2, np.nan)
    # infinite gaps and overlaps have limits: no gap cost, a huge finite overlap cost
    assert tv.beta(-np.inf) == 0.0 and np.isfinite(tv.beta(np.inf)) and tv.psi(-np.inf) == 0.0


def test_psi():
    assert tv.psi(-0.5) == 0.0 and tv.psi(0.0) == 0.0
    h = 1e-8
    assert tv.psi(h, M=2.0, p=3.0) / h == pytest.approx(3.0, rel=1e-6)
    assert tv.psi(1.0, M=2.0, p=3.0) == pytest.approx((np.exp(6.0) - 1) / 2)


def test_jerks_uniform_circular_motion():
    v, omega = 8.0, 0.4
    t = np.arange(0, 10, 0.05)
    course = omega * t + 1.0
    j_long, j_lat = tv.jerks(t, np.full_like(t, v), course)
    np.testing.assert_allclose(j_lat, 0.0, atol=1e-9)
    np.testing.assert_allclose(j_long, -v * omega**2, rtol=1e-9)


def test_jerks_straight_line_known_speed():
    t = np.linspace(0, 6, 121)
    speed = 5 + 0.5 * t**2 + 0.1 * t**3  # v'' = 1 + 0.6 t
    j_long, j_lat = tv.jerks(t, speed, np.full_like(t, 0.3))
    np.testing.assert_allclose(j_long[1:-1], 1 + 0.6 * t[1:-1], rtol=1e-9)
    np.testing.assert_allclose(j_lat, 0.0, atol=1e-12)


def test_jerks_course_through_pi_has_no_spike():
    t = np.arange(0, 4, 0.1)
    course = np.angle(np.exp(1j * (np.pi - 0.5 + 0.3 * t)))  # wraps from +pi to -pi
    assert np.abs(np.diff(course)).max() > 6
    j_long, j_lat = tv.jerks(t, np.full_like(t, 6.0), course)
    np.testing.assert_allclose(j_lat, 0.0, atol=1e-9)
    np.testing.assert_allclose(j_long, -6.0 * 0.09, rtol=1e-9)


def test_jerks_through_a_stop_hold_the_course():
    t = np.arange(0, 6, 0.1)
    speed = np.clip(np.abs(t - 3.0) * 2 - 0.5, 0, None)  # stands still around t = 3
    rng = np.random.default_rng(0)
    course = np.where(speed < 0.1, rng.uniform(-np.pi, np.pi, t.size), 0.2)  # noise while stopped
    j_long, j_lat = tv.jerks(t, speed, course)
    assert np.isfinite(j_long).all() and np.isfinite(j_lat).all()
    np.testing.assert_allclose(j_lat, 0.0, atol=1e-12)


def test_jerks_batched_over_particles():
    t = np.linspace(0, 5, 51)
    speed = np.stack([np.full_like(t, 3.0), 3 + t**3 / 6])
    j_long, _ = tv.jerks(t, speed, np.zeros_like(speed))
    assert j_long.shape == (2, 51)
    np.testing.assert_allclose(j_long[1, 1:-1], t[1:-1], rtol=1e-9)


@pytest.mark.parametrize(
    "t, speed, message",
    [
        ([0.0, 0.1], [1.0, 1.0], "at least 3"),
        ([0.0, 0.2, 0.1], [1.0, 1.0, 1.0], "strictly increasing; index 2"),
        ([0.0, 0.1, 0.1], [1.0, 1.0, 1.0], "strictly increasing"),
        ([0.0, 0.1, 0.2], [1.0, np.nan, 1.0], r"speed is not finite at index \(1,\)"),
        ([0.0, 0.1, 0.2], [1.0, 1.0], "speed has"),
    ],
)
def test_jerks_reject_bad_input(t, speed, message):
    with pytest.raises(ValueError, match=message):
        tv.jerks(t, speed, np.zeros(len(speed)))


def test_comfort_constraints():
    c_l, c_t = tv.comfort_constraints(np.array([0.1, -1.2]), np.array([0.5, 0.2]))
    assert c_l == pytest.approx(0.3) and c_t == pytest.approx(-0.4)


def test_travel_time():
    t = np.linspace(0, 10, 11)
    assert tv.travel_time(t) == 10.0
    s = np.stack([2.0 * t, 0.5 * t])
    got = tv.travel_time(t, s, goal=15.0, v_max=5.0)
    assert got[0] == pytest.approx(7.5)  # reached between samples
    assert got[1] == pytest.approx(10.0 + (15.0 - 5.0) / 5.0)  # continuous penalty


def test_objective_components():
    obj = tv.objective(12.0, 0.4, -0.1, 0.2, w1=2.0, w2=3.0, psi_M=1.0, psi_p=5.0)
    assert obj.time_term == 24.0 and obj.safety_term == pytest.approx(1.2)
    assert obj.longi_penalty == 0.0
    assert obj.lat_penalty == pytest.approx(np.expm1(1.0))
    assert obj.q == pytest.approx(24.0 + 1.2 + np.expm1(1.0))
    assert set(obj.components()) == {"time", "safety", "comfort_long", "comfort_lat"}


def test_the_table_of_q_terms_names_each_once_for_every_view():
    from trajeval_viz.objective import TERMS
    from trajeval_viz.palette import TERM_COLORS

    obj = tv.objective(12.0, 0.4, -0.1, 0.2, w1=2.0, w2=3.0)
    assert [t.key for t in TERMS] == list(obj.components()) == list(TERM_COLORS)
    assert sum(float(t.of(obj)) for t in TERMS) == pytest.approx(float(obj.q))
    assert [t.title for t in TERMS] == [
        "Travel time (w1·T_global)",
        "Safety (w2·C_safe)",
        "Longitudinal comfort ψ(C_longi)",
        "Lateral comfort ψ(C_lat)",
    ]
    assert obj.term_texts(lambda v: f"{v:.4g}", plain=True) == [
        "w1*T 24",
        "w2*C_safe 1.2",
        "psi(C_longi) 0",
        "psi(C_lat) 1.718",
    ]
    assert obj.term_texts(lambda v: f"{v:.4g}")[::3] == ["w1·T 24", "ψ(C_lat) 1.718"]

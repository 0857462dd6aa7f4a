"""Continuous-time contact and supremum of Int between samples, against a dense
reference written here: the model (positions, speed and heading linear in time,
heading on the shorter arc) re-implemented per time, sampled every 1e-4 s, the
first contact bisected and the maximum refined by golden section; values at the
found times checked with tests/reference.py's quadrature area and gap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference import reference_area, reference_gap
from shared_data import AV2_SCENARIO, needs_av2

import trajeval_viz as tv
from trajeval_viz.safety.continuous import continuous_pairs
from trajeval_viz.safety.exact import exact_interaction
from trajeval_viz.safety.steps import AgentStates as Track

# a small ttc_th: with 1.5 s a zone reaches 1.5 s of its travel ahead and behind, so
# a straight crossing cannot slip between samples of <= 1 s
TTC, DSAFE = 0.2, 0.5
DENSE = 1e-4

# derandomized (a fixed example sequence, whatever the profile) with a stated budget:
# every example samples its span densely (~40k exact pairs): 40 examples, ~25 s
CROSSINGS = settings(
    derandomize=True,
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def track(t, x, y, heading, speed, length=4.5, width=1.8) -> Track:
    n = len(t)
    f = lambda v: np.broadcast_to(np.asarray(v, float), (n,)).copy()  # noqa: E731
    return Track(f(t), f(x), f(y), f(heading), f(speed), f(length), f(width))


def state(tr: Track, times: np.ndarray, ttc=TTC, d_safe=DSAFE) -> tv.Ellipse:
    """The model, written independently: per time, the step it falls in and the
    linear blend of its two samples (heading along the shorter arc)."""
    times = np.asarray(times, float)
    k = np.clip(np.searchsorted(tr.t, times, side="right") - 1, 0, len(tr.t) - 2)
    u = (times - tr.t[k]) / (tr.t[k + 1] - tr.t[k])
    dh = np.remainder(tr.heading[k + 1] - tr.heading[k] + math.pi, 2 * math.pi) - math.pi

    def blend(v):
        return v[k] + u * (v[k + 1] - v[k])

    x, y, v = blend(tr.x), blend(tr.y), blend(tr.speed)
    h, length, width = tr.heading[k] + u * dh, tr.length[k], tr.width[k]
    return tv.safety_zone(x, y, h, v, length, width, ttc, d_safe)


def int_at(ego: Track, opp: Track, times) -> np.ndarray:
    times = np.atleast_1d(np.asarray(times, float))
    r = exact_interaction(state(ego, times).ravel(), state(opp, times).ravel())
    return r.value


def dense_reference(ego: Track, opp: Track):
    """(first contact time or None, sup Int, its time) by dense sampling,
    bisection (to 1e-10 s) and golden section (to 1e-10 s)."""
    t0, t1 = ego.t[0], ego.t[-1]
    times = np.linspace(t0, t1, int(round((t1 - t0) / DENSE)) + 1)
    v = int_at(ego, opp, times)
    first = None
    hit = np.flatnonzero(v >= 0)
    if hit.size:
        k = hit[0]
        if k == 0:
            first = t0
        else:
            a, b = times[k - 1], times[k]
            while b - a > 1e-10:
                m = 0.5 * (a + b)
                a, b = (a, m) if int_at(ego, opp, m)[0] >= 0 else (m, b)
            first = b
    k = int(np.argmax(v))
    a, b = times[max(k - 1, 0)], times[min(k + 1, times.size - 1)]
    g = (math.sqrt(5) - 1) / 2
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = int_at(ego, opp, [x1, x2])
    while b - a > 1e-10:
        if f2 > f1:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = int_at(ego, opp, x2)[0]
        else:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = int_at(ego, opp, x1)[0]
    cands = [(v[k], times[k]), (f1, x1), (f2, x2)]
    sup, sup_t = max(cands)
    return first, float(sup), float(sup_t)


def run(ego: Track, opp: Track, sampled=None):
    n = ego.t.size
    sampled = int_at(ego, opp, ego.t) if sampled is None else sampled
    return continuous_pairs(
        ego, opp, np.zeros(n, int), 1, np.asarray(sampled), TTC, DSAFE, np.ones(n - 1, bool)
    )[0]


def crossing(step: float, phase: float, offset: float, v_opp: float, t_end: float = 4.0):
    """Ego east at 8 m/s; an opponent north at v_opp crossing the ego's line at
    x = 16 + offset when the ego's front is near, at a time ``phase`` into a step."""
    t = np.arange(0.0, t_end + 1e-9, step)
    ego = track(t, 8 * t, 0 * t, 0 * t, 8.0)
    tc = (np.floor(2.0 / step) + phase) * step
    opp = track(t, 16 + offset, v_opp * (t - tc), math.pi / 2, v_opp)
    return ego, opp


def test_fast_crossing_between_samples_is_found_and_timed():
    ego, opp = crossing(step=1.0, phase=0.5, offset=5.0, v_opp=40.0)
    sampled = int_at(ego, opp, ego.t)
    assert (sampled < 0).all()  # the samples show a gap all along
    res = run(ego, opp, sampled)
    first, sup, sup_t = dense_reference(ego, opp)
    assert first is not None and res.first_contact_t is not None
    assert abs(res.first_contact_t - first) <= 1e-6
    assert res.missed_contact
    assert sup > 0 and abs(res.sup_int - sup) <= 1e-6 * sup
    assert abs(res.sup_int_t - sup_t) <= 1e-3
    # the supremum checked by independent quadrature at the time found
    e1, e2 = state(ego, [res.sup_int_t]), state(opp, [res.sup_int_t])
    assert reference_area(e1[0], e2[0]) == pytest.approx(res.sup_int, rel=1e-6)


def test_separated_pair_supremum_is_the_smallest_gap():
    ego, opp = crossing(step=0.5, phase=0.37, offset=40.0, v_opp=10.0)
    res = run(ego, opp)
    first, sup, sup_t = dense_reference(ego, opp)
    assert first is None and res.first_contact_t is None and not res.missed_contact
    assert sup < 0 and abs(res.sup_int - sup) <= 1e-6
    e1, e2 = state(ego, [res.sup_int_t]), state(opp, [res.sup_int_t])
    assert reference_gap(e1[0], e2[0])[0] == pytest.approx(-res.sup_int, abs=1e-6)


def test_overlap_at_samples_is_not_missed_and_starts_at_the_first_sample():
    t = np.arange(0.0, 3.01, 0.5)
    ego = track(t, 5 * t, 0 * t, 0 * t, 5.0)
    opp = track(t, 5 * t + 3.0, 0.5, 0.0, 5.0)  # following closely: overlapping throughout
    res = run(ego, opp)
    assert res.first_contact_t == 0.0 and not res.missed_contact and res.sup_int > 0


def test_a_sampled_method_overlap_at_one_end_is_not_a_missed_contact():
    ego, opp = crossing(step=1.0, phase=0.5, offset=5.0, v_opp=40.0)
    sampled = int_at(ego, opp, ego.t)
    sampled[2] = 1.0  # the method saw the overlap at a neighbouring sample
    sampled[3] = 1.0
    assert not run(ego, opp, sampled).missed_contact


def test_turning_opponent_heading_takes_the_shorter_arc():
    t = np.arange(0.0, 4.01, 1.0)
    ego = track(t, 8 * t, 0 * t, 0 * t, 8.0)
    # heading samples jump across +-pi: the model turns by 0.4 rad per step, not 2 pi - 0.4
    heading = np.array([3.0, -3.0833, -2.6833, -2.2833, -1.8833])
    opp = track(t, 30 - 12 * t, 6.0 - 2 * t, heading, 12.0)
    res = run(ego, opp)
    first, sup, _ = dense_reference(ego, opp)
    assert (first is None) == (res.first_contact_t is None)
    if first is not None:
        assert abs(res.first_contact_t - first) <= 1e-6
    assert abs(res.sup_int - sup) <= 1e-6 * max(1.0, abs(sup))


@st.composite
def slipping_crossings(draw):
    """Crossings built to slip between samples: a coarse step, the crossing at a
    fraction of a step, a lateral offset from a deep overlap to a thin sliver, a
    graze or a miss; opponents that speed up (their zones grow), turn, or stop."""
    step = draw(st.sampled_from([0.25, 0.5, 0.75, 1.0]))
    phase = draw(st.floats(0.1, 0.9))
    v_opp = draw(st.floats(15.0, 40.0))
    kind = draw(st.sampled_from(["straight", "accelerating", "turning", "stopping"]))
    t = np.arange(0.0, 4.0 + 1e-9, step)
    tc = (np.floor(2.0 / step) + phase) * step
    ego_v = draw(st.floats(0.0, 10.0))
    ego = track(t, ego_v * t, 0 * t, 0 * t, ego_v)
    front = 2.25 + TTC * ego_v  # the ego zone's reach ahead at tc
    reach = 0.9 + DSAFE  # the opponent zone's half width
    # the opponent's centre line passes ahead of the ego zone's front by `margin`:
    # negative overlaps, ~0 grazes, positive misses
    margin = draw(st.floats(-3.0, 0.3))
    x_cross = ego_v * tc + front + reach + margin
    if kind == "straight":
        opp = track(t, x_cross, v_opp * (t - tc), math.pi / 2, v_opp)
    elif kind == "accelerating":
        acc = draw(st.floats(2.0, 8.0))
        v = np.maximum(v_opp + acc * (t - tc), 0.0)
        y = v_opp * (t - tc) + 0.5 * acc * (t - tc) ** 2
        opp = track(t, x_cross, y, math.pi / 2, v)
    elif kind == "turning":
        omega = draw(st.floats(-0.6, 0.6))
        heading = math.pi / 2 + omega * (t - tc)
        # integrate the unit tangent so that the path passes (x_cross, 0) at tc
        s = np.linspace(0, 1, 41)
        pos = []
        for tk in t:
            tau = tc + (tk - tc) * s
            h = math.pi / 2 + omega * (tau - tc)
            dx = np.trapezoid(np.cos(h), tau) * v_opp
            dy = np.trapezoid(np.sin(h), tau) * v_opp
            pos.append((x_cross + dx, dy))
        px, py = np.array(pos).T
        opp = track(t, px, py, np.mod(heading + math.pi, 2 * math.pi) - math.pi, v_opp)
    else:  # the ego stops before the crossing: its zone shrinks to the footprint
        stop = draw(st.floats(0.5, 2.0))
        v = np.maximum(ego_v * (1 - t / stop), 0.0)
        x = np.minimum(ego_v * (t - t**2 / (2 * stop)), ego_v * stop / 2)
        ego = track(t, x, 0 * t, 0 * t, v)
        x_stop = ego_v * stop / 2 + 2.25 + reach + margin
        opp = track(t, x_stop, v_opp * (t - tc), math.pi / 2, v_opp)
    return ego, opp


@CROSSINGS
@given(slipping_crossings())
def test_no_contact_dense_sampling_finds_is_missed(case):
    ego, opp = case
    sampled = int_at(ego, opp, ego.t)
    res = run(ego, opp, sampled)
    first, sup, _ = dense_reference(ego, opp)
    if first is not None:
        assert res.first_contact_t is not None
        assert res.first_contact_t <= first + 1e-6
        if res.first_contact_t < first - 1e-6:
            # only a graze: between the two the gap stays within the conservative slack
            # L * TIME_TOL / 2 of touching (docs/metrics.md), below dense resolution
            between = np.linspace(res.first_contact_t, first, 50)
            assert int_at(ego, opp, between).min() >= -1e-5
        if int_at(ego, opp, res.first_contact_t)[0] >= 1e-9:
            pytest.fail("a reported first contact inside an overlap is not the first")
        k = int(np.searchsorted(ego.t, first, side="right")) - 1
        if k + 1 < ego.t.size and sampled[k] < 0 and sampled[k + 1] < 0:
            assert res.missed_contact
    if res.first_contact_t is not None:  # a reported contact is real
        # (a graze within L * TIME_TOL / 2 of touching counts as a contact)
        assert int_at(ego, opp, res.first_contact_t)[0] >= -1e-5
    # the supremum: never below the dense one, and equal to it within tolerance
    tol = 1e-6 * abs(sup) if sup > 0 else 1e-6
    assert res.sup_int >= sup - tol
    if first is not None or sup < -1e-3:
        assert res.sup_int <= sup + max(tol, 1e-6)


# --- evaluate(..., continuous=True) -----------------------------------------


def slipping_scenario():
    """The fast crossing above as a scenario file: 1 s steps, ttc_th 0.2 s."""
    from trajeval_viz.scenario import scenario_from_dict

    ego, opp = crossing(step=1.0, phase=0.5, offset=5.0, v_opp=40.0)

    def agent(agent_id, tr):
        return {
            "id": agent_id,
            "length": 4.5,
            "width": 1.8,
            **{k: [float(v) for v in getattr(tr, k)] for k in ("t", "x", "y", "heading", "speed")},
        }

    data = {
        "name": "slip",
        "ego": "ego",
        "agents": [agent("ego", ego), agent("fast", opp)],
        "params": {"ttc_th": TTC, "d_safe": DSAFE},
    }
    return scenario_from_dict(data, "slip.json"), ego, opp, data


@pytest.mark.parametrize("method", ["paper", "exact"])
def test_evaluate_reports_the_contact_between_samples(method):
    from trajeval_viz.evaluation import evaluate

    sc, ego, opp, _ = slipping_scenario()
    plain = evaluate(sc, method=method)
    ev = evaluate(sc, method=method, continuous=True)
    pr = ev.pair("fast")
    assert pr.max_int < 0 and plain.pair("fast").missed_contact is None
    first, sup, _ = dense_reference(ego, opp)
    assert pr.missed_contact and abs(pr.first_contact_t - first) <= 1e-6
    assert pr.sup_int == pytest.approx(sup, rel=1e-6)
    # C_safe: the paper's sampled definition unless asked for the continuous one
    assert ev.c_safe == plain.c_safe and ev.c_safe_from == "sampled"
    cont = evaluate(sc, method=method, continuous=True, c_safe_from="continuous")
    assert cont.c_safe == pytest.approx(float(tv.beta(sup, 1.0, 5.0, 0.5)), rel=1e-5)
    assert cont.c_safe > ev.c_safe
    with pytest.raises(ValueError, match="needs continuous=True"):
        evaluate(sc, c_safe_from="continuous")
    # JSON: the continuous block only when enabled, the other keys unchanged
    d, d0 = ev.to_dict(), plain.to_dict()
    assert "continuous" not in d0["pairs"][0] and "continuous" not in d0["params"]
    assert d["pairs"][0]["continuous"] == {
        "sup_int": pr.sup_int,
        "sup_int_t": pr.sup_int_t,
        "first_contact_t": pr.first_contact_t,
        "missed_contact": True,
    }
    d["pairs"][0].pop("continuous")
    d["params"].pop("continuous")
    assert d == d0


def test_continuous_parameter_from_set_and_its_validation():
    from trajeval_viz.scenario import ScenarioError
    from trajeval_viz.scenario.params import Params, parse_assignments

    assert Params().updated(**parse_assignments(["continuous=true"])).continuous is True
    assert Params().updated(**parse_assignments(["continuous=False"])).continuous is False
    for bad in ("yes", 1):
        with pytest.raises(ScenarioError, match="params.continuous: expected true or false"):
            Params().updated(continuous=bad)


def test_cli_table_states_the_missed_contact(tmp_path, capsys):
    import json

    from trajeval_viz.cli import main

    path = tmp_path / "slip.json"
    path.write_text(json.dumps(slipping_scenario()[3]))
    assert main(["evaluate", str(path), "--set", "continuous=true"]) == 0
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if "max Int" in line)
    row = next(line for line in out.splitlines() if line.strip().startswith("fast"))
    col = header.index(" missed ") + 1  # the column, wherever the measures' columns put it
    assert row[col : col + 6] == "MISSED"
    assert main(["evaluate", str(path)]) == 0
    assert "missed" not in capsys.readouterr().out


def test_parallel_traffic_just_apart_is_decided_without_blowing_up():
    """Side by side at 15 m/s, the zones 1e-4 m apart for 4 s: the relative motion is
    nil, so the Lipschitz bound decides every step at once (no contact)."""
    t = np.arange(0.0, 4.01, 0.1)
    ego = track(t, 15 * t, 0 * t, 0 * t, 15.0)
    opp = track(t, 15 * t, 2 * (0.9 + DSAFE) + 1e-4, 0 * t, 15.0)
    res = run(ego, opp)
    assert res.first_contact_t is None and not res.missed_contact
    assert res.sup_int == pytest.approx(-1e-4, abs=1e-9)


def test_a_track_gap_is_not_bridged():
    """Steps join consecutive ego time steps only: a contact inside a gap of the
    opponent's aligned samples is outside the model."""
    ego, opp = crossing(step=1.0, phase=0.5, offset=5.0, v_opp=40.0)
    n = ego.t.size
    sampled = int_at(ego, opp, ego.t)
    link = np.ones(n - 1, bool)
    link[2] = False  # the step holding the crossing
    res = continuous_pairs(ego, opp, np.zeros(n, int), 1, sampled, TTC, DSAFE, link)[0]
    assert res.first_contact_t is None and not res.missed_contact


@needs_av2
def test_argoverse_2_continuous_facts_are_consistent_with_the_samples():
    """On the recorded 0.1 s scenario: sup Int is never below the sampled exact max,
    it lies in the pair's span, and a pair whose samples overlap has its first
    contact no later than its first overlapping sample."""
    from trajeval_viz.evaluation import evaluate
    from trajeval_viz.scenario import load_scenario

    ev = evaluate(load_scenario(AV2_SCENARIO), method="exact", continuous=True)
    assert ev.pairs and all(p.continuous is not None for p in ev.pairs)
    for p in ev.pairs:
        if p.max_int is None:
            assert p.sup_int is None and p.first_contact_t is None
            continue
        assert p.sup_int >= p.max_int - 1e-12
        assert p.span[0] <= p.sup_int_t <= p.span[1]
        if p.overlap.any():
            assert p.first_contact_t <= p.t[np.argmax(p.overlap)] + 1e-12

"""optimize(..., continuous=True) certifies its plan between the planning steps.

The reference is independent of ``trajeval_viz.safety.continuous``: the returned
ego track and each opponent (its states interpolated onto the ego's times, as the
model aligns it) are resampled every 1e-3 s, states linear in time and the heading
on the shorter arc, and the exact zones checked at every one of those times.
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import trajeval_viz.data
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import trajeval_viz as tv
from trajeval_viz.optimization import Cancelled, PlanningProblem
from trajeval_viz.optimization.certify import ContactCheck
from trajeval_viz.optimization.optimize import track_agent
from trajeval_viz.safety.exact import exact_interaction
from trajeval_viz.scenario import save_native, scenario_from_dict

SCENARIO = trajeval_viz.data.DATA_DIR / "intersection_yield.json"
DENSE = 1e-3  # s
SWARM = {"particles": 16, "iterations": 15}


def dense_int(sc: tv.Scenario) -> np.ndarray:
    """The exact Int of the scenario's ego against every opponent, every 1e-3 s of
    the ego's span, (opponents, times); -inf where an opponent is absent."""
    p, ego = sc.params, sc.agent(sc.ego)
    t = np.linspace(ego.t[0], ego.t[-1], int(round((ego.t[-1] - ego.t[0]) / DENSE)) + 1)
    k = np.clip(np.searchsorted(ego.t, t, side="right") - 1, 0, ego.t.size - 2)
    u = (t - ego.t[k]) / (ego.t[k + 1] - ego.t[k])

    def zone(x, y, h, v, agent):
        def lin(a):
            return a[k] + u * (a[k + 1] - a[k])

        dh = np.remainder(h[k + 1] - h[k] + math.pi, 2 * math.pi) - math.pi
        length, width = p.footprint(agent)
        return tv.safety_zone(
            lin(x), lin(y), h[k] + u * dh, lin(v), length, width, p.ttc_th, p.d_safe
        )

    mine = zone(ego.x, ego.y, ego.heading, ego.speed, ego)
    rows = []
    for o in sc.opponents(ego.id):
        on = [np.interp(ego.t, o.t, v) for v in (o.x, o.y, np.unwrap(o.heading), o.speed)]
        r = exact_interaction(mine, zone(*on, o))
        value = r.value
        there = (ego.t[k] >= o.t[0] - 1e-9) & (ego.t[k + 1] <= o.t[-1] + 1e-9)
        rows.append(np.where(there, value, -np.inf))
    return np.array(rows)


def crossing(xc, tc, vo, dt=1.0, ttc=0.2, span=(-6.0, 6.0)) -> tv.Scenario:
    """Ego along +x at 8 m/s on a straight 120 m path; an opponent crossing x = xc
    northwards at vo m/s, at y = 0 at time tc, sampled every 0.1 s over tc + span."""
    te = np.arange(0, 10 + 1e-9, 0.1)
    to = np.round(np.arange(max(0.0, tc + span[0]), tc + span[1] + 1e-9, 0.1), 10)

    def agent(agent_id, t, x, y, heading, speed):
        return {"id": agent_id, "length": 4.5, "width": 1.8, "t": list(t), "x": list(x),
                "y": list(y), "heading": list(heading), "speed": list(speed)}  # fmt: skip

    data = {
        "name": "crossing",
        "ego": "ego",
        "agents": [
            agent("ego", te, 8 * te, 0 * te, 0 * te, 8 + 0 * te),
            agent("opp", to, xc + 0 * to, vo * (to - tc), math.pi / 2 + 0 * to, vo + 0 * to),
        ],
        "path": {"x": [0.0, 60.0, 120.0], "y": [0.0, 0.0, 0.0]},
        "params": {"ttc_th": ttc, "d_safe": 0.5, "dt": dt, "horizon": 14.0, "v_max": 12.0},
    }
    return scenario_from_dict(data, "crossing")


def sup_int(ev: tv.Evaluation) -> float:
    return max((p.sup_int for p in ev.pairs if p.sup_int is not None), default=-math.inf)


def check_guarantee(res) -> None:
    """The certificate's promise, against evaluate() and the dense reference."""
    cert, after = res.certificate, res.after
    sampled = after.worst.max_int if after.worst else -math.inf
    assert res.certified is cert.certified
    if cert.certified:
        assert sup_int(after) < 0 and sampled < 0
        assert np.max(dense_int(res.scenario)) < 0  # apart at every 1e-3 s
        assert "Certified between the planning steps" in res.describe()
    else:
        assert cert.status in ("overlapping", "failed")
        if sampled < 0:  # looks safe at the steps, is not: said plainly
            assert cert.status == "failed" and sup_int(after) >= 0
            assert "NOT certified" in res.describe()


@pytest.fixture(scope="module")
def bundled():
    return tv.load_scenario(SCENARIO)


def test_continuous_off_is_unchanged(bundled):
    plain = tv.optimize(bundled, seed=1, iterations=30)
    off = tv.optimize(bundled, seed=1, iterations=30, continuous=False)
    on = tv.optimize(bundled, seed=1, iterations=30, continuous=True)
    for res in (plain, off):
        assert res.certificate is None and res.certified is None
        assert "certificate" not in res.to_dict() and "certified" not in res.to_dict()
        assert "between the planning steps" not in res.describe()
    np.testing.assert_array_equal(plain.pso.best_position, off.pso.best_position)
    drop = lambda d: {k: v for k, v in d.items() if k != "wall_time_s"}  # noqa: E731
    assert drop(plain.to_dict()) == drop(off.to_dict())
    # at 0.1 s steps nothing slips between them: the same plan, now certified
    assert on.certificate.status == "certified" and on.certificate.source == "swarm"
    np.testing.assert_array_equal(on.pso.best_position, plain.pso.best_position)
    d_on = drop(on.to_dict())
    assert {k: d_on[k] for k in drop(plain.to_dict())} == drop(plain.to_dict())
    assert d_on["certified"] is True
    assert d_on["certificate"]["sup_int"] == pytest.approx(sup_int(on.after))
    assert d_on["certificate"]["sup_int"] < 0 and d_on["certificate"]["rerun_evaluations"] == 0


def test_a_contact_between_one_second_steps_is_replaced_by_a_certified_plan(bundled):
    uncertified = tv.optimize(bundled, dt=1.0)
    facts = tv.evaluate(uncertified.scenario, continuous=True)
    assert facts.worst.max_int < 0  # the swarm's best looks safe at the steps ...
    assert sup_int(facts) > 0 and facts.pair("opponent").missed_contact  # ... and is not
    assert np.max(dense_int(uncertified.scenario)) > 0  # the reference sees it too

    res = tv.optimize(bundled, dt=1.0, continuous=True)
    cert = res.certificate
    assert cert.status == "replaced" and res.certified
    assert cert.swarm_sup_int == pytest.approx(sup_int(facts))
    assert cert.swarm_first_contact_t == pytest.approx(facts.pair("opponent").first_contact_t)
    assert cert.swarm_q == pytest.approx(uncertified.pso.best_value)
    assert cert.q >= cert.swarm_q and cert.q == res.pso.best_value
    assert cert.q < 1.05 * cert.swarm_q  # the price of certification here: under 5% of Q
    check_guarantee(res)
    assert res.reached_goal and res.after.c_longi <= 0 and res.after.c_lat <= 0
    d = res.to_dict()
    assert d["certified"] is True
    assert set(d["certificate"]) == {
        "status", "certified", "sup_int", "sup_int_t", "other", "swarm_sup_int",
        "swarm_first_contact_t", "swarm_other", "q", "swarm_q", "source", "checked",
        "rerun_evaluations", "wall_time_s",
    }  # fmt: skip
    json.dumps(d)


def test_no_certified_plan_is_said_plainly(tmp_path):
    # the opponent sweeps through where every plan's ego is at t = 0.5 s, between
    # the samples at 0 and 1 s that both show a gap
    sc = crossing(4.0, 0.5, 20.0)
    res = tv.optimize(sc, continuous=True, **SWARM)
    cert = res.certificate
    assert cert.status == "failed" and res.certified is False
    assert res.after.worst.max_int < 0 and sup_int(res.after) > 0
    assert cert.rerun_evaluations > 0 and cert.checked > SWARM["particles"]
    check_guarantee(res)
    assert res.to_dict()["certified"] is False
    path = tmp_path / "crossing.json"
    save_native(sc, path)
    out = subprocess.run(
        [sys.executable, "-m", "trajeval_viz", "optimize", str(path), "--set", "continuous=true",
         "--particles", "8", "--iterations", "5"],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    assert "NOT certified between the planning steps" in out


def test_a_cancelled_swarm_is_not_run_again():
    def stop(it):
        if it.index == 3:
            raise Cancelled

    res = tv.optimize(crossing(4.0, 0.5, 20.0), continuous=True, callback=stop, **SWARM)
    assert res.stop_reason == "cancelled"
    assert res.certificate.status == "failed" and res.certificate.rerun_evaluations == 0


def agrees_with_evaluate(sc: tv.Scenario) -> None:
    """The batch check of the swarm's particles (every 7th of a run) says free
    exactly where evaluate() of the track has sup Int < 0, and both kinds occur."""
    res = tv.optimize(sc, **SWARM)
    problem = PlanningProblem(sc)
    positions = np.concatenate([it.positions for it in res.history])[::7]
    free = ContactCheck(problem).free(positions)
    truth = [
        sup_int(tv.evaluate(sc.with_ego_track(track_agent(problem, x)))) < 0 for x in positions
    ]
    assert free.tolist() == truth
    assert 0 < free.sum() < free.size  # both kinds among them


def test_the_batch_check_agrees_with_evaluate(bundled):
    sc = bundled.with_params(dt=1.0, continuous=True)
    agrees_with_evaluate(sc)


@settings(
    derandomize=True,
    max_examples=12,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    xc=st.floats(15.0, 50.0),
    offset=st.floats(-1.0, 1.0),
    vo=st.floats(15.0, 30.0),
    dt=st.sampled_from([0.5, 1.0]),
)
def test_fast_crossings_between_coarse_steps(xc, offset, vo, dt):
    """An opponent crossing the ego's path about when a constant-speed ego gets
    there: whatever the swarm finds, the certificate's promise holds."""
    res = tv.optimize(crossing(xc, xc / 8.0 + offset, vo, dt=dt), continuous=True, **SWARM)
    check_guarantee(res)


def test_a_plan_that_overlaps_at_the_steps_claims_nothing(bundled):
    # w1 = 100: the swarm trades an overlap for time (test_optimize.py); certification
    # has nothing to certify and says why, without a re-run
    res = tv.optimize(bundled, w1=100.0, continuous=True)
    cert = res.certificate
    assert res.after.worst.max_int > 0
    assert cert.status == "overlapping" and res.certified is False
    assert cert.rerun_evaluations == 0 and cert.source == "swarm"
    assert "Not certified: the plan's zones overlap at the planning steps" in res.describe()
    check_guarantee(res)


def test_the_history_supplies_the_plan_when_there_is_no_re_run(bundled):
    # a cancelled swarm is not run again: the contact-free plan of lowest Q among
    # those it evaluated is returned, and it is certified like any other
    from dataclasses import replace

    from trajeval_viz.optimization.certify import certify
    from trajeval_viz.optimization.pso import PSOSettings

    plain = tv.optimize(bundled, dt=1.0)  # uncertified
    sc, problem = bundled.with_params(dt=1.0, continuous=True), plain.problem
    export = lambda x: sc.with_ego_track(track_agent(problem, x))  # noqa: E731
    cancelled = replace(plain.pso, stop_reason="cancelled", cancelled=True)
    res, after, cert = certify(problem, cancelled, PSOSettings(), np.zeros((0, 0)), export)
    assert cert.status == "replaced" and cert.source == "history"
    assert cert.rerun_evaluations == 0 and cert.swarm_sup_int > 0
    positions = np.concatenate([it.positions for it in plain.history])
    values = np.concatenate([it.values for it in plain.history])
    k = np.flatnonzero((positions == res.best_position).all(axis=1))
    assert k.size and values[k[0]] == cert.q
    # every plan of lower Q touches between the steps
    lower = positions[values < cert.q]
    assert not ContactCheck(problem).free(lower).any()
    assert sup_int(after) < 0 and np.max(dense_int(export(res.best_position))) < 0


def test_the_batch_check_sizes_opponents_per_sample_as_evaluate_does(bundled):
    """An opponent whose footprint grows along its track (a CommonRoad occupancy
    set's boxes): the batch check must judge the sizes evaluate() uses at each
    step, not the vehicle's own constant length and width."""
    sc = bundled.with_params(dt=1.0, continuous=True)
    opponents = {o.id for o in sc.opponents()}
    grown = [
        dataclasses.replace(
            o,
            sizes=np.stack(
                (
                    np.linspace(o.length, 1.5 * o.length, o.t.size),
                    np.linspace(o.width, 2 * o.width, o.t.size),
                ),
                axis=1,
            ),
        )  # fmt: skip
        if o.id in opponents
        else o
        for o in sc.agents
    ]
    sc = dataclasses.replace(sc, agents=tuple(grown))
    agrees_with_evaluate(sc)

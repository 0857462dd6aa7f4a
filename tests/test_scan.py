"""The all-pairs near scan against a full evaluation of every pair: no near pair
missed, none extra, each row equal to ``evaluate`` with that agent as ego."""

import math

import numpy as np
import pytest
from trajeval_viz.data.generate import traffic

from trajeval_viz.batch import PAIR_COLUMNS, near_rows, pair_rows
from trajeval_viz.evaluation import evaluate
from trajeval_viz.scan import id_order, scan
from trajeval_viz.scenario import ScenarioError
from trajeval_viz.scenario.native import scenario_from_dict


def random_scene(seed: int, n: int = 14) -> dict:
    """Agents moving at constant velocity in a 40 m square, some late, some leaving
    early, one with a gap in its samples, ids numeric and not ("z")."""
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(30) * 0.1, 6)
    agents = []
    for k in range(n):
        x0, y0 = rng.uniform(-20, 20, 2)
        psi, v = rng.uniform(-np.pi, np.pi), rng.choice([0.0, rng.uniform(0.5, 9)])
        keep = np.ones(t.size, bool)
        if k % 5 == 1:
            keep[: rng.integers(5, 20)] = False  # arrives late
        if k % 5 == 2:
            keep[rng.integers(10, 25) :] = False  # leaves early
        if k == 3:
            keep[12:15] = False  # a gap: cannot be a savgol ego
        tt = t[keep]
        agents.append(
            {
                "id": "z" if k == 7 else str(3 * k + 1),
                "type": "car",
                "length": float(rng.uniform(0.6, 5)),
                "width": float(rng.uniform(0.6, 2)),
                "t": tt.tolist(),
                "x": (x0 + v * np.cos(psi) * tt).tolist(),
                "y": (y0 + v * np.sin(psi) * tt).tolist(),
                "heading": np.full(tt.size, psi).tolist(),
                "speed": np.full(tt.size, v).tolist(),
            }
        )
    return {"name": f"random{seed}", "ego": "1", "agents": agents}


def every_pair(sc):
    """Each unordered pair's (ego, other) -> max Int, by a full evaluation: the
    first by id as ego, the other if evaluate refuses it; None if both refuse."""
    ids = sorted(sc.ids, key=id_order)
    out = {}
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            for ego, other in ((a, b), (b, a)):
                try:
                    out[(ego, other)] = evaluate(sc, ego=ego, others=[other]).pairs[0].max_int
                    break
                except ScenarioError:
                    continue
            else:
                out[(a, b)] = None
    return out


@pytest.mark.parametrize("method", ["paper", "exact"])
@pytest.mark.parametrize("seed", range(4))
def test_no_near_pair_is_missed_and_rows_equal_evaluate(seed, method):
    sc = scenario_from_dict(random_scene(seed), "random.json").with_params(method=method)
    truth = every_pair(sc)
    gaps = sorted(-v for v in truth.values() if v is not None and v < 0)
    # thresholds: the default, and exactly at (and just under) a pair's closest gap
    at = gaps[len(gaps) // 3]
    for near in (5.0, at, math.nextafter(at, 0), 0.5):
        expect = {
            k for k, v in truth.items() if v is None and k[0] < k[1] or v is not None and v >= -near
        }
        found = scan(sc, near)
        got = set(found.near)
        # a pair of two agents neither of which can be an ego is listed when near
        assert {k for k in expect if truth[k] is not None} == {
            k for k in got if truth.get(k) is not None
        }, near
        assert found.pair_steps == sum(
            evaluate(sc, ego=a, others=[b]).pairs[0].t.size
            for (a, b), v in truth.items()
            if v is not None
        )
    rows = near_rows(sc, 5.0, "random.json", "{}")
    ok = [r for r in rows if not r["error"]]
    assert ok, "the scene has near pairs"
    for r in ok:
        ev = evaluate(sc, ego=r["ego"])
        full = pair_rows(ev, "random.json")
        (want,) = [w for w in full if w["other"] == r["other"]]
        assert {k: r[k] for k in want} == want  # every column, bitwise
        (d,) = [d for d in ev.to_dict()["pairs"] if d["other"] == r["other"]]
        assert {k: r[k] for k in PAIR_COLUMNS} == {k: d[k] for k in PAIR_COLUMNS}
        assert (r["q"], r["c_longi"]) == (ev.q, ev.c_longi)
        assert r["min_gap"] <= 5.0
    for r in rows:
        if r["error"]:
            assert "savgol smoothing needs uniform time steps" in r["error"]
            assert truth.get((r["ego"], r["other"]), 0) is None


def test_rows_carry_the_pair_steps_of_every_pair_considered():
    sc = scenario_from_dict(traffic(30, seed=3), "t.json")
    rows = near_rows(sc, 5.0, "t.json", "{}")
    n = len(sc.agents)
    assert rows[0]["_unit_steps"] == n * (n - 1) // 2 * 91  # every agent on every step
    assert [(r["ego"], r["other"]) for r in rows] == sorted(
        ((r["ego"], r["other"]) for r in rows), key=lambda k: (id_order(k[0]), id_order(k[1]))
    )
    assert all(id_order(r["ego"]) < id_order(r["other"]) for r in rows)
    assert all(r[k] is not None for r in rows for k in PAIR_COLUMNS[:5])


def test_far_pairs_get_no_geometry():
    """Two clusters 1 km apart: the tree lists no pair-step across them."""
    d = traffic(20, seed=4)
    for a in d["agents"][10:]:
        a["x"] = [x + 1000.0 for x in a["x"]]
    sc = scenario_from_dict(d, "t.json")
    found = scan(sc, 5.0)
    near_a = scan(scenario_from_dict({**d, "agents": d["agents"][:10]}, "a.json"), 5.0)
    near_b = scan(scenario_from_dict({**d, "agents": d["agents"][10:], "ego": "11"}, "b"), 5.0)
    assert found.listed == near_a.listed + near_b.listed
    assert found.exact == near_a.exact + near_b.exact
    assert found.exact < found.pair_steps / 10


def test_a_scene_with_no_near_pair_is_one_row_without_error():
    d = traffic(4, seed=5)
    for k, a in enumerate(d["agents"]):
        a["y"] = [y + 200.0 * k for y in a["y"]]
    (row,) = near_rows(scenario_from_dict(d, "t.json"), 5.0, "t.json", "{}")
    assert not row["error"] and not row["ego"] and not row["other"]
    assert row["_unit_steps"] == 6 * 91


def dense_traffic(seed: int, n: int = 48) -> dict:
    """A ``traffic`` scene on a small grid (near pairs abound), some tracks with
    holes in their samples (aligned as opponents by interpolation, not savgol
    egos), some arriving late or leaving early."""
    d = traffic(n, seed=seed, half=75.0)
    rng = np.random.default_rng(seed)
    for a in d["agents"]:
        keep = np.ones(len(a["t"]), bool)
        kind = rng.integers(6)
        if kind == 0:
            keep[rng.integers(5, 80) + np.arange(2)] = False  # a hole of 2 samples
        elif kind == 1:
            keep[: rng.integers(5, 60)] = False
        elif kind == 2:
            keep[rng.integers(30, 85) :] = False
        for f in ("t", "x", "y", "heading", "speed"):
            a[f] = [v for v, k in zip(a[f], keep, strict=True) if k]
    return d


# The batched rows' values against ``evaluate``: equal to within floating-point
# noise (1e-12 relative, 1e-12 absolute); the shared code makes them bit-identical
# today, the tolerance leaves room for a batch's rounding.
TOLERANCE = {"rel": 1e-12, "abs": 1e-12}


@pytest.mark.parametrize(
    "seed, changes",
    [(s, {}) for s in range(6)]
    + [(6, {"method": "exact"}), (7, {"smoothing": "none"}), (8, {"measures": False})],
)
def test_batched_rows_equal_evaluate_on_traffic(seed, changes):
    """Every near row of the batched path (one clock, the scan's geometry, one
    measures batch over every row pair) equals ``evaluate`` with that ego
    against every other agent, column by column."""
    sc = scenario_from_dict(dense_traffic(seed), "d.json").with_params(**changes)
    rows = near_rows(sc, 5.0, "d.json", "{}")
    ok = [r for r in rows if not r["error"]]
    assert len(ok) >= 10, "the scene has near pairs"
    full = {}
    for r in ok:
        if r["ego"] not in full:
            ev = evaluate(sc, ego=r["ego"])
            full[r["ego"]] = {w["other"]: w for w in pair_rows(ev, "d.json")}
        want = full[r["ego"]][r["other"]]
        assert set(r) >= set(want)
        for k, v in want.items():
            if isinstance(v, float) and math.isfinite(v):
                assert r[k] == pytest.approx(v, **TOLERANCE), (r["ego"], r["other"], k)
            else:
                assert r[k] == v, (r["ego"], r["other"], k)
    for r in rows:
        if r["error"]:
            assert "savgol smoothing needs uniform time steps" in r["error"]


@pytest.mark.parametrize("method", ["paper", "exact"])
@pytest.mark.parametrize("seed", range(3))
def test_a_step_without_geometry_is_never_a_near_pairs_maximum(seed, method):
    """The batched rows take Int only where the scan computed it; elsewhere a step
    is proven more than ``near`` apart, so its Int (evaluate's, at that step) is
    below -near, below the near pair's maximum (>= -near), and not an overlap:
    the maximum, its time, the min gap and the overlap seconds depend only on
    the computed steps, unless every step is far (then the pair is not near)."""
    from trajeval_viz.grid import PairBatch
    from trajeval_viz.scan import near_pairs

    sc = scenario_from_dict(dense_traffic(seed + 20), "d.json").with_params(method=method)
    near = 5.0
    found, _ = near_pairs(sc, near)
    grid = found.grid
    row = {a.id: k for k, a in enumerate(grid.agents)}
    ce, co, cg, cv, _cov = found.computed
    computed = set(zip(ce.tolist(), co.tolist(), cg.tolist(), strict=True))
    checked = skipped = 0
    for ego in sorted({a for a, _ in found.near}, key=id_order):
        mine = [o for a, o in found.near if a == ego]  # the row pairs (first orientation)
        ev = evaluate(sc, ego=ego, others=mine)
        for pr in ev.pairs:
            b = PairBatch.of(grid, np.array([row[ego]]), np.array([row[pr.other]]))
            known = np.array([(row[ego], row[pr.other], g) in computed for g in b.g.tolist()])
            assert b.counts[0] == pr.t.size and (grid.t[b.g] == pr.t).all()
            assert (pr.int[~known] < -near).all() and not pr.overlap[~known].any()
            assert pr.max_int >= -near and known[int(np.argmax(pr.int))]
            mine = (ce == row[ego]) & (co == row[pr.other])
            values = dict(zip(cg[mine].tolist(), cv[mine].tolist(), strict=True))
            assert [values[g] for g in b.g[known].tolist()] == pr.int[known].tolist()
            checked += 1
            skipped += int((~known).sum())
    assert checked >= 10 and skipped > 0


@pytest.mark.parametrize(
    "seed, changes",
    [(s, {}) for s in range(3)] + [(3, {"method": "exact"}), (4, {"method": "paper-literal"})],
)
def test_ego_rows_equal_evaluate_with_geometry_where_it_counts(seed, changes):
    """``--pairs ego`` rows (scan.ego_pairs: the method's geometry only at the steps
    a pair's summaries can depend on) equal ``pair_rows(evaluate(...))`` for every
    ego of dense traffic and of a random scene, column by column (TOLERANCE)."""
    from trajeval_viz.batch import ego_pair_rows
    from trajeval_viz.scan import ego_pairs

    for d in (dense_traffic(seed + 40), random_scene(seed + 40)):
        sc = scenario_from_dict(d, "d.json").with_params(smoothing="none", **changes)
        for a in sc.actors[:12]:
            got = ego_pair_rows(ego_pairs(sc, a.id), "d.json", sc.params.method, "{}")
            want = pair_rows(evaluate(sc, ego=a.id), "d.json")
            assert [r["other"] for r in got] == [w["other"] for w in want]
            for r, w in zip(got, want, strict=True):
                for k, v in w.items():
                    if isinstance(v, float) and math.isfinite(v):
                        assert r[k] == pytest.approx(v, **TOLERANCE), (a.id, w["other"], k)
                    else:
                        assert r[k] == v, (a.id, w["other"], k)

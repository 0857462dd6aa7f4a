"""Continuous-time evaluation (issue 17): its cost, and the contacts samples miss.

1. The Argoverse 2 reference scenario: ``evaluate(method="exact", continuous=True)``
   against the plain ``evaluate(method="exact")``, alternated in one run (median
   of 9 rounds; target <= 3x). Skipped, with a message, without the data.
2. A swept set of coarse-step crossings (steps 0.25, 0.5, 0.75, 1 s; the crossing
   at 0.2, 0.5, 0.8 of a step; opponent at 20 and 40 m/s, straight or turning at
   0.4 rad/s; the opponent's zone edge from 2 m inside the ego zone's front to
   2 m past it; ttc_th 0.2 s, d_safe 0.5 m): how many contacts dense sampling
   at 1e-4 s finds, how many of them the sampled paper (N = 64) and exact methods
   miss (no overlapping sample), and how many ``continuous=True`` finds.

    python benchmarks/continuous.py
"""

from __future__ import annotations

import math

import numpy as np
from common import AV2, alternated_medians

from trajeval_viz.evaluation import evaluate
from trajeval_viz.safety.exact import exact_interaction
from trajeval_viz.safety.zone import safety_zone
from trajeval_viz.scenario import load_scenario, scenario_from_dict

TTC, DSAFE, DENSE = 0.2, 0.5, 1e-4


def av2() -> None:
    if not AV2.exists():
        print(f"Argoverse 2: skipped (no data at {AV2})")
        return
    sc = load_scenario(AV2)
    times = alternated_medians(
        {
            "exact": lambda: evaluate(sc, method="exact"),
            "continuous": lambda: evaluate(sc, method="exact", continuous=True),
        },
        repeats=9,
    )
    ev = evaluate(sc, method="exact", continuous=True)
    missed = sum(bool(p.missed_contact) for p in ev.pairs)
    ratio = times["continuous"] / times["exact"]
    print(
        f"Argoverse 2 ({len(ev.pairs)} pairs, {ev.t.size} steps): "
        f"exact {times['exact'] * 1e3:.1f} ms,"
        f" continuous {times['continuous'] * 1e3:.1f} ms = {ratio:.2f}x; missed contacts {missed}"
    )


def crossing(step, phase, margin, v_opp, omega):
    t = np.arange(0.0, 4.0 + 1e-9, step)
    tc = (np.floor(2.0 / step) + phase) * step
    ego_v = 8.0
    x_cross = ego_v * tc + 2.25 + TTC * ego_v + 0.9 + DSAFE + margin
    s = np.linspace(0.0, 1.0, 41)
    px, py = [], []
    for tk in t:
        tau = tc + (tk - tc) * s
        h = math.pi / 2 + omega * (tau - tc)
        px.append(x_cross + v_opp * np.trapezoid(np.cos(h), tau))
        py.append(v_opp * np.trapezoid(np.sin(h), tau))
    heading = np.mod(math.pi / 2 + omega * (t - tc) + math.pi, 2 * math.pi) - math.pi
    ego = {"t": t, "x": ego_v * t, "y": 0 * t, "heading": 0 * t, "speed": np.full(t.size, ego_v)}
    opp = {"t": t, "x": np.array(px), "y": np.array(py), "heading": heading, "speed": v_opp + 0 * t}
    return ego, opp


def dense_contact(ego, opp) -> bool:
    """Any overlap on a 1e-4 s grid, the model between samples written here."""
    t = ego["t"]
    ts = np.linspace(t[0], t[-1], int(round((t[-1] - t[0]) / DENSE)) + 1)
    k = np.clip(np.searchsorted(t, ts, side="right") - 1, 0, t.size - 2)
    u = (ts - t[k]) / (t[k + 1] - t[k])

    def zone(a):
        def blend(v):
            return v[k] + u * (v[k + 1] - v[k])

        dh = np.remainder(a["heading"][k + 1] - a["heading"][k] + math.pi, 2 * math.pi) - math.pi
        h = a["heading"][k] + u * dh
        return safety_zone(blend(a["x"]), blend(a["y"]), h, blend(a["speed"]), 4.5, 1.8, TTC, DSAFE)

    return bool(exact_interaction(zone(ego), zone(opp)).overlap.any())


def scenario(ego, opp):
    def agent(agent_id, a):
        return {"id": agent_id, "length": 4.5, "width": 1.8} | {
            k: [float(v) for v in a[k]] for k in ("t", "x", "y", "heading", "speed")
        }

    data = {
        "name": "crossing",
        "ego": "ego",
        "agents": [agent("ego", ego), agent("opp", opp)],
        "params": {"ttc_th": TTC, "d_safe": DSAFE},
    }
    return scenario_from_dict(data, "crossing")


def sweep() -> None:
    print("\ncoarse-step crossings: contacts found by dense 1e-4 s sampling, and by each check")
    print(f"{'step (s)':>8} {'cases':>6} {'dense':>6} {'paper missed':>13} {'exact missed':>13}"
          f" {'continuous found':>17} {'continuous only':>16}")  # fmt: skip
    totals = np.zeros(6, int)
    for step in (0.25, 0.5, 0.75, 1.0):
        row = np.zeros(6, int)
        for phase in (0.2, 0.5, 0.8):
            for v_opp in (20.0, 40.0):
                for omega in (0.0, 0.4):
                    for margin in (-2.0, -1.0, -0.3, 0.0, 0.5, 2.0):
                        ego, opp = crossing(step, phase, margin, v_opp, omega)
                        sc = scenario(ego, opp)
                        paper = evaluate(sc, method="paper", continuous=True).pair("opp")
                        exact = evaluate(sc, method="exact").pair("opp")
                        dense = dense_contact(ego, opp)
                        found = paper.first_contact_t is not None
                        row += (
                            1,
                            dense,
                            dense and not paper.overlap.any(),
                            dense and not exact.overlap.any(),
                            dense and found,
                            found and not dense,
                        )
        totals += row
        print(
            f"{step:>8} {row[0]:>6} {row[1]:>6} {row[2]:>13} {row[3]:>13} {row[4]:>17} {row[5]:>16}"
        )
    r = totals
    print(f"{'all':>8} {r[0]:>6} {r[1]:>6} {r[2]:>13} {r[3]:>13} {r[4]:>17} {r[5]:>16}")


if __name__ == "__main__":
    av2()
    sweep()

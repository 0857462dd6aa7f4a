"""Optimizer speed and quality on the default scenario, all measured in this run.

0. The cold default run (``tv.optimize(scenario)``: 40 particles x 60
   iterations, seed 0), repeated: median wall time on the bundled scenario
   (target <= 0.25 s) and on Argoverse 2 (target <= 0.6 s; when ../shared is
   present), with one ``evaluate()`` of the 40-particle swarms of that run.
1. The default budget (40 particles x 60 iterations) over 20 seeds: median wall
   time (target <= 1 s) and how many seeds find a feasible safe solution
   (max Int < 0, C_longi <= 0, C_lat <= 0; target >= 19 of 20).
2. The vectorized swarm against a per-particle loop of the same PSO (same
   seed, same result): speedup (no target since issue 16: it measures numpy's
   fixed cost per call against the cost per particle, not speed).
3. scipy's differential evolution on the same objective (vectorized), with its
   default budget (until converged, at most 1000 generations), with the
   PSO's evaluation budget and, with --long-de, 2,000 generations without a
   convergence tolerance: best Q and time.

    python benchmarks/optimize.py [--seeds 20] [--cold 9] [--no-de] [--long-de]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import trajeval_viz.data
from common import AV2, median_time
from scipy.optimize import differential_evolution

import trajeval_viz as tv
from trajeval_viz.optimization import PlanningProblem, PSOSettings, pso
from trajeval_viz.optimization.seeds import seed_profiles


def feasible(res) -> bool:
    a = res.to_dict()["after"]
    return a["max_int"] < 0 and a["c_longi"] <= 0 and a["c_lat"] <= 0


def cold_run(label: str, scenario, target: float, repeats: int) -> None:
    """The cold default ``tv.optimize(scenario)``, ``repeats`` times: median and range
    of the wall time against ``target``, and one evaluate() of its swarms."""
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        res = tv.optimize(scenario)
        walls.append(time.perf_counter() - start)
    med = statistics.median(walls)
    prob = PlanningProblem(scenario)
    swarms = [it.positions for it in res.history]

    def replay():
        for x in swarms:
            prob.evaluate(x)

    per = median_time(replay, repeats=5) / len(swarms)
    print(
        f"cold default run on the {label} (40 x 60, seed 0, {repeats} runs): median wall "
        f"{med:.3f} s (range {min(walls):.3f}-{max(walls):.3f}; target <= {target:g} s: "
        f"{'met' if med <= target else 'NOT met'}); one evaluate() of its "
        f"{len(swarms)} swarms {per * 1e3:.2f} ms"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3, help="runs of the swarm-vs-loop pair")
    parser.add_argument("--no-de", action="store_true")
    parser.add_argument(
        "--long-de", action="store_true", help="also run DE for 2,000 generations (minutes)"
    )
    parser.add_argument("--cold", type=int, default=9, help="repeats of the cold default run")
    args = parser.parse_args()
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)

    targets = [("bundled scenario", sc, 0.25)]
    if AV2.exists():
        targets.append(("Argoverse 2", tv.load_scenario(AV2), 0.6))
    else:
        print(f"(Argoverse 2 not found at {AV2}: its cold run is skipped)")
    for label, scenario, target in targets:
        cold_run(label, scenario, target, args.cold)

    runs = [tv.optimize(sc, seed=s) for s in range(args.seeds)]
    walls = [r.wall_time_s for r in runs]
    ok = sum(feasible(r) for r in runs)
    qs = [r.pso.best_value for r in runs]
    stops = [r.stop_duration for r in runs]
    vmins = [r.to_dict()["after"]["v_min"] for r in runs]
    print(
        f"default budget, {args.seeds} seeds: median wall {statistics.median(walls):.2f} s "
        f"(max {max(walls):.2f}), feasible safe {ok}/{args.seeds}, best Q median "
        f"{statistics.median(qs):.3f} (min {min(qs):.3f}), evaluations {runs[0].evaluations}"
    )
    print(
        f"  v_min <= 0.3 m/s in {sum(v <= 0.3 for v in vmins)}/{args.seeds}; "
        f"full stops (v < 0.1) in {sum(s > 0 for s in stops)}/{args.seeds}, "
        f"longest {max(stops):.1f} s"
    )

    prob = PlanningProblem(sc)
    settings = PSOSettings(seed=0)
    seeds = seed_profiles(prob)

    def batch(x):
        return prob.evaluate(x).q

    def loop(x):
        return np.array([prob.evaluate(xi[None, :]).q[0] for xi in x])

    fast_times, slow_times = [], []
    for _ in range(args.repeats):  # alternated, so that load changes hit both alike
        t0 = time.perf_counter()
        fast = pso(batch, prob.lower, prob.upper, settings, seeds)
        fast_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        slow = pso(loop, prob.lower, prob.upper, settings, seeds)
        slow_times.append(time.perf_counter() - t0)
    t_fast, t_slow = statistics.median(fast_times), statistics.median(slow_times)
    same = np.allclose(fast.best_position, slow.best_position)
    print(
        f"vectorized swarm {t_fast:.2f} s, per-particle loop {t_slow:.2f} s (medians of "
        f"{args.repeats}): speedup {t_slow / t_fast:.1f}x (same result: {same})"
    )
    # why the ratio is what it is: a fixed cost per call against a cost per particle
    final = fast.history[-1].positions
    one = median_time(lambda: prob.evaluate(final[:1]), repeats=21)
    all_ = median_time(lambda: prob.evaluate(final), repeats=21)
    print(
        f"  one evaluate() on the final swarm: 1 particle {one * 1e3:.2f} ms, "
        f"{len(final)} particles {all_ * 1e3:.2f} ms "
        f"({(all_ - one) / (len(final) - 1) * 1e6:.0f} us per extra particle)"
    )

    if args.no_de:
        return
    bounds = list(zip(prob.lower, prob.upper, strict=True))

    count = [0]

    def de_fn(x):  # scipy passes (D, S) when vectorized; count the candidates ourselves
        x = np.atleast_2d(x.T)
        count[0] += len(x)
        return prob.evaluate(x).q

    runs = [
        ("same budget", {"maxiter": max(1, fast.evaluations // (15 * prob.profile.size) - 1)}),
        ("scipy's default budget (maxiter 1000, tol 0.01)", {}),
    ]
    if args.long_de:
        runs.append(("2,000 generations, no tolerance", {"maxiter": 2000, "tol": 0, "atol": 0}))
    for label, kwargs in runs:
        count[0] = 0
        t0 = time.perf_counter()
        de = differential_evolution(
            de_fn, bounds, seed=0, vectorized=True, updating="deferred", polish=False, **kwargs
        )
        dt = time.perf_counter() - t0
        print(
            f"differential evolution, {label}: Q {de.fun:.3f} after {count[0]} evaluations "
            f"({de.nit} generations) "
            f"in {dt:.1f} s"
        )
    print(f"PSO default budget: best Q {fast.best_value:.3f} after {fast.evaluations} evaluations")


if __name__ == "__main__":
    main()

"""How far better pruning could raise the swarm-vs-loop speedup: a ceiling.

The speedup of one evaluate() of 40 particles over 40 evaluate() calls of one
particle is 40 (F + w) / (F + 40 w), F the fixed cost of a call and w the cost
per particle. Pruning in ``max_interaction`` lowers w. This script replays
the swarms of a default optimization (seed 0) through ``PlanningProblem.evaluate``
twice: as shipped, and with an *oracle* ``max_interaction`` that already knows
the answer: it still computes the circle bound of every pair and the
separating-axis bound of the pairs the circle bound cannot exclude (the least
any exact scheme must do to rule them out), then evaluates Int only for each
particle's maximising pair. Same values, so the oracle's speedup bounds what
any exact pruning with these bounds can reach.

    python benchmarks/pruning_ceiling.py [--repeats 9]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
import trajeval_viz.data

import trajeval_viz as tv
from trajeval_viz.optimization import PlanningProblem
from trajeval_viz.safety.bounds import circle_gap, interaction_upper_bound
from trajeval_viz.safety.interaction import interaction, may_beat

problem_module = sys.modules["trajeval_viz.optimization.problem"]
shipped = problem_module.max_interaction


class Oracle:
    """Answers the calls of max_interaction in the order a first pass recorded them."""

    def __init__(self) -> None:
        self.answers: list[tuple[np.ndarray, np.ndarray]] = []
        self.calls = 0

    def record(self, ego, opp, group, groups, samples=64, method="paper", at_least=None):
        value = interaction(ego, opp, samples, method).value
        best = np.full(groups, -np.inf) if at_least is None else np.array(at_least, float)
        np.maximum.at(best, group, value)
        raised = (value == best[group]) & (
            value > (-np.inf if at_least is None else np.asarray(at_least)[group])
        )
        _, first = np.unique(group[raised], return_index=True)  # one maximiser per group
        self.answers.append((np.flatnonzero(raised)[first], best))
        return best

    def answer(self, ego, opp, group, groups, samples=64, method="paper", at_least=None):
        winners, truth = self.answers[self.calls]
        self.calls += 1
        best = np.full(groups, -np.inf) if at_least is None else np.array(at_least, float)
        circles = circle_gap(ego, opp)
        open_ = np.flatnonzero(may_beat(np.where(circles > 0, -circles, np.inf), truth[group]))
        interaction_upper_bound(ego[open_], opp[open_])
        if winners.size:
            value = interaction(ego[winners], opp[winners], samples, method).value
            np.maximum.at(best, group[winners], value)
        return best


def per_call(prob: PlanningProblem, swarms: list[np.ndarray], fn, oracle: Oracle) -> float:
    """CPU time of one evaluate() call, averaged over the swarms (s), with ``fn`` as
    max_interaction."""
    problem_module.max_interaction = fn
    try:
        oracle.calls = 0
        start = time.process_time()
        for x in swarms:
            prob.evaluate(x)
        return (time.process_time() - start) / len(swarms)
    finally:
        problem_module.max_interaction = shipped


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    sc = tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO)
    res = tv.optimize(sc, seed=0)
    prob = PlanningProblem(sc)
    whole = [it.positions for it in res.history]
    single = [x[i : i + 1] for x in whole for i in range(0, len(x), 4)]
    size = len(whole[0])
    cases = {}
    for label, swarms in ((size, whole), (1, single)):
        oracle = Oracle()
        problem_module.max_interaction = oracle.record
        try:
            exact = [prob.evaluate(x).max_int for x in swarms]
        finally:
            problem_module.max_interaction = shipped
        for x, m in zip(swarms, exact, strict=True):  # the oracle pass is the same evaluation
            np.testing.assert_allclose(prob.evaluate(x).max_int, m, rtol=1e-9)
        cases[label] = (swarms, oracle)
    times: dict[tuple[int, int], list[float]] = {}
    for _ in range(args.repeats):  # alternated, so that load changes hit every case alike
        for label, (swarms, oracle) in cases.items():
            for k, fn in enumerate((shipped, oracle.answer)):
                times.setdefault((label, k), []).append(per_call(prob, swarms, fn, oracle))
    rows = {label: [statistics.median(times[label, k]) for k in (0, 1)] for label in cases}
    print(f"one evaluate() over the {len(whole)} swarms of a default run (CPU time, medians):")
    for k, name in enumerate(("as shipped", "oracle pruning")):
        t1, tp = rows[1][k], rows[size][k]
        w = (tp - t1) / (size - 1)
        print(
            f"  {name:15s} 1 particle {t1 * 1e3:.2f} ms, {size} particles {tp * 1e3:.2f} ms, "
            f"{w * 1e6:.0f} us per extra particle: speedup {size * t1 / tp:.1f}x"
        )


if __name__ == "__main__":
    main()

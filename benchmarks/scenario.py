"""Load + evaluate the Argoverse 2 scenario (AV against every other vehicle, 110
steps, paper method), after import. Target: <= 50 ms.

The baseline is the same evaluation with one interaction() call per pair (the
loop a user would write), measured in the same run. Medians of 7 runs.

    python benchmarks/scenario.py
"""

from __future__ import annotations

import numpy as np
from common import AV2, median_time, require_av2

from trajeval_viz.evaluation import align, evaluate
from trajeval_viz.safety import interaction, safety_zone
from trajeval_viz.scenario import load_scenario


def vehicles(sc) -> list[str]:
    return [a.id for a in sc.agents if a.type == "vehicle" and a.id != sc.ego]


def batched() -> float:
    sc = load_scenario(AV2)
    return evaluate(sc, others=vehicles(sc)).c_safe


def per_pair_loop() -> float:
    sc = load_scenario(AV2)
    p, ego = sc.params, sc.agent(sc.ego)
    ez = safety_zone(
        ego.x, ego.y, ego.heading, ego.speed, ego.length, ego.width, p.ttc_th, p.d_safe
    )
    worst = -np.inf
    for oid in vehicles(sc):
        o = sc.agent(oid)
        steps, x, y, h, v = align(o, ego.t)
        if steps.size:
            oz = safety_zone(x, y, h, v, o.length, o.width, p.ttc_th, p.d_safe)
            worst = max(worst, float(interaction(ez[steps], oz, p.samples, p.method).value.max()))
    return worst


def main() -> None:
    require_av2()
    sc = load_scenario(AV2)
    print(f"AV against {len(vehicles(sc))} vehicles, {sc.agent('AV').t.size} steps")
    fast = median_time(batched)
    slow = median_time(per_pair_loop)
    print(f"load + evaluate (batched):     {1e3 * fast:7.1f} ms   target <= 50 ms")
    print(f"load + per-pair loop baseline: {1e3 * slow:7.1f} ms   ratio {slow / fast:.1f}x")


if __name__ == "__main__":
    main()

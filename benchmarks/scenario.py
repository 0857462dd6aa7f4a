"""Load + evaluate the Argoverse 2 scenario (AV against every other vehicle, 110
steps, paper method), after import. Target: <= 50 ms.

The baseline is the same evaluation with one interaction() call per pair (the
loop a user would write), measured in the same run. Medians of 7 runs.

Then the CommonRoad, Waymo and ScenarioNet readers on ../shared/data (each part
skipped when its file is absent). Targets: load + evaluate the Waymo sample
(83 tracks, SDC against the 82 others) <= 100 ms; load alone <= 50 ms for the
Waymo sample and the largest CommonRoad file. Baselines, in the same rounds:
the parse alone (protobuf's Scenario.FromString of the record; xml.etree's
parse), i.e. what any reader of the file pays before building agents. Medians
of 15 alternated rounds.

    python benchmarks/scenario.py
"""

from __future__ import annotations

import numpy as np
from common import AV2, alternated_medians, median_time, require_av2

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


SHARED = AV2.parents[1]
WAYMO = SHARED / "waymo" / "motion_data_one_scenario.tfrecord"
SCENARIONET = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"
COMMONROAD = SHARED / "commonroad"


def readers() -> None:
    import xml.etree.ElementTree as ET

    from trajeval_viz.scenario.waymo import read_records
    from trajeval_viz.scenario.waymo_protos import scenario_pb2

    fns = {}
    if WAYMO.exists():
        record = bytes(read_records(WAYMO)[0])
        fns["Waymo: load + evaluate (target <= 100 ms)"] = lambda: evaluate(load_scenario(WAYMO))
        fns["Waymo: load (target <= 50 ms)"] = lambda: load_scenario(WAYMO)
        fns["Waymo: baseline, Scenario.FromString"] = lambda: scenario_pb2.Scenario.FromString(
            record
        )
    if COMMONROAD.exists():
        largest = max(COMMONROAD.glob("*.xml"), key=lambda f: f.stat().st_size)
        for f in sorted(COMMONROAD.glob("*.xml")):
            target = " (largest; target <= 50 ms)" if f == largest else ""
            fns[f"CommonRoad {f.stem}: load{target}"] = lambda f=f: load_scenario(f)
        fns[f"CommonRoad {largest.stem}: baseline, ET.parse"] = lambda: ET.parse(largest)
    if SCENARIONET.exists():
        fns["ScenarioNet: load"] = lambda: load_scenario(SCENARIONET)
    if not fns:
        print(f"(no CommonRoad, Waymo or ScenarioNet files in {SHARED})")
        return
    for label, seconds in alternated_medians(fns, repeats=15).items():
        print(f"{label:<58} {1e3 * seconds:7.1f} ms")


def main() -> None:
    readers()
    require_av2()
    sc = load_scenario(AV2)
    print(f"AV against {len(vehicles(sc))} vehicles, {sc.agent('AV').t.size} steps")
    fast = median_time(batched)
    slow = median_time(per_pair_loop)
    print(f"load + evaluate (batched):     {1e3 * fast:7.1f} ms   target <= 50 ms")
    print(f"load + per-pair loop baseline: {1e3 * slow:7.1f} ms   ratio {slow / fast:.1f}x")


if __name__ == "__main__":
    main()

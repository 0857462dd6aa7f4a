"""Batch throughput on Dask: pair-steps per second with 1 and 2 local workers on
the same input, and the scaling ratio. Cluster start-up is excluded (the clock
starts at the first task); the input is 60 copies of the Argoverse 2 scenario
(AV against all 57 other tracks, 110 steps) in a temporary folder.

    CI=1 python benchmarks/batch.py [--copies 60]
"""

from __future__ import annotations

import argparse
import logging
import shutil
import tempfile
import time
from pathlib import Path

from common import AV2, require_av2

from trajeval_viz.batch import run_batch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=60)
    args = parser.parse_args()
    require_av2()
    logging.getLogger("distributed").setLevel(logging.ERROR)
    work = Path(tempfile.mkdtemp())
    for k in range(args.copies):
        d = work / "in" / f"{k:03d}"
        d.mkdir(parents=True)
        shutil.copy(AV2, d / AV2.name)
    rates = {}
    for workers in (1, 2):
        out = work / f"results-{workers}.csv"
        first = []

        def progress(done, total, rows, first=first):
            if not first:
                first.append((time.perf_counter(), rows))

        counts = run_batch([work / "in"], out, workers=workers, progress=progress)
        end = time.perf_counter()
        t0, _ = first[0]
        # steps of the first scenario are excluded with its start-up
        steps = counts["pair_steps"] * (args.copies - 1) / args.copies
        rates[workers] = steps / (end - t0)
        print(
            f"{workers} worker(s): {counts['scenarios']} scenarios, {counts['rows']} rows, "
            f"{rates[workers]:,.0f} pair-steps/s"
        )
    print(f"scaling 1 -> 2 workers: {rates[2] / rates[1]:.2f}x")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()

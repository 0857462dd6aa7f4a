"""Batch throughput on Dask over Waymo shards: marginal pair-steps per second,
ego against all (``--pairs ego``) and every near pair (``--pairs all --near 5``),
with 1 and 2 local workers.

Two shards are written to a temporary folder: one of ``--records`` (default 120)
records and one of its first 4. Every 4th record is the Waymo sample
(../shared/data/waymo, 83 agents, read from there), the others synthetic scenes
of 128 agents on a grid of roads (``data/generate.py traffic``). Each batch is
timed whole, reading and cluster start-up included; the marginal rate is

    (pair-steps of the long shard - those of the short one) / (time long - time short)

so start-up cancels. Pair-steps count every pair considered (all pairs of the
scene for ``--pairs all``). Each figure is the median of ``--repeat`` runs. On a
shared machine the wall-clock rates fall with the load, so the same records are
also timed in CPU seconds of one process (``time.process_time``).

    CI=1 python benchmarks/batch.py [--records 120] [--repeat 1] [--modes ego,all]
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import tempfile
import time
from pathlib import Path

from trajeval_viz.data.generate import tfrecord, traffic, waymo_scenario

from trajeval_viz.batch import evaluate_file, run_batch, units
from trajeval_viz.scenario.waymo import read_records

WAYMO = Path(__file__).resolve().parents[2] / "shared/data/waymo/motion_data_one_scenario.tfrecord"
SHORT = 4


def records(n: int) -> list[bytes]:
    """``n`` records: the Waymo sample at every 4th, synthetic 128-agent scenes between."""
    if not WAYMO.exists():
        raise SystemExit(f"needs the Waymo sample at {WAYMO}")
    real = read_records(WAYMO)[0]
    return [
        real if k % 4 == 0 else waymo_scenario(traffic(128, seed=k), scenario_id=f"traffic{k}")
        for k in range(n)
    ]


def timed(shard: Path, out: Path, pairs: str, workers: int) -> tuple[float, int]:
    """Seconds and pair-steps of one whole batch run (a fresh output)."""
    out.unlink(missing_ok=True)
    start = time.perf_counter()
    counts = run_batch([shard], out, pairs=pairs, workers=workers)
    seconds = time.perf_counter() - start
    assert counts["failed"] == 0, counts
    return seconds, counts["pair_steps"]


def cpu_rate(shard: Path, pairs: str) -> tuple[float, int]:
    """Pair-steps per CPU second of this process over every record of ``shard`` but
    the first (its imports), reading included: what a worker does, without Dask and
    without the other processes' share of the CPU on a loaded machine."""
    work, _ = units([shard])
    evaluate_file(work[0][1], record=work[0][2], pairs=pairs)
    cpu, steps = 0.0, 0
    for _, path, record in work[1:]:
        start = time.process_time()
        rows = evaluate_file(path, record=record, pairs=pairs)
        cpu += time.process_time() - start
        steps += rows[0].get("_unit_steps") or sum(r.get("_steps") or 0 for r in rows)
    return steps / cpu, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=120)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--modes", default="ego,all")
    parser.add_argument("--workers", default="1,2")
    args = parser.parse_args()
    logging.getLogger("distributed").setLevel(logging.ERROR)
    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    work = Path(tempfile.mkdtemp())
    recs = records(args.records)
    long_shard, short_shard = work / "long.tfrecord", work / "short.tfrecord"
    long_shard.write_bytes(tfrecord(recs))
    short_shard.write_bytes(tfrecord(recs[:SHORT]))
    rates: dict[tuple[str, int], float] = {}
    for pairs in args.modes.split(","):
        for workers in (int(w) for w in args.workers.split(",")):
            runs = []
            for _ in range(args.repeat):
                t_long, s_long = timed(long_shard, work / "r.csv", pairs, workers)
                t_short, s_short = timed(short_shard, work / "r.csv", pairs, workers)
                runs.append(((s_long - s_short) / (t_long - t_short), t_long, t_short))
            rate, t_long, t_short = sorted(runs)[len(runs) // 2]
            rates[pairs, workers] = rate
            print(
                f"--pairs {pairs} ({'--near 5, ' if pairs == 'all' else ''}{workers} worker(s)): "
                f"{args.records} records {t_long:.1f} s, {SHORT} records {t_short:.1f} s, "
                f"marginal {rate:,.0f} pair-steps/s "
                f"({s_long - s_short:,} pair-steps; median of {args.repeat})"
            )
    for pairs in args.modes.split(","):
        rate, steps = cpu_rate(long_shard, pairs)
        print(
            f"--pairs {pairs}: {rate:,.0f} pair-steps per CPU second in one process, "
            f"reading included ({steps:,} pair-steps)"
        )
    for pairs in args.modes.split(","):
        if (pairs, 1) in rates and (pairs, 2) in rates:
            print(f"--pairs {pairs}: 2 workers / 1 worker {rates[pairs, 2] / rates[pairs, 1]:.2f}x")
    if ("ego", 1) in rates and ("all", 1) in rates:
        print(f"--pairs all / --pairs ego (1 worker): {rates['all', 1] / rates['ego', 1]:.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()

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
also timed in CPU seconds of one process (``time.process_time``), in
``--cpu-rounds`` fresh processes (the median is printed). ``--baseline DIR``
(a checkout of other code, e.g. ``git archive main | tar -x -C DIR``) runs the
same CPU-time rounds with ``PYTHONPATH=DIR``, alternating with this code's, and
prints the ratio of the medians. ``--workers 0`` skips the Dask runs. Each Dask
batch also says the marginal CPU per record it took in this process (scheduler,
client, writer) and in the workers: on N cores, N workers reach at most
N x workers / (workers + this process) times one worker's rate; and the cores
it obtained (that CPU over the marginal wall time). Linux's autogroup scheduling
shares the CPU between sessions, not processes: while other sessions run, a
second worker does not get this session a larger share (a busy loop got 0.54
to 0.65 cores alone and as two processes at a load of 6), so the 2-worker wall
ratio there measures the share, and the ceiling is the code's figure.

    CI=1 python benchmarks/batch.py [--records 120] [--repeat 1] [--modes ego,all]
        [--workers 1,2] [--cpu-rounds 3] [--baseline DIR]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from trajeval_viz.batch import evaluate_file, run_batch, units

WAYMO = Path(__file__).resolve().parents[2] / "shared/data/waymo/motion_data_one_scenario.tfrecord"
SHORT = 4


def records(n: int) -> list[bytes]:
    """``n`` records: the Waymo sample at every 4th, synthetic 128-agent scenes between."""
    from trajeval_viz.data.generate import traffic, waymo_scenario

    from trajeval_viz.scenario.waymo import read_records

    if not WAYMO.exists():
        raise SystemExit(f"needs the Waymo sample at {WAYMO}")
    real = read_records(WAYMO)[0]
    return [
        real if k % 4 == 0 else waymo_scenario(traffic(128, seed=k), scenario_id=f"traffic{k}")
        for k in range(n)
    ]


def cpu_seconds(who: int) -> float:
    """User + system CPU seconds of this process (``resource.RUSAGE_SELF``) or of its
    ended children (``RUSAGE_CHILDREN``: the workers, once their cluster closed)."""
    use = resource.getrusage(who)
    return use.ru_utime + use.ru_stime


def timed(shard: Path, out: Path, pairs: str, workers: int) -> tuple[float, int, float, float]:
    """Seconds and pair-steps of one whole batch run (a fresh output), and the CPU
    seconds it took in this process (scheduler, client, writer) and in the workers."""
    out.unlink(missing_ok=True)
    main, kids = cpu_seconds(resource.RUSAGE_SELF), cpu_seconds(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    counts = run_batch([shard], out, pairs=pairs, workers=workers)
    seconds = time.perf_counter() - start
    assert counts["failed"] == 0, counts
    main = cpu_seconds(resource.RUSAGE_SELF) - main
    return seconds, counts["pair_steps"], main, cpu_seconds(resource.RUSAGE_CHILDREN) - kids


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


def cpu_rounds(shard: Path, modes: list[str], rounds: int, baseline: str | None) -> None:
    """``rounds`` CPU-time rates (:func:`cpu_rate`) of each mode, each in a fresh
    process, alternating with the code of ``baseline`` (PYTHONPATH) when given;
    prints the medians, their ratio and the load."""
    codes = {"this code": None} | ({"baseline": baseline} if baseline else {})
    got: dict[tuple[str, str], list[float]] = {}
    for _ in range(rounds):
        for name, path in codes.items():
            env = dict(os.environ)
            if path:
                env["PYTHONPATH"] = str(Path(path).resolve())
            cmd = [sys.executable, __file__, "--cpu-of", str(shard), "--modes", ",".join(modes)]
            out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
            for mode, (rate, _steps) in json.loads(out.stdout.splitlines()[-1]).items():
                got.setdefault((name, mode), []).append(rate)
    for mode in modes:
        line = ", ".join(
            f"{name} median {statistics.median(got[name, mode]):,.0f} "
            f"({' '.join(f'{r:,.0f}' for r in got[name, mode])})"
            for name in codes
        )
        ratio = ""
        if baseline:
            now, before = (statistics.median(got[k, mode]) for k in ("this code", "baseline"))
            ratio = f"; ratio {now / before:.2f}x"
        print(
            f"--pairs {mode}: pair-steps per CPU second, {rounds} alternating rounds: {line}{ratio}"
        )
    print(f"load average after the CPU rounds: {os.getloadavg()[0]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=120)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--modes", default="ego,all")
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--cpu-rounds", type=int, default=3)
    parser.add_argument("--baseline", default=None)
    parser.add_argument("--cpu-of", default=None, help=argparse.SUPPRESS)  # one round's rates
    args = parser.parse_args()
    if args.cpu_of:
        rates = {m: cpu_rate(Path(args.cpu_of), m) for m in args.modes.split(",")}
        print(json.dumps(rates))
        return
    from trajeval_viz.data.generate import tfrecord

    logging.getLogger("distributed").setLevel(logging.ERROR)
    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    work = Path(tempfile.mkdtemp())
    recs = records(args.records)
    long_shard, short_shard = work / "long.tfrecord", work / "short.tfrecord"
    long_shard.write_bytes(tfrecord(recs))
    short_shard.write_bytes(tfrecord(recs[:SHORT]))
    if any(int(w) > 0 for w in args.workers.split(",")):  # Dask's imports: not in a timed run
        timed(short_shard, work / "r.csv", "ego", 1)
    rates: dict[tuple[str, int], float] = {}
    cpus: dict[tuple[str, int], tuple[float, float]] = {}
    for pairs in args.modes.split(","):
        for workers in (int(w) for w in args.workers.split(",") if int(w) > 0):
            runs = []
            for _ in range(args.repeat):
                t_long, s_long, m_long, w_long = timed(long_shard, work / "r.csv", pairs, workers)
                t_short, s_short, m_short, w_short = timed(
                    short_shard, work / "r.csv", pairs, workers
                )
                per = 1e3 / (args.records - SHORT)  # ms per record of the difference
                cpu = ((m_long - m_short) * per, (w_long - w_short) * per)
                cpu += ((cpu[0] + cpu[1]) / ((t_long - t_short) * per),)  # cores obtained
                runs.append(((s_long - s_short) / (t_long - t_short), t_long, t_short, cpu))
            rate, t_long, t_short, _ = sorted(runs)[len(runs) // 2]
            main_ms, workers_ms, cores = (
                statistics.median(r[3][k] for r in runs) for k in range(3)
            )
            rates[pairs, workers] = rate
            cpus[pairs, workers] = (main_ms, workers_ms)
            print(
                f"--pairs {pairs} ({'--near 5, ' if pairs == 'all' else ''}{workers} worker(s)): "
                f"{args.records} records {t_long:.1f} s, {SHORT} records {t_short:.1f} s, "
                f"marginal {rate:,.0f} pair-steps/s "
                f"({s_long - s_short:,} pair-steps; median of {args.repeat}); marginal CPU "
                f"per record: {main_ms:.1f} ms in this process, {workers_ms:.1f} ms in the "
                f"workers, {cores:.2f} cores obtained (load {os.getloadavg()[0]:.1f})"
            )
    cpu_rounds(long_shard, args.modes.split(","), args.cpu_rounds, args.baseline)
    for pairs in args.modes.split(","):
        if (pairs, 1) in rates and (pairs, 2) in rates:
            main_ms, workers_ms = cpus[pairs, 2]
            print(
                f"--pairs {pairs}: 2 workers / 1 worker {rates[pairs, 2] / rates[pairs, 1]:.2f}x; "
                f"on 2 free cores at most {2 * workers_ms / (workers_ms + main_ms):.2f}x "
                "(2 x workers / (workers + this process), CPU per record)"
            )
    if ("ego", 1) in rates and ("all", 1) in rates:
        print(f"--pairs all / --pairs ego (1 worker): {rates['all', 1] / rates['ego', 1]:.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()

"""The Waymo reader per record, in CPU time: the states read from the wire format
as arrays and the agents validated in one pass (``decode_record``, the default)
against protobuf's decode of every state and one validated agent each
(``decode_record(fast=False)``, the reader before), in the same process.

Records: the Waymo sample (../shared/data/waymo, 83 tracks, 91 steps) and
synthetic 128-agent scenes (``data/generate.py traffic``, as benchmarks/batch.py
mixes them), without the map (as a batch reads them) and with it. The two
readers alternate, ``--repeat`` times each per record; each figure is the median
CPU time (``time.process_time``) of one read, so the other processes of a loaded
machine count little. The CRC check of the framing (the same for both) is not
included.

    python benchmarks/waymo_reader.py [--repeat 31]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from trajeval_viz.data.generate import traffic, waymo_scenario

from trajeval_viz.scenario.waymo import decode_record, read_records

WAYMO = Path(__file__).resolve().parents[2] / "shared/data/waymo/motion_data_one_scenario.tfrecord"


def cpu_ms(record: bytes, fast: bool, with_map: bool) -> float:
    """CPU milliseconds of one read of ``record``."""
    start = time.process_time()
    decode_record("bench.tfrecord", record, 0, 1, with_map=with_map, fast=fast)
    return (time.process_time() - start) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=31)
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    records = {f"traffic(128, seed={s})": waymo_scenario(traffic(128, seed=s)) for s in (1, 2)}
    if WAYMO.exists():
        records = {"Waymo sample (83 tracks)": read_records(WAYMO)[0]} | records
    else:
        print(f"(the Waymo sample is not at {WAYMO}: synthetic records only)")
    for name, record in records.items():
        for with_map in (False, True):
            times: dict[bool, list[float]] = {True: [], False: []}
            for _ in range(args.repeat):
                for fast in (False, True):
                    times[fast].append(cpu_ms(record, fast, with_map))
            old, new = (statistics.median(times[f]) for f in (False, True))
            print(
                f"{name}, {'with' if with_map else 'without'} the map: "
                f"before {old:.2f} ms, now {new:.2f} ms of CPU per record ({old / new:.1f}x; "
                f"medians of {args.repeat})"
            )
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()

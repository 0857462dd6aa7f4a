"""Recording the Argoverse 2 scenario (58 tracks x 110 steps) to .rrd, after import.
Target: <= 1 s of work.

The baseline logs the same zone outlines and Int(t) values with one ``rr.log``
per step and entity (the loop the columnar API replaces), in the same run.
Medians of 5 runs.

    CI=1 python benchmarks/recording.py
"""

from __future__ import annotations

import os
import tempfile
import uuid
from pathlib import Path

import rerun as rr
from common import AV2, median_time, require_av2

from trajeval_viz.drawing import outlines
from trajeval_viz.evaluation import evaluate
from trajeval_viz.recording import entity, lift, record
from trajeval_viz.scenario import load_scenario


def main() -> None:
    os.environ.setdefault("CI", "1")
    require_av2()
    out = Path(tempfile.mkdtemp()) / "av2.rrd"

    def columnar():
        ev = evaluate(load_scenario(AV2))
        record(ev, out, overwrite=True)

    def per_step():
        ev = evaluate(load_scenario(AV2))
        rec = rr.RecordingStream("baseline", recording_id=str(uuid.uuid4()))
        rec.save(out.with_suffix(".baseline.rrd"))
        for pair in ev.pairs:
            zones = lift(outlines(pair.other_zone)) if pair.t.size else []
            for k, t in enumerate(pair.t):
                rec.set_time("time", duration=float(t))
                rec.log(f"world/zones/{entity(pair.other)}", rr.LineStrips3D([zones[k]]))
                rec.log(f"int/{entity(pair.other)}", rr.Scalars(float(pair.int[k])))
        rec.flush()
        rec.disconnect()

    fast = median_time(columnar, repeats=5)
    slow = median_time(per_step, repeats=5)
    print(
        f"AV2 load + evaluate + record (columnar): {1e3 * fast:7.0f} ms   target <= 1000 ms; "
        f"file {out.stat().st_size / 1e6:.1f} MB"
    )
    print(
        f"per-step rr.log baseline (zones + Int only): {1e3 * slow:7.0f} ms   "
        f"ratio {slow / fast:.1f}x"
    )


if __name__ == "__main__":
    main()

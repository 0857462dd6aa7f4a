"""Exporting a playback (docs/export.md). Targets:

- the bundled scenario at 10 fps, 1280x720 (133 frames) as MP4: <= 10 s, whole
  process (``python -m trajeval_viz export``: start-up, load, evaluate, draw,
  encode), beside the whole process of ``evaluate`` on the same file (the
  baseline: what any command pays before drawing);
- the per-frame cost, split into drawing (the frame renderer) and encoding
  (colour conversion and H.264), and which dominates;
- the HTML replay of Argoverse 2: <= 20 MB; the GIF of 15 s: < 10 MB.

Medians of 3 runs (the machine is shared: compare the ratios, not the seconds).

    CI=1 python benchmarks/export.py
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import AV2, require_av2
from trajeval_viz.data import DEFAULT_SCENARIO

import trajeval_viz as tv
from trajeval_viz.export import clip_times, track_clip, write
from trajeval_viz.export.encode import write_mp4
from trajeval_viz.export.frames import FrameRenderer

RUNS = 3


def whole(*argv: str) -> tuple[float, float]:
    """Median wall time and CPU time (s) of ``python -m trajeval_viz ARGV`` in a fresh
    process (the CPU time is what a loaded machine does not stretch)."""
    wall, cpu = [], []
    for _ in range(RUNS):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "trajeval_viz", *argv], check=True,
                       capture_output=True)  # fmt: skip
        wall.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return statistics.median(wall), statistics.median(cpu)


def per_frame(clip, times) -> tuple[float, float, float, float]:
    """Median ms per 1280x720 frame of drawing and of encoding (colour conversion and
    H.264, without drawing), wall and CPU (all threads) each."""
    draw, encode, draw_cpu, encode_cpu = [], [], [], []
    n = len(times)
    for _ in range(RUNS):
        r = FrameRenderer(clip.evaluation, times, title=clip.title, subtitle=clip.subtitle)
        start, cpu = time.perf_counter(), time.process_time()
        frames = [r.image(i).copy() for i in range(n)]
        draw.append((time.perf_counter() - start) / n)
        draw_cpu.append((time.process_time() - cpu) / n)
        out = Path(tempfile.mkdtemp()) / "f.mp4"
        start, cpu = time.perf_counter(), time.process_time()
        write_mp4(iter(frames), out, 10.0, (1280, 720))
        encode.append((time.perf_counter() - start) / n)
        encode_cpu.append((time.process_time() - cpu) / n)
    return tuple(1e3 * statistics.median(v) for v in (draw, draw_cpu, encode, encode_cpu))


def main() -> None:
    require_av2()
    tmp = Path(tempfile.mkdtemp())
    mp4 = tmp / "bundled.mp4"
    export_s, export_cpu = whole("export", str(DEFAULT_SCENARIO), "--out", str(mp4), "--force")
    baseline_s, baseline_cpu = whole("evaluate", str(DEFAULT_SCENARIO))
    print(
        f"bundled MP4, 133 frames 1280x720, whole process: {export_s:.2f} s wall, "
        f"{export_cpu:.2f} s CPU (target <= 10 s); 'evaluate' alone {baseline_s:.2f} s wall, "
        f"{baseline_cpu:.2f} s CPU (ratio {export_s / baseline_s:.1f}x wall); "
        f"{mp4.stat().st_size / 1e6:.2f} MB"
    )
    clip = track_clip(tv.load_scenario(DEFAULT_SCENARIO), "original")
    times = clip_times(clip.evaluation.t, None, None, 10)
    draw, draw_cpu, encode, encode_cpu = per_frame(clip, times)
    top = "drawing" if draw_cpu > encode_cpu else "encoding"
    print(
        f"per frame: drawing {draw:.1f} ms wall / {draw_cpu:.1f} ms CPU, encoding {encode:.1f} "
        f"ms wall / {encode_cpu:.1f} ms CPU (x264's threads; in the export it overlaps the "
        f"next frame's drawing): {top} dominates"
    )
    av2 = track_clip(tv.load_scenario(AV2), "original")
    for name, c in (("bundled", clip), ("Argoverse 2", av2)):
        span = float(c.evaluation.t[-1] - c.evaluation.t[0])
        start = time.perf_counter()
        html = write(c, tmp / f"{name}.html", fps=10)
        html_s = time.perf_counter() - start
        gif = write(c, tmp / f"{name}.gif", fps=10)
        per_15 = gif.stat().st_size / span * 15 / 1e6
        print(
            f"{name}: HTML replay {html.stat().st_size / 1e6:.2f} MB in {html_s:.1f} s "
            f"(target <= 20 MB); GIF 800x450 {per_15:.2f} MB per 15 s (target < 10 MB)"
        )


if __name__ == "__main__":
    main()

"""Regenerate the README's frame of a video: ``trajeval-viz export`` of the bundled
scenario (1280x720, 10 fps), its frame at the worst moment decoded from the MP4
with PyAV (what a player shows, encoding included).

    python docs/images/export_frame.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import av
from trajeval_viz.data import DEFAULT_SCENARIO

import trajeval_viz as tv
from trajeval_viz.cli import main

OUT = Path(__file__).resolve().parent / "export-intersection-yield.png"

if __name__ == "__main__":
    clip = Path(tempfile.mkdtemp()) / "clip.mp4"
    assert main(["export", str(DEFAULT_SCENARIO), "--out", str(clip)]) == 0
    worst = tv.evaluate(tv.load_scenario(DEFAULT_SCENARIO)).worst.t_max_int
    with av.open(str(clip)) as c:
        frame = list(c.decode(video=0))[round(worst * 10)]  # one frame per 0.1 s from 0
    frame.to_image().save(OUT)
    print(f"wrote {OUT}")

"""Frames to a video file: H.264 MP4 through PyAV (FFmpeg's libraries, inside its
wheel), GIF through Pillow with one fixed palette (the debugger's colours and their
tints), so colours do not flicker from frame to frame.

Frames come as Pillow RGB images that may be redrawn in place after they are
handed over: each encoder takes what it needs before asking for the next one.
"""

from __future__ import annotations

from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from fractions import Fraction
from pathlib import Path

import numpy as np
from PIL import Image

from ..palette import CANDIDATE, EGO, GAP, J_LAT, J_LONG, MAP, OPPONENTS, OPTIMIZED, OVERLAP, tint

X264_PRESET = "veryfast"  # measured in benchmarks/export.py: the encoder is not what dominates
X264_CRF = 20  # quality (lower: better, larger); 20 keeps thin lines and text crisp
GIF_MAX_FPS = 50.0  # a GIF's frame delay is in 1/100 s; browsers slow delays under 2/100 s


def _rgbx(img: Image.Image) -> np.ndarray:
    """The image's own pixel memory (H, W, 4) uint8, RGB and padding, without a copy
    (Pillow's Arrow export)."""
    import pyarrow as pa

    buf = pa.array(img).buffers()[-1]
    return np.frombuffer(buf, np.uint8).reshape(img.height, img.width, 4)


def write_mp4(frames: Iterable[Image.Image], path: Path, fps: float, size: tuple[int, int]):
    """Encode ``frames`` (``size`` = (W, H), both even) as H.264, yuv420p, ``fps``
    frames per second, to ``path``. The colour conversion and the encoding run in a
    second thread (they release the interpreter lock) while the next frame is drawn."""
    import av

    with av.open(str(path), mode="w", format="mp4") as container:
        stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1000))
        stream.width, stream.height = size
        stream.pix_fmt = "yuv420p"
        stream.options = {"preset": X264_PRESET, "crf": str(X264_CRF)}

        def encode(frame) -> None:
            yuv = frame.reformat(format="yuv420p") if frame is not None else None
            for packet in stream.encode(yuv):
                container.mux(packet)

        with ThreadPoolExecutor(1) as worker:
            pending = None
            for img in frames:
                frame = av.VideoFrame.from_ndarray(_rgbx(img), format="rgba")  # a copy
                if pending is not None:
                    pending.result()
                pending = worker.submit(encode, frame)
            if pending is not None:
                pending.result()
            worker.submit(encode, None).result()  # flush the encoder


def gif_palette() -> Image.Image:
    """A 'P' image whose palette holds the debugger's colours, each with tints
    towards white (antialiased edges, ghosts, fills), and a grey ramp (text, grid)."""
    base = [EGO, OPTIMIZED, OVERLAP, GAP, CANDIDATE, MAP, J_LONG, J_LAT, *OPPONENTS]
    colors = [tint(c, a) for c in base for a in (0.0, 0.2, 0.4, 0.6, 0.8)]
    colors += [(g, g, g) for g in np.linspace(0, 255, 256 - len(colors)).astype(int)]
    pal = Image.new("P", (1, 1))
    pal.putpalette([v for c in colors[:256] for v in c])
    return pal


def write_gif(frames: Iterable[Image.Image], path: Path, fps: float) -> None:
    """Each frame mapped to :func:`gif_palette` (no dithering: flat colours stay flat),
    looped, one frame every 1/``fps`` s (rounded to 1/100 s)."""
    pal = gif_palette()
    quantized = [img.quantize(palette=pal, dither=Image.Dither.NONE) for img in frames]
    if not quantized:
        raise ValueError("no frames to write")
    first, *rest = quantized
    first.save(
        path,
        format="GIF",
        save_all=True,
        append_images=rest,
        duration=round(1000 / fps / 10) * 10,
        loop=0,
        optimize=False,
    )

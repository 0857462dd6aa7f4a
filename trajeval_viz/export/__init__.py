"""Export a playback of an evaluation: an MP4 video, a GIF, or one self-contained
HTML file that replays the scene in a browser (docs/export.md).

:func:`write` takes a :class:`Clip` (what to show: an evaluation, its title, the
ghost track) and writes it to a file whose extension names the format. Every
check that can fail does before any work (:class:`ExportError`, one line); the
file is written under a temporary name in the same folder and renamed at the
end, so a failed or cancelled export leaves nothing behind.

    frames.py   the frame renderer (numpy, Pillow)
    encode.py   the MP4 (PyAV) and GIF (Pillow) encoders
    replay.py   the HTML replay (viser's scene serializer)
    bulk.py     one clip per row of a batch's results (``top --export``)
"""

from __future__ import annotations

import importlib.util
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..palette import EGO, OPTIMIZED, RGB

FORMATS = (".mp4", ".gif", ".html")
TRACKS = ("original", "optimized", "closed-loop")
MAX_FPS = 60.0
MIN_SIZE = (320, 180)  # px: below it the labels and the strip cannot be read
MAX_SIZE = (3840, 2160)
DEFAULT_SIZE = {".mp4": (1280, 720), ".gif": (800, 450), ".html": (1280, 720)}
Progress = Callable[[int, int], None]  # (frames done, frames in all)


class ExportError(ValueError):
    """An export that cannot be made as asked: one line naming the option."""


class Cancelled(Exception):
    """The export was cancelled; nothing was written."""


@dataclass(frozen=True)
class Clip:
    """What an export shows. ``evaluation``: of the shown ego track; ``title``,
    ``subtitle``: the title band's lines (scenario, ego, parameters; the decision);
    ``ghost``: the ego track not shown, drawn lighter (an Agent, or None);
    ``box``: the ground box (lo, hi) in m to frame (None: the ego and the worst
    opponent over the clip)."""

    evaluation: Any
    title: str
    subtitle: str
    ego_color: RGB = EGO
    ghost: Any = None
    ghost_color: RGB = EGO
    box: tuple[np.ndarray, np.ndarray] | None = None


def describe(ev, shown: str, base_params=None, arrives: bool | None = None) -> tuple[str, str]:
    """The title band of a clip of ``ev``: 'scenario · ego ID · SHOWN' (SHOWN: which
    track, e.g. 'original track'), and
    two lines: the parameters changed from ``base_params`` (default: the
    scenario's), and the decision sentence (``arrives``: whether the track reaches
    its goal, None for a record that simply ends)."""
    from ..decision import decision

    changes = ev.params.changes_from(base_params or ev.scenario.params)
    changed = (
        "parameters changed: "
        + ", ".join(f"{k} {_value(a)} → {_value(b)}" for k, (a, b) in changes.items())
        if changes
        else "the scenario's own parameters"
    )
    p = ev.params
    used = f"method {p.method}, TTC {p.ttc_th:g} s, d_safe {p.d_safe:g} m"
    title = f"{ev.scenario.name} · ego {ev.ego} · {shown}"
    return title, f"{changed} ({used})\n{decision(ev, arrives).sentence()}"


def _value(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def check_format(out: str | Path) -> str:
    """The extension of ``out`` (one of FORMATS), lower case."""
    suffix = Path(out).suffix.lower()
    if suffix not in FORMATS:
        raise ExportError(
            f"--out {out}: unknown extension {suffix or '(none)'!r}; use one of "
            f"{', '.join(FORMATS)}"
        )
    return suffix


def check_fps(fps: float, suffix: str) -> float:
    """``fps`` in (0, MAX_FPS] (a GIF: at most GIF_MAX_FPS)."""
    from .encode import GIF_MAX_FPS

    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise ExportError(f"--fps {fps:g}: must be > 0 and at most {MAX_FPS:g}")
    if suffix == ".gif" and fps > GIF_MAX_FPS:
        raise ExportError(f"--fps {fps:g}: a GIF plays at most {GIF_MAX_FPS:g} frames a second")
    return float(fps)


def parse_size(text: str) -> tuple[int, int]:
    """'1280x720' -> (1280, 720), checked by :func:`check_size`."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ExportError(f"--size {text}: not WIDTHxHEIGHT in pixels, e.g. 1280x720") from None
    return check_size((w, h))


def check_size(size: tuple[int, int]) -> tuple[int, int]:
    """A frame size (W, H): even (H.264's 4:2:0 colour), MIN_SIZE..MAX_SIZE."""
    w, h = size
    text = f"{w}x{h}"
    if w % 2 or h % 2:
        raise ExportError(f"--size {text}: width and height must be even (H.264, yuv420p)")
    if w < MIN_SIZE[0] or h < MIN_SIZE[1]:
        raise ExportError(f"--size {text}: too small to read; at least {MIN_SIZE[0]}x{MIN_SIZE[1]}")
    if w > MAX_SIZE[0] or h > MAX_SIZE[1]:
        raise ExportError(f"--size {text}: larger than {MAX_SIZE[0]}x{MAX_SIZE[1]}")
    return w, h


def clip_times(t: np.ndarray, t_from: float | None, t_to: float | None, fps: float) -> np.ndarray:
    """The frame times (s): one every 1/``fps`` from ``t_from`` (default: the track's
    start) while at most ``t_to`` (default: its end), within the track's times ``t``."""
    t0, t1 = float(t[0]), float(t[-1])
    a = t0 if t_from is None else float(t_from)
    b = t1 if t_to is None else float(t_to)
    for flag, v in (("--from", a), ("--to", b)):
        if not math.isfinite(v):
            raise ExportError(f"{flag} {v:g}: not a finite time")
        if not t0 - 1e-9 <= v <= t1 + 1e-9:
            raise ExportError(f"{flag} {v:g}: outside the ego's track, {t0:g}..{t1:g} s")
    if b <= a:
        raise ExportError(f"--from {a:g} --to {b:g}: the window is empty (--to must be later)")
    n = int(math.floor((b - a) * fps + 1e-6)) + 1
    return a + np.arange(n) / fps


def check_output(out: str | Path, overwrite: bool = False) -> Path:
    """``out``'s folder exists and it is not a folder; an existing file only with
    ``overwrite``."""
    out = Path(out)
    if out.is_dir():
        raise ExportError(f"--out {out}: is a folder, not a file")
    if not out.parent.is_dir():
        raise ExportError(f"--out {out}: the folder {out.parent} does not exist")
    if out.exists() and not overwrite:
        raise ExportError(f"--out {out}: exists; pass --force to overwrite it")
    return out


def temporary(out: Path) -> Path:
    """An empty file beside ``out`` to write into (so an unwritable folder fails
    before any work); renamed onto ``out`` when done."""
    try:
        fd, name = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".part")
    except OSError as err:
        raise ExportError(f"--out {out}: cannot write in {out.parent} ({err.strerror})") from None
    os.close(fd)
    return Path(name)


def write(
    clip: Clip,
    out: str | Path,
    *,
    t_from: float | None = None,
    t_to: float | None = None,
    fps: float = 10.0,
    size: tuple[int, int] | None = None,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write ``clip`` to ``out`` (.mp4, .gif or .html), one frame every 1/``fps`` s of
    playback from ``t_from`` to ``t_to`` (s; default: the ego's whole track), at
    ``size`` (W, H) px (default: DEFAULT_SIZE of the format; the HTML replay fills
    the browser window). ``progress(done, total)`` after each frame; when
    ``cancelled()`` turns true the export stops (:class:`Cancelled`) and leaves no
    file. Returns ``out``."""
    suffix = check_format(out)
    if suffix == ".mp4" and importlib.util.find_spec("av") is None:
        raise ExportError(f"--out {out}: MP4 needs PyAV: pip install 'trajeval-viz[export]'")
    fps = check_fps(fps, suffix)
    size = check_size(size or DEFAULT_SIZE[suffix])
    out = check_output(out, overwrite)
    times = clip_times(clip.evaluation.t, t_from, t_to, fps)
    tmp = temporary(out)
    try:
        if suffix == ".html":
            from .replay import write_html

            write_html(clip, times, tmp, _ticks(len(times), progress, cancelled))
        else:
            from . import encode

            frames = _frames(clip, times, size, progress, cancelled)
            if suffix == ".mp4":
                encode.write_mp4(frames, tmp, fps, size)
            else:
                encode.write_gif(frames, tmp, fps)
        mask = os.umask(0)
        os.umask(mask)
        tmp.chmod(0o666 & ~mask)  # as an ordinary new file (mkstemp makes it private)
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def _ticks(total: int, progress: Progress | None, cancelled) -> Callable[[int], None]:
    """A per-frame hook: reports progress, raises Cancelled when asked to stop."""

    def tick(done: int) -> None:
        if cancelled is not None and cancelled():
            raise Cancelled("export cancelled")
        if progress is not None:
            progress(done, total)

    return tick


def _frames(clip: Clip, times, size, progress, cancelled) -> Iterator:
    from .frames import FrameRenderer

    renderer = FrameRenderer(
        clip.evaluation,
        times,
        size,
        title=clip.title,
        subtitle=clip.subtitle,
        ghost=clip.ghost,
        ghost_color=clip.ghost_color,
        ego_color=clip.ego_color,
        box=clip.box,
    )
    tick = _ticks(len(times), progress, cancelled)
    for i in range(len(times)):
        tick(i)
        yield renderer.image(i)
    tick(len(times))


def track_clip(
    sc,
    track: str,
    others: list[str] | None = None,
    optimize: Callable | None = None,
    base_params=None,
    closed_loop: Callable | None = None,
) -> Clip:
    """The clip of ``sc``'s ego driving ``track``, against ``others`` (default: every
    agent): ``original`` (as recorded), ``optimized`` (``optimize(sc)``'s result,
    default :func:`trajeval_viz.optimize` with its default settings) or
    ``closed-loop`` (the track ``closed_loop(sc)`` executed, default
    :func:`trajeval_viz.replay` with its defaults). The recorded track is the ghost
    of the other two. The title names the parameters that differ from
    ``base_params`` (default: ``sc``'s)."""
    from ..evaluation import evaluate

    if track not in TRACKS:
        raise ExportError(f"--track {track}: not one of {', '.join(TRACKS)}")
    if track == "original":
        ev = evaluate(sc, others=others)
        return Clip(ev, *describe(ev, "original track", base_params))
    if track == "optimized":
        if optimize is None:
            from ..optimization import optimize
        result = optimize(sc)
        shown, name, arrives = result.scenario, "optimized track", result.reached_goal
    else:
        if closed_loop is None:
            from ..closed_loop import replay as closed_loop
        try:
            run = closed_loop(sc)
        except ValueError as err:
            raise ExportError(f"--track closed-loop: {err}") from None
        shown, arrives = sc.with_ego_track(run.executed), run.reached_goal
        name = f"closed-loop track ({run.prediction} prediction, a plan every {run.tick:g} s)"
    ev = evaluate(shown, others=others)
    title, subtitle = describe(ev, name, base_params, arrives)
    if track == "closed-loop":  # what the drive assumes, before the parameters
        oracle = "an oracle prediction (the logged futures), " if run.prediction == "log" else ""
        subtitle = (
            f"assumes {oracle}perfect tracking, non-reactive opponents, noise-free observation"
            f" · {subtitle}"
        )
    return Clip(ev, title, subtitle, OPTIMIZED, ghost=sc.agent(sc.ego), ghost_color=EGO)

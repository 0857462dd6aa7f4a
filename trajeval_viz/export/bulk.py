"""Clips of a batch's worst interactions: one MP4 per results row (``trajeval-viz
top RESULTS --export DIR``), centred on the row's worst moment, the ego against
that row's opponent, under the row's parameters. Each clip is one task, so a
Dask cluster can write them in parallel (its workers must see DIR)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from . import ExportError, check_fps, check_size, track_clip, write

WINDOW = 3.0  # s before and after the worst moment


def clip_name(rank: int, row: dict[str, Any]) -> str:
    """'03_intersection_yield_ego-ego_vs-opponent_t6.6s.mp4': rank, scenario file,
    ego, opponent and worst time, in characters safe in any file system."""
    stem = Path(str(row["scenario"])).name.split(".")[0]
    t = row.get("t_max_int")
    parts = [f"{rank:02d}", stem, f"ego-{row['ego']}", f"vs-{row['other']}"]
    parts += [f"t{t:.1f}s"] if t is not None else []
    return re.sub(r"[^A-Za-z0-9_.\-]", "_", "_".join(parts)) + ".mp4"


def check_window(window: float) -> float:
    if not window > 0:
        raise ExportError(f"--window {window:g}: must be > 0 s")
    return float(window)


def export_row(
    row: dict[str, Any], out: str, window: float = WINDOW, fps: float = 10.0, size=(1280, 720)
) -> str:
    """Write the clip of one results row to ``out``: the ego against the row's
    opponent, from ``window`` s before its worst time to ``window`` s after (within
    the ego's track). Returns ``out``; raises (ScenarioError, ExportError) when the
    row's scenario cannot be read or shown."""
    from ..scenario import load_scenario

    sc = load_scenario(str(row["scenario"]), ego=str(row["ego"]))
    changes = json.loads(row.get("params") or "{}")
    base = sc.params
    if changes:
        sc = sc.with_params(**changes)
    other = str(row["other"])
    sc.agent(other, "other")
    t = sc.agent(sc.ego).t
    mid = float(row.get("t_max_int") if row.get("t_max_int") is not None else t[0])
    t_from, t_to = max(mid - window, float(t[0])), min(mid + window, float(t[-1]))
    clip = track_clip(sc, "original", [other], base_params=base)
    write(clip, out, t_from=t_from, t_to=t_to, fps=fps, size=size)
    return out


def export_rows(
    rows: list[dict[str, Any]],
    folder: str | Path,
    *,
    window: float = WINDOW,
    fps: float = 10.0,
    size: tuple[int, int] = (1280, 720),
    client=None,
    overwrite: bool = False,
) -> list[tuple[Path, str | None]]:
    """One clip per row into ``folder`` (named by :func:`clip_name`), on the Dask
    ``client``'s workers if given, else here one after the other. Every name is
    checked free (unless ``overwrite``) before any is written. Returns (path,
    None) per clip written and (path, why) per clip that failed."""
    folder = Path(folder)
    check_window(window)
    check_fps(fps, ".mp4")
    check_size(size)
    if not folder.is_dir():
        raise ExportError(f"--export {folder}: not a folder")
    paths = [folder / clip_name(i, r) for i, r in enumerate(rows, 1)]
    taken = [p for p in paths if p.exists()]
    if taken and not overwrite:
        raise ExportError(f"--export: {taken[0]} exists; pass --force to overwrite it")
    for p in taken:
        p.unlink()
    args = [(r, str(p), window, fps, size) for r, p in zip(rows, paths, strict=True)]
    if client is not None:
        futures = [client.submit(_safe, *a, pure=False) for a in args]
        results = client.gather(futures)
    else:
        results = [_safe(*a) for a in args]
    return list(zip(paths, results, strict=True))


def _safe(*args) -> str | None:
    """:func:`export_row`, its failure as one line (a task never raises)."""
    try:
        export_row(*args)
        return None
    except Exception as err:  # noqa: BLE001 - one bad row must not stop the others
        return str(err) or type(err).__name__

"""One entry point for every scenario format."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from ..limits import MAX_FILE_MIB
from .errors import ScenarioError
from .model import Scenario
from .names import KNOWN, detect, is_av2_map
from .readers import BY_FORMAT

# in data/
BUNDLED = ("intersection_yield", "intersection_braking", "left_turn_profiles", "straight_road")
MAX_FILE_BYTES = MAX_FILE_MIB * 2**20


def _bare(path: str | Path) -> bool:
    """A name without folder or suffix, such as ``intersection_yield``."""
    p = Path(path)
    return str(path) == p.name and not p.suffix


def bundled(path: str | Path) -> Path | None:
    """The bundled scenario called ``path`` (a bare name such as
    ``"intersection_yield"``) when no file of that name exists, else None."""
    from ..data import DATA_DIR

    if str(path) not in BUNDLED or Path(path).exists():
        return None
    return DATA_DIR / f"{path}.json"


def load_scenario(path: str | Path, **options: Any) -> Scenario:
    """Load a scenario, detecting the format from the file; a bare name such as
    ``"intersection_yield"`` opens that bundled scenario (names: ``BUNDLED``).

    The reader is the one of ``readers.READERS`` that takes the file's name
    (``KNOWN``; the native JSON: docs/scenario-format.md). Options: ``ego``
    (an id; for AV2 also ``"focal"``), ``map_path`` (CSV and AV2), ``scenario``
    (Waymo: a scenario id or record index; default the first), and any
    parameter of :class:`~trajeval_viz.scenario.params.Params` as an override.
    """
    file = str(path)
    p = bundled(path) or Path(path)
    if not p.exists():
        hint = f" (bundled scenarios: {', '.join(BUNDLED)})" if _bare(path) else ""
        raise ScenarioError(file, "", "no such file" + hint)
    check_regular(p, file)
    fmt = detect(p)
    if fmt is None:
        raise ScenarioError(file, "", f"unknown format {p.suffix!r} (known: {KNOWN})")
    size = p.stat().st_size
    # a Waymo shard holds hundreds of scenarios and is read one record at a time:
    # the bound applies to each record (load_waymo's limit), not to the file
    if size > MAX_FILE_BYTES and "limit" not in BY_FORMAT[fmt].takes:
        raise ScenarioError(
            file, "", f"too large: {size / 2**20:.0f} MiB (scenario files up to {MAX_FILE_MIB} MiB)"
        )
    if fmt == "native" and is_av2_map(p):
        raise ScenarioError(file, "", "this is an Argoverse 2 map; open the scenario parquet")
    try:
        return _load(p, file, fmt, **options)
    except OSError as err:  # unreadable (permissions, I/O): the file it names, one line
        raise ScenarioError(err.filename or file, "", f"cannot read it ({err.strerror})") from None


def check_regular(p: Path, file: str, what: str = "scenario file") -> None:
    """Refuse a directory, and what is not a regular file (reading a FIFO or a
    device would block)."""
    if p.is_dir():
        raise ScenarioError(file, "", f"is a directory, not a {what}")
    if not p.is_file():
        raise ScenarioError(
            file, "", f"not a regular file (a pipe, device or socket), not a {what}"
        )


def _load(p: Path, file: str, fmt: str, **options: Any) -> Scenario:
    """The reader of ``fmt`` on ``p``, with the options of :func:`load_scenario`."""
    reader = BY_FORMAT[fmt]
    ego = options.pop("ego", None)
    map_path = options.pop("map_path", None)
    choice = options.pop("scenario", None)
    if choice is not None and "scenario" not in reader.takes:
        raise ScenarioError(file, "scenario", "only Waymo tfrecords hold several scenarios")
    if map_path is not None and "map_path" not in reader.takes:
        raise ScenarioError(file, "map_path", f"{fmt} scenarios carry their own map")
    if reader.default_ego and not ego:
        ego = reader.default_ego
    sc = reader.load(p, ego=ego, map_path=map_path, scenario=choice, limit=MAX_FILE_BYTES)
    if ego is not None and "ego" not in reader.takes:
        sc.agent(str(ego))
        sc = replace(sc, ego=str(ego))
    return sc.with_params(**options) if options else sc

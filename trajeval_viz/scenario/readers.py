"""The scenario readers, one row each: the file name it takes, a content check
for folder scans, its loader and the options the loader takes.

No numpy import (batch discovery and the command line's help read the table):
a loader's module is imported when a file is loaded.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def _opens_commonroad(f: Path) -> bool:
    """An XML file whose first 4 KiB open a ``<commonRoad`` element."""
    try:
        with f.open("rb") as fh:
            return b"<commonRoad" in fh.read(4096)
    except OSError:
        return True  # unreadable: let the evaluation report it


@dataclass(frozen=True)
class Reader:
    """One scenario format.

    format: its key (what ``names.detect`` answers); name: the dataset or
    format as users know it; suffix: the file suffix (lower case); loader:
    ``module:function`` in this package; takes: which of ego, map_path,
    scenario and limit (what ``load_scenario`` passes on) the loader accepts (a
    reader that takes no ``map_path`` carries its own map, one that takes
    ``scenario`` holds several scenarios, one that takes ``limit`` is read a
    record at a time and bounds each record, not the file); shards: the names
    it takes besides the suffix (a regular expression searched in the name),
    shard_names the same for messages; looks_like: the check of a file's
    content that a folder scan applies (other XML in a folder is not a
    CommonRoad scenario), or None; default_ego: the ego when none is given
    (None: the loader's own default).
    """

    format: str
    name: str
    suffix: str
    loader: str
    takes: tuple[str, ...] = ()
    shards: re.Pattern[str] | None = None
    shard_names: str = ""
    looks_like: Callable[[Path], bool] | None = None
    default_ego: str | None = None

    def matches(self, path: Path) -> bool:
        """Whether the name of ``path`` is one this reader takes."""
        if path.suffix.lower() == self.suffix:
            return True
        return self.shards is not None and self.shards.search(path.name) is not None

    def load(self, path: Path, **options: Any):
        """The loader on ``path`` with the ``options`` it takes (the others dropped)."""
        module, function = self.loader.split(":")
        load = getattr(importlib.import_module(module, __package__), function)
        return load(path, **{k: v for k, v in options.items() if k in self.takes})


READERS = (
    Reader("native", "native", ".json", ".native:load_native"),
    Reader(
        "interaction",
        "INTERACTION",
        ".csv",
        ".interaction_csv:load_interaction",
        takes=("ego", "map_path"),
    ),
    Reader(
        "av2",
        "Argoverse 2",
        ".parquet",
        ".argoverse2:load_av2",
        takes=("ego", "map_path"),
        default_ego="AV",
    ),
    Reader(
        "commonroad",
        "CommonRoad",
        ".xml",
        ".commonroad:load_commonroad",
        takes=("ego",),
        looks_like=_opens_commonroad,
    ),
    Reader(
        "waymo",
        "Waymo Open Motion",
        ".tfrecord",
        ".waymo:load_waymo",
        takes=("ego", "scenario", "limit"),
        # x.tfrecord and the dataset's shards x.tfrecord-00000-of-01000
        shards=re.compile(r"\.tfrecord(-\d{5}-of-\d{5})?$", re.IGNORECASE),
        shard_names=".tfrecord-NNNNN-of-NNNNN",
    ),
    Reader("scenarionet", "ScenarioNet", ".pkl", ".scenarionet:load_scenarionet", takes=("ego",)),
)
BY_FORMAT = {r.format: r for r in READERS}

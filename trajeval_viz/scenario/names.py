"""Which reader a file name asks for (no numpy import: batch discovery uses it),
from the table of readers (``readers.READERS``)."""

from __future__ import annotations

import re
from pathlib import Path

from .readers import BY_FORMAT, READERS

SUFFIXES = tuple(r.suffix for r in READERS)  # and the names of ``Reader.shards``
KNOWN = ", ".join(
    f"{r.suffix}{f' (and {r.shard_names})' if r.shard_names else ''} {r.name}" for r in READERS
)
HELP = ", ".join(f"{r.suffix} ({r.name})" for r in READERS)  # the command line's
# the end of a file name some reader takes, in any case (the app's uploads keep it)
ENDING = re.compile(
    "|".join(
        [re.escape(r.suffix) + "$" for r in READERS]
        + [r.shards.pattern for r in READERS if r.shards]
    ),
    re.IGNORECASE,
)


AV2_MAP = "log_map_archive_"  # an Argoverse 2 map's name begins so: log_map_archive_*.json


def is_av2_map(path: str | Path) -> bool:
    """An Argoverse 2 map's name (``log_map_archive_*``): JSON, but not a scenario."""
    return Path(path).name.startswith(AV2_MAP)


def is_tfrecord(path: str | Path) -> bool:
    """A Waymo tfrecord's name: ``x.tfrecord`` or a shard ``x.tfrecord-NNNNN-of-NNNNN``."""
    return BY_FORMAT["waymo"].matches(Path(path))


def detect(path: str | Path) -> str | None:
    """The format of ``path`` from its name (the first reader that takes it), or None."""
    p = Path(path)
    return next((r.format for r in READERS if r.matches(p)), None)

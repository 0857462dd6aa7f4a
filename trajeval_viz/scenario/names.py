"""Which reader a file name asks for (no numpy import: batch discovery uses it)."""

from __future__ import annotations

import re
from pathlib import Path

FORMATS = {
    ".json": "native",
    ".csv": "interaction",
    ".parquet": "av2",
    ".xml": "commonroad",
    ".tfrecord": "waymo",
    ".pkl": "scenarionet",
}
KNOWN = (
    ".json native, .csv INTERACTION, .parquet Argoverse 2, .xml CommonRoad, "
    ".tfrecord (and .tfrecord-NNNNN-of-NNNNN) Waymo Open Motion, .pkl ScenarioNet"
)
# ``x.tfrecord`` and the dataset's shards ``x.tfrecord-00000-of-01000``
TFRECORD_NAME = re.compile(r"\.tfrecord(-\d{5}-of-\d{5})?$", re.IGNORECASE)


def is_tfrecord(path: str | Path) -> bool:
    return TFRECORD_NAME.search(Path(path).name) is not None


def detect(path: str | Path) -> str | None:
    """The format of ``path`` from its name (``FORMATS``), or None."""
    p = Path(path)
    return "waymo" if is_tfrecord(p) else FORMATS.get(p.suffix.lower())

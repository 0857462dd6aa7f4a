"""Paths of the read-only reference data beside the checkout (../shared/data).

``needs_av2`` and ``needs_interaction`` mark the tests that read it. Without it
they skip with the reason; with ``TRAJEVAL_REQUIRE_SHARED=1`` (set by
``tests/conftest.py`` when ``CI`` is set, as ``.ci/run`` does) they fail, so a
CI run cannot pass without them. ``TRAJEVAL_DATA`` points elsewhere than
``../shared/data``.
"""

import os
from pathlib import Path

import pytest

_BESIDE = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SHARED = Path(os.environ.get("TRAJEVAL_DATA") or _BESIDE)
AV2_DIR = SHARED / "av2"
AV2_SCENARIO = AV2_DIR / "scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet"
AV2_MAP = AV2_DIR / "log_map_archive_0a1e6f0a-1817-4a98-b02e-db8c9327d151.json"
INTERACTION_CSV = SHARED / "interaction" / "vehicle_tracks_000.csv"
INTERACTION_OSM = SHARED / "interaction" / "TestScenarioForScripts.osm"
WAYMO = SHARED / "waymo" / "motion_data_one_scenario.tfrecord"


def required() -> bool:
    """Whether a missing reference file is a failure (CI) rather than a skip."""
    return os.environ.get("TRAJEVAL_REQUIRE_SHARED", "0").strip() not in ("", "0")


def missing_reason(path: Path, what: str) -> str | None:
    """None when ``path`` exists, else why the test cannot run ("required: ..."
    when a missing file is a failure)."""
    if Path(path).exists():
        return None
    reason = f"{what} not found at {path}"
    if required():
        return f"required: {reason} (TRAJEVAL_REQUIRE_SHARED=1, set on CI; 0 to skip)"
    return reason


needs_av2 = pytest.mark.shared_data(AV2_SCENARIO, f"Argoverse 2 reference data (in {AV2_DIR})")
needs_interaction = pytest.mark.shared_data(INTERACTION_CSV, "INTERACTION sample")
needs_waymo = pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")

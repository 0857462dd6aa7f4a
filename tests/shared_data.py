"""Paths of the read-only reference data beside the checkout (../shared/data)."""

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"
AV2_DIR = SHARED / "av2"
AV2_SCENARIO = AV2_DIR / "scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet"
AV2_MAP = AV2_DIR / "log_map_archive_0a1e6f0a-1817-4a98-b02e-db8c9327d151.json"
INTERACTION_CSV = SHARED / "interaction" / "vehicle_tracks_000.csv"
INTERACTION_OSM = SHARED / "interaction" / "TestScenarioForScripts.osm"

needs_av2 = pytest.mark.skipif(
    not AV2_SCENARIO.exists(), reason=f"Argoverse 2 reference data not found at {AV2_DIR}"
)
needs_interaction = pytest.mark.skipif(
    not INTERACTION_CSV.exists(), reason=f"INTERACTION sample not found at {INTERACTION_CSV}"
)

"""Scenarios the project generates and ships (installed as ``trajeval_viz.data``)."""

from pathlib import Path

DATA_DIR = Path(__file__).parent
DEFAULT_SCENARIO = DATA_DIR / "intersection_yield.json"

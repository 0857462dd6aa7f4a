"""Scenarios: the data model, the native JSON format and the dataset readers.

The names load on first use (``from trajeval_viz.scenario.errors import
ScenarioError`` does not import numpy)."""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Agent": ".model",
    "Lane": ".model",
    "MapData": ".model",
    "ParamError": ".params",
    "Params": ".params",
    "Scenario": ".model",
    "ScenarioError": ".errors",
    "load_scenario": ".load",
    "parse_assignments": ".params",
    "save_native": ".native",
    "scenario_from_dict": ".native",
    "scenario_to_dict": ".native",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

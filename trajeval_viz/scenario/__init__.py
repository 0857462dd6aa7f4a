"""Scenarios: the data model, the native JSON format and the dataset readers."""

from .errors import ScenarioError
from .load import load_scenario
from .model import Agent, Lane, MapData, Scenario
from .native import save_native, scenario_from_dict, scenario_to_dict
from .params import Params, parse_assignments

__all__ = [
    "Agent",
    "Lane",
    "MapData",
    "Params",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_assignments",
    "save_native",
    "scenario_from_dict",
    "scenario_to_dict",
]

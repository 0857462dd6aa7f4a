"""Default footprints (length, width in m) for sources that carry no sizes."""

from __future__ import annotations

# Argoverse 2 object types and INTERACTION agent types; typical dimensions
FOOTPRINTS: dict[str, tuple[float, float]] = {
    "vehicle": (4.5, 1.8),
    "car": (4.5, 1.8),
    "bus": (12.0, 2.5),
    "truck": (8.0, 2.5),
    "motorcyclist": (2.2, 0.8),
    "cyclist": (1.8, 0.6),
    "bicycle": (1.8, 0.6),
    "pedestrian": (0.6, 0.6),
    "pedestrian/bicycle": (0.6, 0.6),
    "riderless_bicycle": (1.8, 0.6),
    "static": (1.0, 1.0),
    "background": (1.0, 1.0),
    "construction": (1.0, 1.0),
    "unknown": (1.0, 1.0),
}
DEFAULT_FOOTPRINT = (1.0, 1.0)
# The agent types the readers give, as the files name them: the above, CommonRoad's
# obstacle types and Waymo's object types (ScenarioNet's, lower-cased, are among them)
KNOWN_TYPES = tuple(FOOTPRINTS) + (
    "parkedVehicle",
    "priorityVehicle",
    "motorcycle",
    "taxi",
    "train",
    "constructionZone",
    "roadBoundary",
    "building",
    "pillar",
    "median",
    "other",
    "unset",
)


def footprint(agent_type: str) -> tuple[float, float]:
    return FOOTPRINTS.get(agent_type.lower(), DEFAULT_FOOTPRINT)

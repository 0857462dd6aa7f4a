"""Argoverse 2 motion-forecasting scenarios (parquet) and their local vector maps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .footprints import footprint
from .model import Lane, MapData, Scenario, check_scenario, hold_still, make_agent
from .names import AV2_MAP
from .params import Params

COLUMNS = (
    "track_id",
    "object_type",
    "timestep",
    "position_x",
    "position_y",
    "heading",
    "velocity_x",
    "velocity_y",
    "focal_track_id",
)
RATE_HZ = 10.0
STATIC_TYPES = ("static", "background", "construction")  # objects that stand by their type


def load_av2(
    path: str | Path, ego: str | None = "AV", map_path: str | Path | None = None
) -> Scenario:
    """Read ``scenario_*.parquet``. ego: a track id, ``"AV"`` (default) or ``"focal"``.

    Sizes are not in the data: each agent takes the default footprint of its
    ``object_type`` (:mod:`trajeval_viz.scenario.footprints`). The map is the
    ``log_map_archive_*.json`` beside the file unless ``map_path`` names one.
    """
    file = str(path)
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise ScenarioError(
            file, "", "reading Argoverse 2 parquet needs pyarrow: pip install pyarrow"
        ) from None
    try:
        table = pq.read_table(path)
    except Exception as err:  # pyarrow raises several types for a damaged file
        raise ScenarioError(file, "", f"malformed parquet: {err}") from None
    missing = [c for c in COLUMNS if c not in table.column_names]
    if missing:
        raise ScenarioError(file, missing[0], f"missing column (need {', '.join(COLUMNS)})")
    cols = {c: table.column(c).to_numpy(zero_copy_only=False) for c in COLUMNS}
    track = cols["track_id"].astype(str)
    order = np.lexsort((cols["timestep"], track))
    track = track[order]
    starts = np.flatnonzero(np.r_[True, track[1:] != track[:-1]])
    ends = np.r_[starts[1:], track.size]
    agents = []
    for a, b in zip(starts, ends, strict=True):
        rows = order[a:b]
        kind = str(cols["object_type"][rows[0]])
        length, width = footprint(kind)
        vx, vy = cols["velocity_x"][rows].astype(float), cols["velocity_y"][rows].astype(float)
        agents.append(
            make_agent(
                file,
                f"track {track[a]}",
                track[a],
                cols["timestep"][rows] / RATE_HZ,
                cols["position_x"][rows],
                cols["position_y"][rows],
                length,
                width,
                heading=cols["heading"][rows],
                speed=np.hypot(vx, vy),
                agent_type=kind,
                rows=rows + 1,
            )
        )
    focal = str(cols["focal_track_id"][0]) if track.size else ""
    ego_id = focal if ego == "focal" else (ego or "AV")
    steps = np.unique(cols["timestep"]) / RATE_HZ
    agents = hold_still(agents, steps, str(ego_id), STATIC_TYPES)
    if map_path is None:
        beside = sorted(Path(path).parent.glob(f"{AV2_MAP}*.json"))
        map_path = beside[0] if beside else None
    name = Path(path).stem.removeprefix("scenario_")
    sc = Scenario(
        name=name,
        ego=str(ego_id),
        agents=tuple(agents),
        params=Params(smoothing="savgol"),
        map=load_av2_map(map_path) if map_path is not None else None,
        description=f"Argoverse 2 scenario {name}; focal track {focal}",
        source=file,
        format="av2",
    )
    return check_scenario(sc)


def load_av2_map(path: str | Path) -> MapData:
    """Lane segments (centreline, left/right boundaries) and drivable areas."""
    from .load import check_regular

    file = str(path)
    check_regular(Path(path), file, "map")
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        lanes = tuple(
            Lane(
                str(lid),
                _xy(seg["centerline"]),
                _xy(seg["left_lane_boundary"]),
                _xy(seg["right_lane_boundary"]),
            )
            for lid, seg in data.get("lane_segments", {}).items()
        )
        areas = tuple(_xy(a["area_boundary"]) for a in data.get("drivable_areas", {}).values())
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise ScenarioError(file, "", f"malformed Argoverse 2 map: {err!r}") from None
    return MapData(lanes, areas)


def _xy(points: list[dict]) -> np.ndarray:
    return np.array([[p["x"], p["y"]] for p in points], dtype=np.float64).reshape(-1, 2)

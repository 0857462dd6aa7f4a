"""The native JSON scenario format (docs/scenario-format.md, docs/scenario.schema.json)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..limits import MAX_DEPTH
from .errors import ScenarioError
from .model import Agent, Lane, MapData, Scenario, check_scenario, make_agent
from .params import Params, params_from_dict

TOP_FIELDS = {"name", "ego", "agents", "params", "path", "map", "description"}
AGENT_FIELDS = {"id", "type", "length", "width", "t", "x", "y", "heading", "speed"}
AGENT_REQUIRED = ("id", "length", "width", "t", "x", "y")
MAP_FIELDS = {"lanes", "areas"}
LANE_FIELDS = {"id", "centerline", "left", "right"}


def load_native(path: str | Path) -> Scenario:
    """Read a native JSON scenario; every problem is a :class:`ScenarioError`."""
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(file, "", f"not UTF-8 text ({err.reason})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ScenarioError(
            file, "", f"malformed JSON: {err.msg} at line {err.lineno} column {err.colno}"
        ) from None
    except RecursionError:
        raise ScenarioError(file, "", f"nested too deeply (at most {MAX_DEPTH} levels)") from None
    _check_depth(data, file)
    return scenario_from_dict(data, file)


def _check_depth(data: Any, file: str) -> None:
    """Refuse JSON nested deeper than ``MAX_DEPTH`` (the format needs 5), naming
    the first field that is too deep; iterative, so any depth is safe."""
    stack: list[tuple[Any, str, int]] = [(data, "", 1)]
    while stack:
        value, where, depth = stack.pop()
        if isinstance(value, dict):
            items = [(f"{where}.{k}" if where else str(k), v) for k, v in value.items()]
        elif isinstance(value, list):
            items = [(f"{where}[{i}]", v) for i, v in enumerate(value)]
        else:
            continue
        if depth > MAX_DEPTH:
            raise ScenarioError(file, where, f"nested too deeply (at most {MAX_DEPTH} levels)")
        stack += [(v, w, depth + 1) for w, v in items if isinstance(v, dict | list)]


def scenario_from_dict(data: Any, file: str) -> Scenario:
    if not isinstance(data, dict):
        raise ScenarioError(file, "", f"expected a JSON object, got {type(data).__name__}")
    _no_unknown(data, TOP_FIELDS, file, "")
    for key in ("name", "ego", "agents"):
        if key not in data:
            raise ScenarioError(file, key, "missing required field")
    name = _string(data["name"], file, "name")
    ego = _string(data["ego"], file, "ego")
    agents_raw = data["agents"]
    if not isinstance(agents_raw, list) or not agents_raw:
        raise ScenarioError(file, "agents", "expected a non-empty list of agents")
    agents = tuple(_agent(a, file, f"agents[{i}]") for i, a in enumerate(agents_raw))
    base = params_from_dict(data.get("params", {}), file)
    path = _points(data["path"], file, "path") if "path" in data else None
    sc = Scenario(
        name=name,
        ego=ego,
        agents=agents,
        params=base,
        path=path,
        map=_map(data["map"], file) if "map" in data else None,
        description=_string(data.get("description", ""), file, "description"),
        source=file,
        format="native",
    )
    return check_scenario(sc)


def _changed(params: Params) -> dict[str, Any]:
    default, mine = Params().to_dict(), params.to_dict()
    return {k: v for k, v in mine.items() if v != default[k]}


def _no_unknown(obj: dict, allowed: set[str], file: str, where: str) -> None:
    for key in obj:
        if key not in allowed:
            field = f"{where}.{key}" if where else key
            raise ScenarioError(
                file, field, f"unknown field (allowed: {', '.join(sorted(allowed))})"
            )


def _string(value: Any, file: str, where: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(file, where, f"expected a string, got {type(value).__name__} {value!r}")
    return value


def _number(value: Any, file: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(file, where, f"expected a number, got {type(value).__name__} {value!r}")
    return float(value)


def _numbers(value: Any, file: str, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise ScenarioError(file, where, f"expected a list of numbers, got {type(value).__name__}")
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ScenarioError(file, where, f"expected a number, got {type(v).__name__} {v!r}", i)
    return np.asarray(value, dtype=np.float64)


def _agent(raw: Any, file: str, where: str) -> Agent:
    if not isinstance(raw, dict):
        raise ScenarioError(file, where, f"expected an object, got {type(raw).__name__}")
    _no_unknown(raw, AGENT_FIELDS, file, where)
    for key in AGENT_REQUIRED:
        if key not in raw:
            raise ScenarioError(file, f"{where}.{key}", "missing required field")
    arrays = {
        k: _numbers(raw[k], file, f"{where}.{k}")
        for k in ("t", "x", "y", "heading", "speed")
        if k in raw
    }
    agent_id = raw["id"]
    if isinstance(agent_id, bool) or not isinstance(agent_id, str | int):
        raise ScenarioError(file, f"{where}.id", f"expected a string, got {agent_id!r}")
    return make_agent(
        file,
        where,
        str(agent_id),
        arrays["t"],
        arrays["x"],
        arrays["y"],
        _number(raw["length"], file, f"{where}.length"),
        _number(raw["width"], file, f"{where}.width"),
        heading=arrays.get("heading"),
        speed=arrays.get("speed"),
        agent_type=_string(raw.get("type", "car"), file, f"{where}.type"),
    )


def _points(raw: Any, file: str, where: str) -> np.ndarray:
    """``{"x": [...], "y": [...]}`` -> (K, 2)."""
    if not isinstance(raw, dict):
        raise ScenarioError(file, where, 'expected an object {"x": [...], "y": [...]}')
    _no_unknown(raw, {"x", "y"}, file, where)
    if "x" not in raw or "y" not in raw:
        raise ScenarioError(file, where, "needs both x and y")
    x, y = _numbers(raw["x"], file, f"{where}.x"), _numbers(raw["y"], file, f"{where}.y")
    if x.size != y.size:
        raise ScenarioError(file, f"{where}.y", f"has {y.size} values but x has {x.size}")
    for name, arr in (("x", x), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ScenarioError(file, f"{where}.{name}", "NaN or inf", int(bad[0]))
    return np.stack((x, y), axis=-1)


def _map(raw: Any, file: str) -> MapData:
    if not isinstance(raw, dict):
        raise ScenarioError(file, "map", "expected an object")
    _no_unknown(raw, MAP_FIELDS, file, "map")
    lanes = []
    for i, lane in enumerate(raw.get("lanes", [])):
        where = f"map.lanes[{i}]"
        if not isinstance(lane, dict) or "centerline" not in lane:
            raise ScenarioError(file, where, "expected an object with a centerline")
        _no_unknown(lane, LANE_FIELDS, file, where)
        lanes.append(
            Lane(
                str(lane.get("id", i)),
                _points(lane["centerline"], file, f"{where}.centerline"),
                *(
                    _points(lane[k], file, f"{where}.{k}") if k in lane else None
                    for k in ("left", "right")
                ),
            )
        )
    areas = tuple(_points(a, file, f"map.areas[{i}]") for i, a in enumerate(raw.get("areas", [])))
    return MapData(tuple(lanes), areas)


def _xy(points: np.ndarray) -> dict[str, list[float]]:
    return {
        "x": [round(float(v), 6) for v in points[:, 0]],
        "y": [round(float(v), 6) for v in points[:, 1]],
    }


def scenario_to_dict(sc: Scenario) -> dict[str, Any]:
    """The native JSON form of a scenario (round-trips through :func:`scenario_from_dict`)."""
    out: dict[str, Any] = {"name": sc.name, "ego": sc.ego}
    if sc.description:
        out["description"] = sc.description
    out["params"] = _changed(sc.params)
    if sc.path is not None:
        out["path"] = _xy(sc.path)
    out["agents"] = [
        {
            "id": a.id,
            "type": a.type,
            "length": a.length,
            "width": a.width,
            **{
                k: [round(float(v), 6) for v in getattr(a, k)]
                for k in ("t", "x", "y", "heading", "speed")
            },
        }
        for a in sc.agents
    ]
    if sc.map is not None:
        lanes = []
        for lane in sc.map.lanes:
            item: dict[str, Any] = {"id": lane.id, "centerline": _xy(lane.centerline)}
            for k in ("left", "right"):
                if getattr(lane, k) is not None:
                    item[k] = _xy(getattr(lane, k))
            lanes.append(item)
        out["map"] = {"lanes": lanes, "areas": [_xy(a) for a in sc.map.areas]}
    return out


def save_native(sc: Scenario, path: str | Path, overwrite: bool = False) -> None:
    """Write ``sc`` as native JSON; refuses to replace an existing file unless ``overwrite``."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; refusing to overwrite it")
    tmp = path.with_name(path.name + ".part")  # never a half-written file at ``path``
    try:
        tmp.write_text(json.dumps(scenario_to_dict(sc), indent=1) + "\n", encoding="utf-8")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)

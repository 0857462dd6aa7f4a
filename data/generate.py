"""Generate the bundled scenarios (synthetic; every number is set here).

    python -m trajeval_viz.data.generate [OUT_DIR]     (default: this folder)

Also writes two of them in the dataset layouts the readers take, for the README's
examples: ``examples/straight_road.csv`` (INTERACTION tracks; ids 1 ego, 2 leader,
3 overtaker) and ``examples/scenario_straight_road.parquet`` (Argoverse 2; the ego
is ``AV``, the overtaker the focal track). CI regenerates everything and checks
it equals the committed files.
"""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import numpy as np

from trajeval_viz.path import ReferencePath, clothoid_turn
from trajeval_viz.scenario.interaction_csv import VEHICLE_COLUMNS

LANE = 3.5  # m, lane width
CAR = (4.5, 1.8)  # m, length and width
DT = 0.1  # s
APPROACH = 8.0  # m of straight approach before the turn


def _round(values) -> list[float]:
    return [round(float(v), 4) for v in values]


def _xy(points: np.ndarray) -> dict[str, list[float]]:
    return {"x": _round(points[:, 0]), "y": _round(points[:, 1])}


def _track(agent_id: str, t, x, y, heading, speed, kind: str = "car") -> dict:
    return {
        "id": agent_id,
        "type": kind,
        "length": CAR[0],
        "width": CAR[1],
        "t": _round(t),
        "x": _round(x),
        "y": _round(y),
        "heading": _round(heading),
        "speed": _round(speed),
    }


def _along(
    path: ReferencePath, t: np.ndarray, speed: np.ndarray, agent_id: str, kind: str = "car"
) -> dict:
    """A track driving ``path`` with the speed profile ``speed(t)`` (trapezoidal s)."""
    s = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))]
    x, y, heading = path.pose(s)
    return _track(agent_id, t, x, y, heading, speed, kind)


def _cross_map(half: float = 60.0) -> dict:
    """A four-arm intersection of two-lane roads (right-hand traffic) at the origin."""
    lanes = []
    w = LANE / 2
    for name, (a, b) in {
        "westbound": ((half, w), (-half, w)),
        "eastbound": ((-half, -w), (half, -w)),
        "southbound": ((-w, half), (-w, -half)),
        "northbound": ((w, -half), (w, half)),
    }.items():
        a, b = np.array(a), np.array(b)
        d = (b - a) / np.linalg.norm(b - a)
        left = np.array([-d[1], d[0]]) * w
        lanes.append(
            {
                "id": name,
                "centerline": _xy(np.stack((a, b))),
                "left": _xy(np.stack((a + left, b + left))),
                "right": _xy(np.stack((a - left, b - left))),
            }
        )
    r = LANE  # road half-width
    area = np.array(
        [
            (half, r),
            (r, r),
            (r, half),
            (-r, half),
            (-r, r),
            (-half, r),
            (-half, -r),
            (-r, -r),
            (-r, -half),
            (r, -half),
            (r, -r),
            (half, -r),
        ]
    )
    return {"lanes": lanes, "areas": [_xy(area)]}


def left_turn_path() -> ReferencePath:
    """Westbound approach, then a 90-degree left turn onto the southbound lane:
    straight 8 m, clothoid 10 m to R = 10 m, arc, clothoid 10 m back, straight 20 m."""
    kmax = 0.1
    arc = (np.pi / 2 - kmax * 10.0) / kmax
    segments = [
        (APPROACH, 0.0, 0.0),
        (10.0, 0.0, kmax),
        (arc, kmax, kmax),
        (10.0, kmax, 0.0),
        (20.0, 0.0, 0.0),
    ]
    pts = clothoid_turn((0.0, 0.0), np.pi, segments)
    # place it so that the approach runs on y = +LANE/2 and the exit on x = -LANE/2
    pts = pts + np.array([-LANE / 2 - pts[-1, 0], LANE / 2 - pts[0, 1]])
    return ReferencePath(pts[::20])  # a point every metre


V_EGO, V_OPP = 4.0, 8.0  # m/s: the intersection's logged ego and opponent speeds


def _intersection_ego(path: ReferencePath) -> tuple[np.ndarray, dict, float]:
    """The logged ego's times, its track (the left turn at ``V_EGO``), and the
    opponent's start x: at ``V_OPP`` it reaches the conflict point (where the ego
    path crosses the eastbound lane centre) 2.5 s after the ego."""
    t_end = path.length / V_EGO
    t = np.arange(0.0, t_end + 1e-9, DT)
    if t[-1] < t_end - 1e-9:
        t = np.r_[t, t_end]
    ego = _along(path, t, np.full(t.size, V_EGO), "ego")
    s = np.linspace(0, path.length, 5000)
    x, y, _ = path.pose(s)
    k = int(np.argmin(np.abs(y + LANE / 2)))
    t_conflict = s[k] / V_EGO
    return t, ego, float(x[k] - V_OPP * (t_conflict + 2.5))


YIELD_HORIZON = 30.0  # s: intersection_yield's planning horizon


def intersection_yield() -> dict:
    """The paper's safety case: the ego turns left at an unsignalized intersection
    across the path of a human-driven opponent coming straight from the west."""
    path = left_turn_path()
    _, ego, x0 = _intersection_ego(path)
    # the opponent drives on for the whole planning horizon: a plan is judged
    # only while some opponent has data (optimization/problem.py, data_horizon)
    t = np.arange(0.0, YIELD_HORIZON + 1e-9, DT)
    opp = _track(
        "opponent",
        t,
        x0 + V_OPP * t,
        np.full(t.size, -LANE / 2),
        np.zeros(t.size),
        np.full(t.size, V_OPP),
        "car",
    )
    return {
        "name": "intersection_yield",
        "description": "Synthetic. Unsignalized intersection: the ego (autonomous) approaches "
        "westbound and turns left across the eastbound lane, where a human-driven "
        "opponent arrives straight from the west at 8 m/s. Driven at constant "
        "4 m/s their safety zones overlap; the optimizer should make the ego yield.",
        "ego": "ego",
        "params": {
            "ttc_th": 1.5,
            "d_safe": 0.5,
            "horizon": YIELD_HORIZON,
            "v_max": 8.0,
            "a_min": -3.0,
            "a_max": 2.0,
        },
        "path": _xy(path.points),
        "agents": [ego, opp],
        "map": _cross_map(),
    }


T_BRAKE, BRAKE_S = 0.0, 5.0  # s: the braking opponent's raised-cosine stop from V_OPP


def intersection_braking() -> dict:
    """The intersection_yield junction, but the opponent brakes and stops well
    before it (a driver giving way): a planner that predicts it at constant
    velocity first yields, then goes once it sees it slow down."""
    path = left_turn_path()
    _, ego, x0 = _intersection_ego(path)
    t = np.arange(0.0, 20.0 + 1e-9, DT)
    u = np.clip((t - T_BRAKE) / BRAKE_S, 0.0, 1.0)  # peak deceleration pi V_OPP / (2 BRAKE_S)
    v = V_OPP * 0.5 * (1 + np.cos(np.pi * u))
    x = x0 + np.r_[0.0, np.cumsum(0.5 * (v[1:] + v[:-1]) * DT)]
    zeros = np.zeros(t.size)
    opp = _track("opponent", t, x, zeros - LANE / 2, zeros, v, "car")
    short = -LANE - (x[-1] + CAR[0] / 2)  # m between its front and the junction
    return {
        "name": "intersection_braking",
        "description": "Synthetic. The intersection_yield junction, but the opponent, "
        f"arriving from the west at 8 m/s, brakes from t = {T_BRAKE:g} s over "
        f"{BRAKE_S:g} s and stops {short:.0f} m before the junction, where it stands "
        "(it gives way). Predicted at constant velocity it first looks like it will "
        "cross; the closed loop (trajeval-viz replay) should yield first, then go once "
        "it sees it slow down.",
        "ego": "ego",
        "params": {
            "ttc_th": 1.5,
            "d_safe": 0.5,
            "horizon": 30.0,
            "v_max": 8.0,
            "a_min": -3.0,
            "a_max": 2.0,
        },
        "path": _xy(path.points),
        "agents": [ego, opp],
        "map": _cross_map(),
    }


def _smooth_dip(t: np.ndarray, centre: float, width: float) -> np.ndarray:
    """A raised-cosine bump of height 1 over [centre - width, centre + width]."""
    u = np.clip((t - centre) / width, -1.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * u))


def left_turn_profiles() -> dict:
    """One left-turn path driven with three speed profiles (labelled synthetic)."""
    path = left_turn_path()
    s_turn = APPROACH + 10.0 + 0.5 * ((np.pi / 2 - 1.0) / 0.1)  # middle of the arc
    agents = []
    for name, cruise, turn, width in (
        ("conservative", 5.0, 3.0, 8.0),
        ("balanced", 5.5, 3.5, 7.0),
        ("assertive", 8.0, 5.0, 3.0),
    ):
        t = np.arange(0.0, 30.0, DT)
        # iterate: the dip is centred on the time the profile reaches the turn
        centre = s_turn / turn
        for _ in range(20):
            speed = cruise - (cruise - turn) * _smooth_dip(t, centre, width)
            s = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * DT)]
            centre = float(np.interp(s_turn, s, t))
        speed = cruise - (cruise - turn) * _smooth_dip(t, centre, width)
        s = np.r_[0.0, np.cumsum(0.5 * (speed[1:] + speed[:-1]) * DT)]
        end = int(np.searchsorted(s, path.length)) + 1
        agents.append(_along(path, t[:end], speed[:end], name, "candidate"))
    return {
        "name": "left_turn_profiles",
        "description": "Synthetic. The intersection_yield left turn driven with three speed "
        "profiles (type 'candidate': alternative ego tracks to compare, never "
        "opponents): conservative (5 m/s, 3 m/s in the turn, slow braking), "
        "balanced (5.5 -> 3.5 m/s) and assertive (8 -> 5 m/s, braking late).",
        "ego": "balanced",
        "path": _xy(path.points),
        "agents": agents,
        "map": _cross_map(),
    }


def straight_road() -> dict:
    """Following and overtaking on a straight two-lane road (eastbound, y = 0 and 3.5)."""
    t = np.arange(0.0, 12.0 + 1e-9, DT)
    ego_v = 13.0 - 1.5 * _smooth_dip(t, 8.0, 3.0)  # closes on the leader, then eases off
    ego_x = np.r_[0.0, np.cumsum(0.5 * (ego_v[1:] + ego_v[:-1]) * DT)]
    lead_v = np.full(t.size, 10.0)
    lead_x = 45.0 + lead_v * t
    over_v = np.full(t.size, 17.0)
    over_x = -30.0 + over_v * t
    zeros = np.zeros(t.size)
    # the overtaker moves from the left lane back to the right lane between t = 6 and 9 s
    u = np.clip((t - 6.0) / 3.0, 0.0, 1.0)
    over_y = LANE * (1.0 - (3 * u**2 - 2 * u**3))
    over_heading = np.arctan2(np.gradient(over_y, t), over_v)
    half = 150.0
    lanes = [
        {"id": name, "centerline": _xy(np.array([[-50.0, y], [half + 100, y]]))}
        for name, y in (("right", 0.0), ("left", LANE))
    ]
    area = np.array(
        [(-50.0, -LANE / 2), (half + 100, -LANE / 2), (half + 100, 1.5 * LANE), (-50.0, 1.5 * LANE)]
    )
    overtaker_speed = np.hypot(over_v, np.gradient(over_y, t))
    return {
        "name": "straight_following_overtaking",
        "description": "Synthetic. Straight two-lane road: the ego follows a leader at 10 m/s "
        "while an overtaker at 17 m/s passes in the left lane and cuts back in.",
        "ego": "ego",
        "agents": [
            _track("ego", t, ego_x, zeros, zeros, ego_v),
            _track("leader", t, lead_x, zeros, zeros, lead_v),
            _track("overtaker", t, over_x, over_y, over_heading, overtaker_speed),
        ],
        "map": {"lanes": lanes, "areas": [_xy(area)]},
    }


def traffic(n: int = 128, seed: int = 0, steps: int = 91, half: float = 150.0) -> dict:
    """Synthetic, for scale tests: ``n`` agents on a grid of six roads (three along
    x, three along y, ``half`` m apart, a lane each way at +-1.75 m) in a ``2 half``
    m square, on ``steps`` steps of 0.1 s (Waymo's 9.1 s): a third parked along
    the kerbs (+-7 m), a sixth pedestrians walking the pavements (+-9.5 m), the
    rest cars in the lanes at constant speeds of 3 to 15 m/s. Ids ``1`` .. ``n``,
    the ego the first car."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps) * DT
    agents = []
    for k in range(n):
        role = ("parked", "car", "car", "parked", "car", "walker")[k % 6]
        road = int(rng.integers(2))  # along x (0) or along y (1)
        centre = half * float(rng.integers(-1, 2))  # which of the three roads
        sign = float(rng.choice((-1.0, 1.0)))  # direction, and with it the lane's side
        offset = centre - sign * {"parked": 7.0, "car": 1.75, "walker": 9.5}[role]
        speed = {"parked": 0.0, "car": rng.uniform(3, 15), "walker": rng.uniform(0.8, 1.6)}[role]
        along = rng.uniform(-half, half - speed * t[-1]) * sign + sign * speed * t
        x, y = (along, np.full(steps, offset)) if road == 0 else (np.full(steps, offset), along)
        heading = np.full(steps, (0.0 if sign > 0 else np.pi) + road * np.pi / 2)
        track = _track(str(k + 1), t, x, y, heading, np.full(steps, speed))
        if role == "walker":
            track |= {"type": "pedestrian", "length": 0.6, "width": 0.6}
        agents.append(track)
    return {
        "name": f"traffic_{n}_{seed}",
        "description": f"Synthetic. {n} agents on a grid of roads (scale tests).",
        "ego": "2",
        "agents": agents,
    }


SCENARIOS = {
    "intersection_yield.json": intersection_yield,
    "intersection_braking.json": intersection_braking,
    "left_turn_profiles.json": left_turn_profiles,
    "straight_road.json": straight_road,
}


INTERACTION_COLUMNS = VEHICLE_COLUMNS  # the reader's own layout, written back


def render(build) -> str:
    return json.dumps(build(), indent=1) + "\n"


def _samples(scenario: dict):
    """(agent index, agent, step index) for every sample of every agent."""
    for i, agent in enumerate(scenario["agents"]):
        for k in range(len(agent["t"])):
            yield i, agent, k


def interaction_csv(scenario: dict) -> str:
    """``scenario`` as an INTERACTION track file: track ids 1, 2, ... in agent order
    (the first is the reader's default ego), 10 Hz frames, velocities from speed and
    heading."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(INTERACTION_COLUMNS)
    for i, a, k in _samples(scenario):
        v, psi = a["speed"][k], a["heading"][k]
        t_ms = round(a["t"][k] * 1000)
        writer.writerow(
            [i + 1, t_ms // 100 + 1, t_ms, a["type"], a["x"][k], a["y"][k]]
            + [round(v * np.cos(psi), 4), round(v * np.sin(psi), 4), psi, a["length"], a["width"]]
        )
    return buf.getvalue()


def av2_table(scenario: dict, focal: str):
    """``scenario`` as an Argoverse 2 scenario table: the ego's track id is ``AV``,
    10 Hz time steps, object type vehicle (footprints come from the type)."""
    import pyarrow as pa

    rows = {name: [] for name in ("track_id", "object_type", "timestep", "position_x")}
    rows |= {name: [] for name in ("position_y", "heading", "velocity_x", "velocity_y")}
    for _, a, k in _samples(scenario):
        v, psi = a["speed"][k], a["heading"][k]
        rows["track_id"].append("AV" if a["id"] == scenario["ego"] else a["id"])
        rows["object_type"].append("vehicle")
        rows["timestep"].append(round(a["t"][k] * 10))
        rows["position_x"].append(a["x"][k])
        rows["position_y"].append(a["y"][k])
        rows["heading"].append(psi)
        rows["velocity_x"].append(round(v * np.cos(psi), 4))
        rows["velocity_y"].append(round(v * np.sin(psi), 4))
    rows["focal_track_id"] = [focal] * len(rows["track_id"])
    return pa.table(rows)


def _numbered(scenario: dict) -> list[tuple[int, dict]]:
    """(integer id, agent): the others 1, 2, ... in order, the ego the highest id
    (so a reader that found the ego by "lowest id" would be caught)."""
    others = [a for a in scenario["agents"] if a["id"] != scenario["ego"]]
    ego = [a for a in scenario["agents"] if a["id"] == scenario["ego"]]
    return list(enumerate(others + ego, start=1))


def _lines(scenario: dict) -> list[np.ndarray]:
    return [
        np.c_[lane["centerline"]["x"], lane["centerline"]["y"]]
        for lane in scenario.get("map", {}).get("lanes", [])
    ]


def commonroad_xml(scenario: dict, version: str = "2020a", planning_problem: bool = True) -> str:
    """``scenario`` as CommonRoad XML: agents as dynamic obstacles (2020a
    ``<dynamicObstacle>``, 2018b ``<obstacle><role>dynamic``) with ids from
    :func:`_numbered`, time steps of 0.1 s, and each map lane as a 3.5 m lanelet
    about its centre line; the planning problem starts at the ego's initial state."""
    import xml.etree.ElementTree as ET

    def sub(parent, tag, text=None, **attrs):
        e = ET.SubElement(parent, tag, {k: str(v) for k, v in attrs.items()})
        if text is not None:
            e.text = f"{text:.10g}" if isinstance(text, float) else str(text)
        return e

    def point(parent, x, y):
        p = sub(parent, "point")
        sub(p, "x", float(x))
        sub(p, "y", float(y))

    def state(parent, tag, a, k):
        s = sub(parent, tag)
        point(sub(s, "position"), a["x"][k], a["y"][k])
        for name, value in (
            ("orientation", float(a["heading"][k])),
            ("time", round(a["t"][k] / DT)),
            ("velocity", float(a["speed"][k])),
        ):
            sub(sub(s, name), "exact", value)
        return s

    root = ET.Element(
        "commonRoad",
        benchmarkID=scenario["name"],
        commonRoadVersion=version,
        timeStepSize=str(DT),
        author="trajeval-viz data/generate.py",
    )
    for i, line in enumerate(_lines(scenario), start=1000):
        lanelet = sub(root, "lanelet", id=i)
        d = np.gradient(line, axis=0)
        normal = np.c_[-d[:, 1], d[:, 0]] / np.hypot(d[:, 0], d[:, 1])[:, None]
        for tag, side in (("leftBound", 1), ("rightBound", -1)):
            bound = sub(lanelet, tag)
            for x, y in line + side * LANE / 2 * normal:
                point(bound, x, y)
    for oid, a in _numbered(scenario):
        if version == "2018b":
            obstacle = sub(root, "obstacle", id=oid)
            sub(obstacle, "role", "dynamic")
        else:
            obstacle = sub(root, "dynamicObstacle", id=oid)
        sub(obstacle, "type", a["type"])
        rect = sub(sub(obstacle, "shape"), "rectangle")
        sub(rect, "length", float(a["length"]))
        sub(rect, "width", float(a["width"]))
        state(obstacle, "initialState", a, 0)
        trajectory = sub(obstacle, "trajectory")
        for k in range(1, len(a["t"])):
            state(trajectory, "state", a, k)
    if planning_problem:
        ego = next(a for a in scenario["agents"] if a["id"] == scenario["ego"])
        problem = sub(root, "planningProblem", id=1)
        state(problem, "initialState", ego, 0)
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, "unicode") + "\n"


WAYMO_TYPES = {"car": 1, "vehicle": 1, "pedestrian": 2, "cyclist": 3}  # else 4, other


def waymo_scenario(scenario: dict, scenario_id: str = "", invalid: dict | None = None) -> bytes:
    """``scenario`` as a serialized Waymo Open Motion ``Scenario``: tracks with
    ids from :func:`_numbered` on the ego's time steps (states off those steps or in
    ``invalid[agent id]`` (step indices) marked invalid), the ego the SDC, map lanes
    as lane centres and areas as crosswalks."""
    from trajeval_viz.scenario.waymo_protos import map_pb2, scenario_pb2

    invalid = invalid or {}
    ego = next(a for a in scenario["agents"] if a["id"] == scenario["ego"])
    steps = np.asarray(ego["t"])
    msg = scenario_pb2.Scenario(scenario_id=scenario_id or scenario["name"])
    msg.timestamps_seconds.extend(steps.tolist())
    for index, (oid, a) in enumerate(_numbered(scenario)):
        track = msg.tracks.add(id=oid, object_type=WAYMO_TYPES.get(a["type"], 4))
        at = {round(float(t) / DT): k for k, t in enumerate(a["t"])}
        for j, t in enumerate(steps):
            k = at.get(round(float(t) / DT))
            if k is None or j in invalid.get(a["id"], ()):
                track.states.add(valid=False)
                continue
            v, psi = a["speed"][k], a["heading"][k]
            track.states.add(
                center_x=a["x"][k],
                center_y=a["y"][k],
                length=a["length"],
                width=a["width"],
                heading=psi,
                velocity_x=v * np.cos(psi),
                velocity_y=v * np.sin(psi),
                valid=True,
            )
        if a["id"] == scenario["ego"]:
            msg.sdc_track_index = index
    for i, line in enumerate(_lines(scenario)):
        feature = msg.map_features.add(id=i)
        feature.lane.polyline.extend(map_pb2.MapPoint(x=x, y=y) for x, y in line)
    for i, area in enumerate(scenario.get("map", {}).get("areas", []), start=100):
        feature = msg.map_features.add(id=i)
        feature.crosswalk.polygon.extend(
            map_pb2.MapPoint(x=x, y=y) for x, y in zip(area["x"], area["y"], strict=True)
        )
    return msg.SerializeToString(deterministic=True)


def tfrecord(records: list[bytes]) -> bytes:
    """TFRecord framing: uint64 length, masked CRC32C of it, the record, masked CRC32C."""
    import struct

    import google_crc32c

    def masked(data: bytes) -> int:
        crc = google_crc32c.value(data)
        return (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF

    out = bytearray()
    for rec in records:
        length = struct.pack("<Q", len(rec))
        out += length + struct.pack("<I", masked(length)) + rec + struct.pack("<I", masked(rec))
    return bytes(out)


def scenarionet_dict(scenario: dict) -> dict:
    """``scenario`` in ScenarioNet's unified layout (the dict a ``sd_*.pkl`` holds):
    track ids from :func:`_numbered` as strings, float32 states on the ego's time
    steps with a ``valid`` mask, the ego ``metadata.sdc_id``, lanes and areas as
    ``LANE_SURFACE_STREET`` and ``CROSSWALK`` map features."""
    ego = next(a for a in scenario["agents"] if a["id"] == scenario["ego"])
    steps = np.asarray(ego["t"])
    n = steps.size
    tracks = {}
    for oid, a in _numbered(scenario):
        at = {round(float(t) / DT): k for k, t in enumerate(a["t"])}
        rows = [at.get(round(float(t) / DT)) for t in steps]
        valid = np.array([k is not None for k in rows])
        pick = np.array([k if k is not None else 0 for k in rows])

        def col(key, pick=pick, valid=valid, a=a):
            return np.where(valid, np.asarray(a[key], float)[pick], 0.0).astype(np.float32)

        v, psi = col("speed"), col("heading")
        tracks[str(oid)] = {
            "type": "VEHICLE",
            "state": {
                "position": np.c_[col("x"), col("y"), np.zeros(n)].astype(np.float32),
                "length": np.where(valid, a["length"], 0.0).astype(np.float32),
                "width": np.where(valid, a["width"], 0.0).astype(np.float32),
                "height": np.where(valid, 1.5, 0.0).astype(np.float32),
                "heading": psi,
                "velocity": np.c_[v * np.cos(psi), v * np.sin(psi)].astype(np.float32),
                "valid": valid,
            },
            "metadata": {"track_length": n, "type": "VEHICLE", "object_id": str(oid)},
        }
        if a["id"] == scenario["ego"]:
            sdc = str(oid)
    features = {
        str(i): {"type": "LANE_SURFACE_STREET", "polyline": np.c_[line, np.zeros(len(line))]}
        for i, line in enumerate(_lines(scenario))
    }
    for i, area in enumerate(scenario.get("map", {}).get("areas", []), start=100):
        features[str(i)] = {"type": "CROSSWALK", "polygon": np.c_[area["x"], area["y"]]}
    return {
        "id": scenario["name"],
        "version": "v1.2",
        "length": n,
        "tracks": tracks,
        "dynamic_map_states": {},
        "map_features": features,
        "metadata": {
            "id": scenario["name"],
            "ts": steps.astype(np.float32),
            "sdc_id": sdc,
            "dataset": "trajeval-viz",
            "scenario_id": scenario["name"],
            "track_length": n,
        },
    }


def write_examples(out: Path) -> list[Path]:
    """The dataset-layout examples in ``out``/examples."""
    import pyarrow.parquet as pq

    folder = out / "examples"
    folder.mkdir(exist_ok=True)
    csv_path = folder / "straight_road.csv"
    csv_path.write_text(interaction_csv(straight_road()), encoding="utf-8")
    parquet_path = folder / "scenario_straight_road.parquet"
    pq.write_table(av2_table(straight_road(), focal="overtaker"), parquet_path)
    return [csv_path, parquet_path]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else Path(__file__).parent
    out.mkdir(parents=True, exist_ok=True)
    for name, build in SCENARIOS.items():
        (out / name).write_text(render(build), encoding="utf-8")
        print(out / name)
    for path in write_examples(out):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

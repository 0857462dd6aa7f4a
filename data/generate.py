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


def intersection_yield() -> dict:
    """The paper's safety case: the ego turns left at an unsignalized intersection
    across the path of a human-driven opponent coming straight from the west."""
    path = left_turn_path()
    v_ego, v_opp = 4.0, 8.0
    t_end = path.length / v_ego
    t = np.arange(0.0, t_end + 1e-9, DT)
    if t[-1] < t_end - 1e-9:
        t = np.r_[t, t_end]
    ego = _along(path, t, np.full(t.size, v_ego), "ego")
    # the conflict point: where the ego path crosses the eastbound lane centre
    s = np.linspace(0, path.length, 5000)
    x, y, _ = path.pose(s)
    k = int(np.argmin(np.abs(y + LANE / 2)))
    t_conflict = s[k] / v_ego
    x0 = x[k] - v_opp * (t_conflict + 2.5)  # the opponent is there 2.5 s after the ego
    opp = _track(
        "opponent",
        t,
        x0 + v_opp * t,
        np.full(t.size, -LANE / 2),
        np.zeros(t.size),
        np.full(t.size, v_opp),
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


SCENARIOS = {
    "intersection_yield.json": intersection_yield,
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

"""INTERACTION dataset track files (CSV) and their Lanelet2 OSM maps."""

from __future__ import annotations

import csv
import math
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .footprints import footprint
from .model import Lane, MapData, Scenario, check_scenario, hold_still, make_agent
from .params import Params

VEHICLE_COLUMNS = (
    "track_id",
    "frame_id",
    "timestamp_ms",
    "agent_type",
    "x",
    "y",
    "vx",
    "vy",
    "psi_rad",
    "length",
    "width",
)
PEDESTRIAN_COLUMNS = VEHICLE_COLUMNS[:8]  # pedestrian/bicycle files lack psi_rad, length, width
EARTH_RADIUS = 6378137.0  # m, WGS84 equatorial


def load_interaction(
    path: str | Path, ego: str | None = None, map_path: str | Path | None = None
) -> Scenario:
    """Read an INTERACTION ``*_tracks_*.csv``. The ego defaults to the first track.

    map_path: a Lanelet2 ``.osm`` map; by default the only ``.osm`` file beside
    the CSV, if there is exactly one.
    """
    file = str(path)
    rows = _read_rows(Path(path))
    tracks: dict[str, list[tuple[int, dict[str, str]]]] = defaultdict(list)
    for line, row in rows:
        tracks[row["track_id"]].append((line, row))
    agents = []
    for track_id, items in tracks.items():
        items.sort(key=lambda item: _float(item[1], "timestamp_ms", file, item[0]))
        lines = np.array([line for line, _ in items])
        col = {
            k: np.array([_float(r, k, file, line) for line, r in items])
            for k in ("timestamp_ms", "x", "y", "vx", "vy")
            + (("psi_rad", "length", "width") if "psi_rad" in items[0][1] else ())
        }
        agent_type = items[0][1]["agent_type"]
        if "length" in col:
            length, width = float(col["length"][0]), float(col["width"][0])
        else:
            length, width = footprint(agent_type)
        heading = col.get("psi_rad")
        if heading is None:
            heading = np.arctan2(col["vy"], col["vx"])
        agents.append(
            make_agent(
                file,
                f"track {track_id}",
                track_id,
                col["timestamp_ms"] / 1000.0,
                col["x"],
                col["y"],
                length,
                width,
                heading=heading,
                speed=np.hypot(col["vx"], col["vy"]),
                agent_type=agent_type,
                rows=lines,
            )
        )
    if not agents:
        raise ScenarioError(file, "", "no track rows")
    if map_path is None:
        beside = sorted(Path(path).parent.glob("*.osm"))
        map_path = beside[0] if len(beside) == 1 else None
    ego_id = str(ego) if ego is not None else agents[0].id
    steps = np.unique(np.concatenate([a.t for a in agents]))
    sc = Scenario(
        name=Path(path).stem,
        ego=ego_id,
        agents=hold_still(agents, steps, ego_id),
        params=Params(smoothing="savgol"),
        map=load_lanelet2(map_path) if map_path is not None else None,
        source=file,
        format="interaction",
    )
    return check_scenario(sc)


def _read_rows(path: Path) -> list[tuple[int, dict[str, str]]]:
    file = str(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise ScenarioError(file, "", "empty file")
            header = [h.strip() for h in header]
            if tuple(header) not in (VEHICLE_COLUMNS, PEDESTRIAN_COLUMNS):
                missing = [c for c in PEDESTRIAN_COLUMNS if c not in header]
                extra = [c for c in header if c not in VEHICLE_COLUMNS]
                raise ScenarioError(
                    file,
                    "header",
                    f"not an INTERACTION track file (missing "
                    f"{missing or 'none'}, unknown {extra or 'none'})",
                )
            out = []
            for row in reader:
                line = reader.line_num
                if not row:
                    continue
                if len(row) != len(header):
                    raise ScenarioError(
                        file,
                        "row",
                        f"line {line} has {len(row)} fields, expected "
                        f"{len(header)} (truncated file?)",
                    )
                out.append((line, dict(zip(header, row, strict=True))))
    except UnicodeDecodeError as err:
        raise ScenarioError(file, "", f"not UTF-8 text ({err.reason})") from None
    except csv.Error as err:
        raise ScenarioError(file, "", f"malformed CSV: {err}") from None
    return out


def _float(row: dict[str, str], key: str, file: str, line: int) -> float:
    try:
        value = float(row[key])
    except ValueError:
        raise ScenarioError(
            file, key, f"expected a number, got {row[key]!r} (line {line})"
        ) from None
    if not math.isfinite(value):
        raise ScenarioError(file, key, f"NaN or inf (line {line})")
    return value


def load_lanelet2(path: str | Path) -> MapData:
    """Lanes (left/right boundaries, centreline) of a Lanelet2 OSM map.

    lat/lon are projected to local metres about the origin (0, 0), as the
    INTERACTION dataset's tools do (equirectangular, exact to mm at its extents).
    """
    from .load import check_regular

    file = str(path)
    check_regular(Path(path), file, "map")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ScenarioError(file, "", f"malformed OSM map: {err}") from None
    nodes = {}
    for n in root.iter("node"):
        lat, lon = math.radians(float(n.get("lat"))), math.radians(float(n.get("lon")))
        nodes[n.get("id")] = (EARTH_RADIUS * lon, EARTH_RADIUS * lat)
    ways = {
        w.get("id"): np.array(
            [nodes[nd.get("ref")] for nd in w.iter("nd") if nd.get("ref") in nodes]
        )
        for w in root.iter("way")
    }
    lanes = []
    for rel in root.iter("relation"):
        tags = {t.get("k"): t.get("v") for t in rel.iter("tag")}
        if tags.get("type") != "lanelet":
            continue
        members = {m.get("role"): ways.get(m.get("ref")) for m in rel.iter("member")}
        left, right = members.get("left"), members.get("right")
        if left is None or right is None or len(left) < 2 or len(right) < 2:
            continue
        lanes.append(Lane(rel.get("id"), centerline(left, right), left, right))
    return MapData(tuple(lanes), ())


def centerline(left: np.ndarray, right: np.ndarray, samples: int = 20) -> np.ndarray:
    """Mean of the two boundaries resampled at equal fractions of their lengths."""

    def resample(line):
        s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))))
        u = np.linspace(0, s[-1], samples)
        return np.stack((np.interp(u, s, line[:, 0]), np.interp(u, s, line[:, 1])), -1)

    return 0.5 * (resample(left) + resample(right))

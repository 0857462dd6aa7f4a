"""Waymo Open Motion Dataset ``Scenario`` protos in TFRecord files.

The framing (uint64 length, masked CRC32C of the length, the record, masked
CRC32C of the record) is read here with both CRCs checked; the record is
decoded by ``protobuf`` from the trimmed message definitions in
``waymo_protos/`` (the optional ``waymo`` extra: protobuf and google-crc32c).
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError
from .footprints import footprint
from .model import Lane, MapData, Scenario, check_scenario, make_agent
from .names import is_tfrecord  # noqa: F401 - the name test, here too
from .params import Params

EXTRA = "pip install 'trajeval-viz[waymo]'"
TYPES = {0: "unset", 1: "vehicle", 2: "pedestrian", 3: "cyclist", 4: "other"}
_MASK_DELTA = 0xA282EAD8
_HEADER = struct.Struct("<QI")
_FOOTER = struct.Struct("<I")


def _need(file: str):
    """The extra's modules (protobuf's Scenario class, crc32c), or a one-line error."""
    try:
        import google_crc32c
        from google.protobuf.message import DecodeError

        from .waymo_protos import scenario_pb2
    except ImportError as err:
        raise ScenarioError(
            file, "", f"reading Waymo tfrecords needs the 'waymo' extra ({err.name}): {EXTRA}"
        ) from None
    except Exception as err:  # noqa: BLE001 - protobuf runtime older than the generated code
        raise ScenarioError(
            file, "", f"the protobuf runtime does not fit the 'waymo' extra ({err}): {EXTRA}"
        ) from None
    return scenario_pb2, DecodeError, google_crc32c


def masked_crc(data: bytes | memoryview, crc32c) -> int:
    """TFRecord's masked CRC32C: rotate right by 15 bits, add a constant."""
    crc = crc32c.value(bytes(data))
    return (((crc >> 15) | (crc << 17)) + _MASK_DELTA) & 0xFFFFFFFF


def read_records(path: str | Path, crc32c=None) -> list[memoryview]:
    """The records of a TFRecord file, each CRC-checked; errors name the record index."""
    file = str(path)
    if crc32c is None:
        crc32c = _need(file)[2]
    data = memoryview(Path(path).read_bytes())
    out: list[memoryview] = []
    pos = 0
    while pos < len(data):
        i = len(out)
        if len(data) - pos < _HEADER.size:
            raise ScenarioError(
                file, "record", f"truncated: {len(data) - pos} bytes where a header needs 12", i
            )
        length, length_crc = _HEADER.unpack_from(data, pos)
        if masked_crc(data[pos : pos + 8], crc32c) != length_crc:
            raise ScenarioError(
                file, "record", "CRC mismatch in the length (damaged file or not a tfrecord)", i
            )
        body = pos + _HEADER.size
        end = body + length + _FOOTER.size
        if end > len(data):
            raise ScenarioError(
                file,
                "record",
                f"truncated: {length} bytes announced, {max(len(data) - body - 4, 0)} present",
                i,
            )
        payload = data[body : body + length]
        if masked_crc(payload, crc32c) != _FOOTER.unpack_from(data, body + length)[0]:
            raise ScenarioError(file, "record", "CRC mismatch in the data (damaged file)", i)
        out.append(payload)
        pos = end
    if not out:
        raise ScenarioError(file, "", "empty tfrecord (no records)")
    return out


def _decode(file: str, record: memoryview, index: int, pb, decode_error) -> Any:
    try:
        msg = pb.Scenario.FromString(bytes(record))
    except decode_error as err:
        raise ScenarioError(file, "record", f"not a Waymo Scenario ({err})", index) from None
    if not msg.tracks or not msg.timestamps_seconds:
        missing = "tracks" if not msg.tracks else "timestamps_seconds"
        raise ScenarioError(file, "record", f"not a Waymo Scenario (no {missing})", index)
    return msg


def _scenario_id(file: str, record: memoryview, index: int, pb, decode_error) -> str:
    return _decode(file, record, index, pb, decode_error).scenario_id


def load_waymo(path: str | Path, ego: str | None = None, scenario: str | int | None = None):
    """Read one ``Scenario`` of a Waymo Open Motion tfrecord.

    scenario: a scenario id or a record index (default 0, the first); an unknown
    one is an error listing those in the file. ego: a track id (default the
    ``sdc_track_index`` track).
    """
    file = str(path)
    pb, decode_error, crc32c = _need(file)
    records = read_records(path, crc32c)
    index = _choose(file, records, scenario, pb, decode_error)
    msg = _decode(file, records[index], index, pb, decode_error)
    t = np.asarray(msg.timestamps_seconds, dtype=np.float64)
    tracks = msg.tracks
    for k, track in enumerate(tracks):
        if len(track.states) != t.size:
            raise ScenarioError(
                file,
                f"record[{index}].tracks[{k}] (id {track.id}).states",
                f"has {len(track.states)} states for {t.size} timestamps",
            )
    # every state of every track in one array (one pass over the messages)
    grid = np.array(
        [
            (s.center_x, s.center_y, s.heading, s.velocity_x, s.velocity_y, s.length, s.width)
            for track in tracks
            for s in track.states
        ],
        dtype=np.float64,
    ).reshape(len(tracks), t.size, 7)
    valid = np.fromiter(
        (s.valid for track in tracks for s in track.states),
        dtype=bool,
        count=grid.shape[0] * t.size,
    ).reshape(len(tracks), t.size)
    sdc = str(tracks[msg.sdc_track_index].id) if 0 <= msg.sdc_track_index < len(tracks) else ""
    agents = []
    for k, track in enumerate(tracks):
        ok = valid[k]
        if not ok.any():
            continue  # a track with no valid state is not an agent
        rows = grid[k, ok]
        kind = TYPES.get(track.object_type, "other")
        length, width = _middle(rows[:, 5]), _middle(rows[:, 6])
        if not (length > 0 and width > 0):
            length, width = footprint(kind)
        agents.append(
            make_agent(
                file,
                f"record[{index}].tracks[{k}] (id {track.id})",
                str(track.id),
                t[ok],
                rows[:, 0],
                rows[:, 1],
                length,
                width,
                heading=rows[:, 2],
                speed=np.hypot(rows[:, 3], rows[:, 4]),
                agent_type=kind,
            )
        )
    if not agents:
        raise ScenarioError(file, f"record[{index}].tracks", "no track has a valid state")
    if ego is None and not sdc:
        raise ScenarioError(
            file,
            f"record[{index}].sdc_track_index",
            f"{msg.sdc_track_index} is not a track index (0..{len(msg.tracks) - 1}); "
            "choose one with --ego",
        )
    sid = msg.scenario_id or f"record {index}"
    sc = Scenario(
        name=sid,
        ego=str(ego) if ego is not None else sdc,
        agents=tuple(agents),
        params=Params(smoothing="savgol"),
        map=_map(msg.map_features),
        description=(
            f"Waymo Open Motion scenario {sid} (record {index} of {len(records)}); "
            f"ego: {'the SDC' if ego is None else 'chosen'}"
        ),
        source=file,
        format="waymo",
    )
    return check_scenario(sc)


def _choose(file: str, records: list[memoryview], scenario, pb, decode_error) -> int:
    """The record index of ``scenario`` (an id, an index, or None for the first)."""
    if scenario is None:
        return 0
    text = str(scenario).strip()
    if isinstance(scenario, int) or text.isdigit():
        k = int(text)
        if 0 <= k < len(records):
            return k
    ids = [_scenario_id(file, r, i, pb, decode_error) for i, r in enumerate(records)]
    if text in ids:
        return ids.index(text)
    listed = ", ".join(f"{i}: {s}" for i, s in enumerate(ids[:20]))
    more = f", ... ({len(ids)} in all)" if len(ids) > 20 else ""
    raise ScenarioError(
        file, "scenario", f"no scenario {text!r} in this file (index: id {listed}{more})"
    )


def _middle(values: np.ndarray) -> float:
    """The median (upper middle for an even count) of a track's sizes."""
    return float(np.sort(values)[values.size // 2])


def _map(features) -> MapData | None:
    """Lane centres as lanes; road lines and edges as lane boundaries (a lane whose
    centre and left bound are the line, drawn in the boundary style); crosswalks
    as areas."""
    drawn = []  # (kind, id, points)
    for f in features:
        kind = f.WhichOneof("feature_data")
        if kind == "lane":
            drawn.append((kind, f.id, f.lane.polyline))
        elif kind in ("road_line", "road_edge"):
            drawn.append((kind, f.id, getattr(f, kind).polyline))
        elif kind == "crosswalk":
            drawn.append((kind, f.id, f.crosswalk.polygon))
    if not drawn:
        return None
    xy = np.array([(p.x, p.y) for _, _, pts in drawn for p in pts], dtype=np.float64)
    cuts = np.cumsum([len(pts) for _, _, pts in drawn])[:-1]
    lanes: list[Lane] = []
    areas: list[np.ndarray] = []
    for (kind, fid, _), line in zip(drawn, np.split(xy.reshape(-1, 2), cuts), strict=True):
        if kind == "crosswalk":
            if len(line) >= 3:
                areas.append(line)
        elif len(line) >= 2:
            lanes.append(
                Lane(str(fid), line) if kind == "lane" else Lane(f"{kind} {fid}", line, left=line)
            )
    return MapData(tuple(lanes), tuple(areas))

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
from .model import (
    STILL_RADIUS,
    Lane,
    MapData,
    Scenario,
    check_scenario,
    hold_still,
    make_agent,
)
from .names import is_tfrecord  # noqa: F401 - the name test, here too
from .params import Params
from .waymo_arrays import TYPES, grid_agents, protobuf_states, raw_class, wire_states

EXTRA = "pip install 'trajeval-viz[waymo]'"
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


class Records:
    """The records of a TFRecord file, read on demand: :meth:`index` walks the
    headers (each length CRC-checked, truncation found from the file size) and
    :meth:`payload` reads one record and checks its data CRC. Only one record is
    in memory at a time, so a dataset shard of any size opens."""

    def __init__(self, path: str | Path, crc32c, limit: int):
        self.file, self.crc32c, self.limit = str(path), crc32c, limit
        self.fh = Path(path).open("rb")
        self.size = Path(path).stat().st_size
        self.spans: list[tuple[int, int]] = []  # (offset of the data, length)

    def __enter__(self) -> Records:
        return self

    def __exit__(self, *exc) -> None:
        self.fh.close()

    def index(self) -> list[tuple[int, int]]:
        """The (offset, length) of every record whose framing is sound, in order.
        Where the framing breaks (a cut, a length CRC mismatch, an oversized
        record, or no record at all) the walk stops and :attr:`error` names that
        record; the records before it stay readable."""
        self.error: ScenarioError | None = None
        pos = 0
        while pos < self.size and self.error is None:
            pos = self._next(pos)
        if not self.spans and self.error is None:
            self.error = ScenarioError(self.file, "", "empty tfrecord (no records)")
        return self.spans

    def _next(self, pos: int) -> int:
        """Read the header at ``pos``; add its span and return the next record's offset
        (or set :attr:`error`)."""
        i = len(self.spans)
        self.fh.seek(pos)
        head = self.fh.read(_HEADER.size)
        if len(head) < _HEADER.size:
            return self._broken(i, f"truncated: {len(head)} bytes where a header needs 12")
        length, length_crc = _HEADER.unpack(head)
        if masked_crc(head[:8], self.crc32c) != length_crc:
            return self._broken(
                i,
                "CRC mismatch in the length (damaged file or not a tfrecord); "
                "the records after it cannot be located",
            )
        body = pos + _HEADER.size
        end = body + length + _FOOTER.size
        if end > self.size:
            present = max(self.size - body - _FOOTER.size, 0)
            return self._broken(i, f"truncated: {length} bytes announced, {present} present")
        if length > self.limit:
            return self._broken(
                i, f"too large: {length / 2**20:.0f} MiB (records up to {self.limit >> 20} MiB)"
            )
        self.spans.append((body, length))
        return end

    def _broken(self, i: int, why: str) -> int:
        self.error = ScenarioError(self.file, "record", why, i)
        return self.size

    def payload(self, i: int) -> bytes:
        body, length = self.spans[i]
        self.fh.seek(body)
        data = self.fh.read(length + _FOOTER.size)
        if masked_crc(data[:length], self.crc32c) != _FOOTER.unpack_from(data, length)[0]:
            raise ScenarioError(self.file, "record", "CRC mismatch in the data (damaged file)", i)
        return data[:length]


def read_records(path: str | Path, crc32c=None, limit: int = 2**40) -> list[bytes]:
    """Every record of a TFRecord file, each CRC-checked; errors name the record index."""
    crc32c = crc32c or _need(str(path))[2]
    with Records(path, crc32c, limit) as records:
        count = len(records.index())
        if records.error is not None:
            raise records.error
        return [records.payload(i) for i in range(count)]


def record_spans(
    path: str | Path, limit: int = 2**40
) -> tuple[list[tuple[int, int]], Exception | None]:
    """The (offset, length) of each record of a TFRecord file whose framing is
    sound, and the error where the framing breaks (None if it never does): a
    batch reads the records before a cut and reports the cut as one error."""
    try:
        with Records(path, _need(str(path))[2], limit) as records:
            return records.index(), records.error
    except ScenarioError as err:
        return [], err
    except OSError as err:
        return [], ScenarioError(str(path), "", f"cannot read it ({err.strerror})")


def _decode(file: str, record: bytes, index: int, pb, decode_error, fast: bool = True):
    """The decoded ``Scenario`` message of ``record`` and its states as a (states, 8)
    array (``waymo_arrays.wire_states``), or None for the states to be read from the
    message. fast: the states read from the wire where their layout is regular
    (the message then has them as bytes); else, and with fast=False, the whole
    record decoded by protobuf."""
    states = None
    if fast:
        try:
            msg = raw_class(pb).FromString(record)
            states = wire_states(msg.tracks)
        except decode_error:
            pass  # the full decode below names the error
    if states is None:
        try:
            msg = pb.Scenario.FromString(record)
        except decode_error as err:
            raise ScenarioError(file, "record", f"not a Waymo Scenario ({err})", index) from None
    if not msg.tracks or not msg.timestamps_seconds:
        missing = "tracks" if not msg.tracks else "timestamps_seconds"
        raise ScenarioError(file, "record", f"not a Waymo Scenario (no {missing})", index)
    return msg, states


def load_waymo(
    path: str | Path,
    ego: str | None = None,
    scenario: str | int | None = None,
    limit: int = 256 * 2**20,
):
    """Read one ``Scenario`` of a Waymo Open Motion tfrecord.

    scenario: a scenario id or a record index (default 0, the first); an unknown
    one is an error listing those in the file. ego: a track id (default the
    ``sdc_track_index`` track). limit: the largest record read (bytes); the file
    itself may be of any size (records are read one at a time).
    """
    file = str(path)
    pb, decode_error, crc32c = _need(file)
    with Records(path, crc32c, limit) as records:
        count = len(records.index())
        if records.error is not None:  # a damaged file is refused whole here
            raise records.error
        index, decoded = _choose(file, records, scenario, pb, decode_error)
    return _scenario(file, decoded, index, count, ego)


def load_record(
    path: str | Path,
    index: int,
    span: tuple[int, int],
    count: int,
    ego: str | None = None,
    with_map: bool = True,
) -> Scenario:
    """Read record ``index`` (of ``count``) of a tfrecord at the ``span`` (offset,
    length) :func:`record_spans` found, without walking the file again: how a
    batch reads each record of a shard. with_map=False skips the map features
    (a batch does not use them)."""
    file = str(path)
    pb, decode_error, crc32c = _need(file)
    with Records(path, crc32c, 2**40) as records:
        records.spans = [(0, 0)] * index + [tuple(span)]
        record = records.payload(index)
    return decode_record(file, record, index, count, ego, with_map)


def decode_record(
    file: str,
    record: bytes,
    index: int,
    count: int,
    ego: str | None = None,
    with_map: bool = True,
    fast: bool = True,
) -> Scenario:
    """The :class:`Scenario` of ``record`` (the bytes of record ``index`` of ``count``
    in ``file``, CRC-checked). fast=False: the reader as it was before the states
    were read as arrays (protobuf's decode of every state, one validated agent
    each), the reference the tests and benchmarks compare against; the same
    scenario, and the same errors."""
    pb, decode_error, _ = _need(file)
    decoded = _decode(file, record, index, pb, decode_error, fast)
    return _scenario(file, decoded, index, count, ego, with_map, fast)


def _scenario(
    file: str,
    decoded: tuple[Any, np.ndarray | None],
    index: int,
    count: int,
    ego: str | None,
    with_map: bool = True,
    fast: bool = True,
) -> Scenario:
    """The :class:`Scenario` of a decoded Waymo ``Scenario`` message and its states
    (:func:`_decode`), record ``index`` of ``count`` in ``file``."""
    msg, states = decoded
    t = np.asarray(msg.timestamps_seconds, dtype=np.float64)
    tracks = msg.tracks
    for k, track in enumerate(tracks):
        if len(track.states) != t.size:
            raise ScenarioError(
                file,
                f"record[{index}].tracks[{k}] (id {track.id}).states",
                f"has {len(track.states)} states for {t.size} timestamps",
            )
    if states is None:
        states = protobuf_states(tracks)
    # every state of every track in one array, its validity the last column
    grid = states.reshape(len(tracks), t.size, 8)
    built = grid_agents(tracks, t, grid, STILL_RADIUS) if fast else None
    if built is None:
        built = _one_by_one(file, index, tracks, t, grid), None
    agents, still = built
    if not agents:
        raise ScenarioError(file, f"record[{index}].tracks", "no track has a valid state")
    sdc = str(tracks[msg.sdc_track_index].id) if 0 <= msg.sdc_track_index < len(tracks) else ""
    if ego is None and not sdc:
        raise ScenarioError(
            file,
            f"record[{index}].sdc_track_index",
            f"{msg.sdc_track_index} is not a track index (0..{len(msg.tracks) - 1}); "
            "choose one with --ego",
        )
    sid = msg.scenario_id or f"record {index}"
    ego_id = str(ego) if ego is not None else sdc
    sc = Scenario(
        name=sid,
        ego=ego_id,
        agents=hold_still(agents, t, ego_id, still=still),
        params=Params(smoothing="savgol"),
        map=_map(msg.map_features) if with_map else None,
        description=(
            f"Waymo Open Motion scenario {sid} (record {index} of {count}); "
            f"ego: {'the SDC' if ego is None else 'chosen'}"
        ),
        source=file,
        format="waymo",
    )
    return check_scenario(sc)


def _one_by_one(file: str, index: int, tracks, t: np.ndarray, grid: np.ndarray) -> list:
    """The agents of ``tracks`` (states ``grid``, (tracks, T, 8)), each validated by
    ``make_agent``: the first failure is raised, naming its track, field and index."""
    valid = grid[:, :, 7] != 0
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
    return agents


def _choose(file: str, records: Records, scenario, pb, decode_error) -> tuple[int, Any]:
    """The record index and decoded Scenario (:func:`_decode`) of ``scenario`` (an id,
    an index, or None for the first)."""
    count = len(records.spans)
    text = "0" if scenario is None else str(scenario).strip()
    if isinstance(scenario, int) or text.isdigit():
        k = int(text)
        if 0 <= k < count:
            return k, _decode(file, records.payload(k), k, pb, decode_error)
    ids = []
    for i in range(count):
        decoded = _decode(file, records.payload(i), i, pb, decode_error)
        if decoded[0].scenario_id == text:
            return i, decoded
        ids.append(decoded[0].scenario_id)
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

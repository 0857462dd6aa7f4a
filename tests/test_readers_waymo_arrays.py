"""The Waymo reader's array path (``scenario/waymo_arrays.py``): the states read
from the wire format and the agents built in one validation pass give the same
scenario, bit for bit, and the same errors as protobuf's decode of every state
and one validated agent each (``decode_record(fast=False)``); records whose
states are not laid out as the dataset writes them go to protobuf."""

import dataclasses
import re
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shared_data import WAYMO, needs_waymo
from trajeval_viz.data.generate import (
    intersection_braking,
    intersection_yield,
    straight_road,
    tfrecord,
    traffic,
    waymo_scenario,
)

from trajeval_viz.scenario import ScenarioError, load_scenario
from trajeval_viz.scenario.waymo import decode_record, load_record, read_records, record_spans
from trajeval_viz.scenario.waymo_arrays import raw_class, wire_states
from trajeval_viz.scenario.waymo_protos import scenario_pb2

# ObjectState as scenario.proto defines it: (name, field number, struct format)
FIELDS = (
    ("center_x", 2, "<d"),
    ("center_y", 3, "<d"),
    ("center_z", 4, "<d"),
    ("length", 5, "<f"),
    ("width", 6, "<f"),
    ("height", 7, "<f"),
    ("heading", 8, "<f"),
    ("velocity_x", 9, "<f"),
    ("velocity_y", 10, "<f"),
)


def canon(obj):
    """Every field of a scenario, recursively; arrays as dtype, shape and bytes,
    floats as hex (so -0.0, NaN and ulps count)."""
    if isinstance(obj, np.ndarray):
        return ("array", obj.dtype.str, obj.shape, np.ascontiguousarray(obj).tobytes())
    if dataclasses.is_dataclass(obj):
        return tuple((f.name, canon(getattr(obj, f.name))) for f in dataclasses.fields(obj))
    if isinstance(obj, list | tuple):
        return tuple(canon(o) for o in obj)
    if isinstance(obj, float):
        return ("float", obj.hex())
    return obj


def outcome(record: bytes, fast: bool, **kw):
    """The scenario of ``record`` (canonical), or the error it raises."""
    try:
        return canon(decode_record("f.tfrecord", record, 3, 7, fast=fast, **kw))
    except ScenarioError as err:
        return ("error", str(err))


def regular(record: bytes) -> bool:
    """Whether the array path reads the states of ``record`` from the wire."""
    return wire_states(raw_class(scenario_pb2).FromString(record).tracks) is not None


def same(record: bytes, **kw):
    """Both paths agree on ``record``; the array path's outcome."""
    fast = outcome(record, True, **kw)
    assert fast == outcome(record, False, **kw)
    return fast


@needs_waymo
def test_the_waymo_sample_is_read_from_the_wire_and_is_the_same():
    (record,) = read_records(WAYMO)
    assert regular(record)
    for with_map in (False, True):
        for ego in (None, "1603"):
            assert same(record, ego=ego, with_map=with_map)[0] != "error"
    # through the loaders, as the app and the batch read it
    reference = decode_record(str(WAYMO), record, 0, 1, fast=False)
    assert canon(load_scenario(WAYMO)) == canon(reference)
    spans, err = record_spans(WAYMO)
    batch = load_record(WAYMO, 0, spans[0], 1, with_map=False)
    assert err is None and canon(batch) == canon(dataclasses.replace(reference, map=None))


@pytest.mark.parametrize(
    "scenario",
    [
        traffic(128, seed=1),
        traffic(128, seed=2),
        traffic(40, seed=3),
        straight_road(),
        intersection_yield(),
        intersection_braking(),
    ],
    ids=lambda s: s["name"],
)
def test_synthetic_records_are_read_from_the_wire_and_are_the_same(scenario):
    gaps = {a["id"]: set(range(5, 30)) | {0} for a in scenario["agents"][1::3]}
    for record in (waymo_scenario(scenario), waymo_scenario(scenario, invalid=gaps)):
        assert regular(record)
        for with_map in (False, True):
            assert same(record, with_map=with_map)[0] != "error"


def varint(v: int) -> bytes:
    v &= (1 << 64) - 1
    out = bytearray()
    while True:
        out.append((v & 0x7F) | (0x80 if v > 0x7F else 0))
        v >>= 7
        if not v:
            return bytes(out)


def field(number: int, wire: int, payload: bytes) -> bytes:
    return varint(number << 3 | wire) + payload


def state(values: dict, order=None, valid_bytes=None) -> bytes:
    """An ObjectState's wire bytes: the fields in ``values`` (name -> value, valid
    a bool) in ``order`` (names; default field order)."""
    order = order or [n for n, _, _ in FIELDS if n in values] + ["valid"] * ("valid" in values)
    out = b""
    for name in order:
        if name == "valid":
            out += field(11, 0, valid_bytes or varint(int(values["valid"])))
            continue
        number, fmt = next((k, f) for n, k, f in FIELDS if n == name)
        out += field(number, 1 if fmt == "<d" else 5, struct.pack(fmt, values[name]))
    return out


def record(tracks, t, sdc=0, sid="s") -> bytes:
    """A Scenario's wire bytes: tracks as (id, type, [state bytes])."""
    out = field(5, 2, varint(len(sid)) + sid.encode())
    stamps = struct.pack(f"<{len(t)}d", *t)
    out += field(1, 2, varint(len(stamps)) + stamps)
    for oid, kind, states in tracks:
        body = field(1, 0, varint(oid)) + field(2, 0, varint(kind))
        body += b"".join(field(3, 2, varint(len(s)) + s) for s in states)
        out += field(2, 2, varint(len(body)) + body)
    return out + field(6, 0, varint(sdc))


def moving(k: int, j: int, **changes) -> dict:
    """A valid state of track k at step j, every field set."""
    base = dict(center_x=10.0 * k + j, center_y=2.0 * k, center_z=0.5, length=4.5, width=1.8)
    base |= dict(height=1.5, heading=0.25, velocity_x=3.0, velocity_y=0.5, valid=True)
    return base | changes


def scene(change=None, steps: int = 6) -> bytes:
    """Three tracks of ``steps`` states; change(k, j, values) -> bytes or None to
    write state j of track k otherwise."""
    tracks = []
    for k in range(3):
        states = []
        for j in range(steps):
            s = change(k, j, moving(k, j)) if change else None
            states.append(s if s is not None else state(moving(k, j)))
        tracks.append((k + 1, 1, states))
    return record(tracks, [0.1 * j for j in range(steps)])


IRREGULAR = {
    "reverse field order": lambda v: state(v, order=["valid", *[n for n, _, _ in FIELDS][::-1]]),
    "heading missing": lambda v: state({n: x for n, x in v.items() if n != "heading"}),
    "a field twice": lambda v: state(v) + state({"center_x": 99.0}),
    "two-byte varint valid": lambda v: state(v, valid_bytes=b"\x81\x00"),
    "valid as 2": lambda v: state(v, valid_bytes=b"\x02"),
    "an unknown field": lambda v: state(v) + field(15, 0, b"\x01"),
    "valid missing": lambda v: state({n: x for n, x in v.items() if n != "valid"}),
}


@pytest.mark.parametrize("case", list(IRREGULAR))
def test_irregular_states_go_to_protobuf_and_are_the_same(case):
    rec = scene(lambda k, j, v: IRREGULAR[case](v) if (k, j) == (1, 2) else None)
    assert not regular(rec)
    assert same(rec)[0] != "error"


@pytest.mark.parametrize(
    "layout",
    ["every field", "no center_z", "no height", "neither", "invalid: valid alone"],
)
def test_regular_layouts_are_read_from_the_wire(layout):
    drop = {"no center_z": {"center_z"}, "no height": {"height"}, "neither": {"center_z", "height"}}

    def change(k, j, v):
        if layout == "invalid: valid alone":
            return state({"valid": False}) if j == 3 else None
        return state({n: x for n, x in v.items() if n not in drop.get(layout, ())})

    rec = scene(change)
    assert regular(rec) and same(rec)[0] != "error"


def test_an_agent_exactly_at_the_still_radius_stands_in_both():
    # x 0 and 1 around their median 0.5: every position 0.5 m from it, STILL_RADIUS
    rec = scene(lambda k, j, v: state(v | dict(center_x=float(j % 2))) if k == 2 else None)
    got = same(rec, ego="1")
    assert regular(rec) and got[0] != "error"
    third = decode_record("f", rec, 0, 1, ego="1").agents[2]
    assert third.speed.max() == 0 and third.x.min() == third.x.max() == 0.5


BAD_VALUES = {
    "x NaN": (
        dict(center_x=float("nan")),
        r"record\[3\].tracks\[1\] \(id 2\).x\[2\]: NaN or inf \(nan\)",
    ),
    "heading inf": (dict(heading=float("inf")), r"\(id 2\).heading\[2\]: NaN or inf \(inf\)"),
    "speed inf": (dict(velocity_x=float("inf")), r"\(id 2\).speed\[2\]: NaN or inf \(inf\)"),
    "huge length": (dict(length=1e6, width=1e6), r"\(id 2\).length: must be at most"),
    "length inf": (dict(length=float("inf"), width=float("inf")), r"\(id 2\).length: must be > 0"),
}


@pytest.mark.parametrize("case", list(BAD_VALUES))
def test_bad_values_give_the_same_error_naming_track_field_index(case):
    changes, message = BAD_VALUES[case]
    every = "length" in changes  # a footprint is the middle of the track's sizes

    def change(k, j, v):
        return state(v | changes) if k == 1 and (every or j == 2) else None

    rec = scene(change)
    assert regular(rec)
    got = same(rec)
    assert got[0] == "error"
    assert re.search(message, got[1]), got[1]


def test_timestamps_not_increasing_and_no_valid_state_give_the_same_error():
    rec = record([(1, 1, [state(moving(0, j)) for j in range(3)])], [0.0, 0.2, 0.1])
    assert "timestamps not sorted" in same(rec)[1]
    rec = record([(1, 1, [state({"valid": False})] * 3)], [0.0, 0.1, 0.2])
    assert "no track has a valid state" in same(rec)[1]
    rec = scene(lambda k, j, v: state(v)[:-5] + b"\xff" * 5 if (k, j) == (2, 4) else None)
    assert not regular(rec)
    assert "not a Waymo Scenario" in same(rec)[1]


FLOATS = st.one_of(
    st.floats(-1e3, 1e3, width=32),
    st.sampled_from([0.0, -0.0, 0.5, 1.0, -1.0, float("nan"), float("inf"), 1e7, 1e-40]),
)
STATES = st.tuples(
    st.sampled_from(["full", "full", "full", "no z", "short", "short11", "irregular"]),
    st.booleans(),  # valid
    st.lists(FLOATS, min_size=9, max_size=9),
)


def _encode(kind: str, valid: bool, values: list[float]) -> bytes:
    v = {n: x for (n, _, _), x in zip(FIELDS, values, strict=True)} | {"valid": valid}
    if kind == "short":
        return state({"valid": False})
    if kind == "short11":
        return state({"center_z": values[2], "valid": False})
    if kind == "no z":
        return state({n: x for n, x in v.items() if n not in ("center_z", "height")})
    if kind == "irregular":
        return state(v, order=["heading", *[n for n, _, _ in FIELDS if n != "heading"], "valid"])
    return state(v)


@settings(
    deadline=None,
    max_examples=max(20, settings.default.max_examples // 3),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(
    st.integers(1, 5).flatmap(
        lambda steps: st.tuples(
            st.lists(
                st.tuples(st.integers(0, 5), st.lists(STATES, min_size=steps, max_size=steps)),
                min_size=1,
                max_size=5,
            ),
            st.sampled_from([[0.1 * j for j in range(steps)], [0.0] * steps]),
        )
    ),
    st.integers(-1, 5),
    st.data(),
)
def test_generated_records_give_the_same_scenario_or_error(tracks_t, sdc, data):
    tracks, t = tracks_t
    rec = record(
        [
            (k, kind, [_encode(*s) for s in states])
            for k, (kind, states) in enumerate(tracks, start=1)
        ],
        t,
        sdc=sdc,
    )
    irregular = any(s[0] == "irregular" for _, states in tracks for s in states)
    assert regular(rec) == (not irregular)
    ego = data.draw(st.sampled_from([None, "1", "2"]))
    same(rec, ego=ego)


def test_a_shard_of_records_reads_the_same_through_load_scenario(tmp_path):
    recs = [waymo_scenario(traffic(12, seed=s), scenario_id=f"r{s}") for s in range(3)]
    f = tmp_path / "s.tfrecord"
    f.write_bytes(tfrecord(recs))
    for i, rec in enumerate(recs):
        loaded = canon(load_scenario(f, scenario=i))
        direct = decode_record(str(f), rec, i, len(recs), fast=False)
        assert loaded == canon(direct)

"""A Waymo ``Scenario``'s track states as arrays, without a Python loop over them.

The record is decoded by ``protobuf`` with one change to the message definitions
(:func:`raw_class`): a track's ``states`` are left as bytes. Those bytes are read
here with numpy where their layout is regular (:data:`STATE_LAYOUTS`: each field
of an ``ObjectState`` once, in field order, as the dataset and protobuf write it,
``center_z`` and ``height``, not read, present or not; or an invalid state's short
layouts, :data:`INVALID_LAYOUTS`); a record with any other state is left to the
``protobuf`` decode, read state by state (:func:`protobuf_states`). Both give the
same (states, 8) array (:data:`COLUMNS` and valid), which :func:`grid_agents` turns
into the agents in one validation pass over every track.
"""

from __future__ import annotations

from functools import cache
from itertools import chain
from operator import attrgetter
from typing import Any

import numpy as np

from ..limits import MAX_EXTENT
from .footprints import footprint
from .model import Agent

# the columns of a state array, as protobuf names the fields (the last: valid, 0 or 1)
COLUMNS = ("center_x", "center_y", "heading", "velocity_x", "velocity_y", "length", "width")
STATE_FIELDS = attrgetter(*COLUMNS, "valid")
TYPES = {0: "unset", 1: "vehicle", 2: "pedestrian", 3: "cyclist", 4: "other"}
# an ObjectState's fields (name, tag byte, value dtype): center_x, center_y,
# center_z (fixed64 doubles), length, width, height, heading, velocity_x,
# velocity_y (fixed32 floats), valid (a one-byte varint, 0 or 1)
STATE_FIELDS_WIRE = (
    ("center_x", 0x11, "<f8"),
    ("center_y", 0x19, "<f8"),
    ("center_z", 0x21, "<f8"),
    ("length", 0x2D, "<f4"),
    ("width", 0x35, "<f4"),
    ("height", 0x3D, "<f4"),
    ("heading", 0x45, "<f4"),
    ("velocity_x", 0x4D, "<f4"),
    ("velocity_y", 0x55, "<f4"),
    ("valid", 0x58, "u1"),
)
UNREAD = ("center_z", "height")  # fields a reader does not use: present or absent


def _layout(fields: tuple[tuple[str, int, str], ...]) -> tuple[np.ndarray, np.ndarray, np.dtype]:
    """The tag offsets, tag bytes and record dtype of a state whose ``fields`` each
    appear once, in this order."""
    sizes = [1 + np.dtype(d).itemsize for _, _, d in fields]
    at = np.cumsum([0, *sizes[:-1]])
    dtype = np.dtype(
        {
            "names": [name for name, _, _ in fields],
            "formats": [d for _, _, d in fields],
            "offsets": [int(k) + 1 for k in at],
            "itemsize": sum(sizes),
        }
    )
    return at, np.array([tag for _, tag, _ in fields], dtype=np.uint8), dtype


# the regular layouts of a state: every field in field order, those of UNREAD
# each present or not (59, 54, 50 or 45 bytes, told apart by their size)
STATE_LAYOUTS = tuple(
    _layout(tuple(f for f in STATE_FIELDS_WIRE if f[0] not in UNREAD or f[0] in kept))
    for kept in ((), ("center_z",), ("height",), UNREAD)
)
# invalid states as the dataset writes them: (size, {offset: byte}) with
# valid = 0 the last field: center_z and valid, or valid alone
INVALID_LAYOUTS = ((11, {0: 0x21, 9: 0x58, 10: 0}), (2, {0: 0x58, 1: 0}))


@cache
def raw_class(scenario_pb2: Any) -> Any:
    """The ``Scenario`` message class of ``scenario_pb2``'s definitions with
    ``Track.states`` as ``repeated bytes`` (the same wire format: a length-delimited
    field), in a pool of its own; every other field decodes as before."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for dep in scenario_pb2.DESCRIPTOR.dependencies:
        proto = descriptor_pb2.FileDescriptorProto()
        dep.CopyToProto(proto)
        pool.Add(proto)
    proto = descriptor_pb2.FileDescriptorProto()
    scenario_pb2.DESCRIPTOR.CopyToProto(proto)
    track = next(m for m in proto.message_type if m.name == "Track")
    states = next(f for f in track.field if f.name == "states")
    states.type = descriptor_pb2.FieldDescriptorProto.TYPE_BYTES
    states.ClearField("type_name")
    pool.Add(proto)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(f"{proto.package}.Scenario"))


def wire_states(tracks: Any) -> np.ndarray | None:
    """Every state of every track (``raw_class`` tracks, whose states are bytes) as a
    (states, 8) float64 array, columns :data:`COLUMNS` and valid (0, 1), tracks one
    after the other; None unless every state has one of :data:`STATE_LAYOUTS` or is an
    invalid one of :data:`INVALID_LAYOUTS` (the values of an invalid state are 0)."""
    flat = list(chain.from_iterable(track.states for track in tracks))
    sizes = np.fromiter(map(len, flat), dtype=np.int64, count=len(flat))
    blob = np.frombuffer(b"".join(flat), dtype=np.uint8)
    starts = np.cumsum(sizes) - sizes
    out = np.zeros((len(flat), 8))
    known = np.zeros(len(flat), dtype=bool)
    for size, pattern in INVALID_LAYOUTS:
        short = np.flatnonzero(sizes == size)
        ok = np.ones(short.size, dtype=bool)
        for at, byte in pattern.items():
            ok &= blob[starts[short] + at] == byte
        known[short[ok]] = True
    for at, tags, dtype in STATE_LAYOUTS:
        full = np.flatnonzero(sizes == dtype.itemsize)
        if not full.size:
            continue
        rows = np.lib.stride_tricks.sliding_window_view(blob, dtype.itemsize)[starts[full]]
        if not ((rows[:, at] == tags).all() and (rows[:, -1] <= 1).all()):
            return None
        fields = rows.view(dtype)[:, 0]
        out[full] = np.stack([fields[name] for name in (*COLUMNS, "valid")], axis=1)
        known[full] = True
    return out if known.all() else None


def protobuf_states(tracks: Any) -> np.ndarray:
    """The (states, 8) array of :func:`wire_states` from decoded ``ObjectState``
    messages, read one by one (any layout)."""
    return np.array(
        [STATE_FIELDS(s) for track in tracks for s in track.states], dtype=np.float64
    ).reshape(-1, 8)


def grid_agents(
    tracks: Any, t: np.ndarray, grid: np.ndarray, still_radius: float
) -> tuple[list[Agent], np.ndarray] | None:
    """The agents of a record's tracks, validated all at once, and which of them
    never move (every position within ``still_radius`` m of their median).

    t: (T,) timestamps (s). grid: (tracks, T, 8) states (:func:`wire_states`). A
    track with no valid state is no agent; an agent's samples are its valid
    states, its length and width the upper middle of theirs (its type's default
    footprint unless both are > 0), its heading unwrapped, its speed that of its
    velocity. None where any check of ``make_agent`` would fail (a value NaN or
    inf, timestamps not increasing, a footprint out of bounds): the caller then
    builds the agents one by one, which names the first failure."""
    if not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
        return None
    keep, n, (t_, x, y, heading, vx, vy, length, width) = packed(t, grid)
    inside = np.arange(t.size) < n[:, None]
    speed = np.hypot(vx, vy)
    if not all(np.isfinite(v[inside]).all() for v in (x, y, heading, speed)):
        return None
    kinds = [TYPES.get(tracks[k].object_type, "other") for k in keep]
    sizes = np.stack([upper_middle(length, n), upper_middle(width, n)], axis=1)
    for i in np.flatnonzero(~((sizes[:, 0] > 0) & (sizes[:, 1] > 0))):
        sizes[i] = footprint(kinds[i])
    if not (np.isfinite(sizes).all() and (sizes > 0).all() and (sizes <= MAX_EXTENT).all()):
        return None
    heading = np.unwrap(heading, axis=1)
    gap = np.hypot(x - middle(x, n)[:, None], y - middle(y, n)[:, None])
    still = np.where(inside, gap, -np.inf).max(axis=1) <= still_radius
    agents = [
        Agent(
            str(tracks[k].id),
            kinds[i],
            float(sizes[i, 0]),
            float(sizes[i, 1]),
            t_[i, : n[i]],
            x[i, : n[i]],
            y[i, : n[i]],
            heading[i, : n[i]],
            speed[i, : n[i]],
        )
        for i, k in enumerate(keep)
    ]
    return agents, still


def packed(t: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tracks with a valid state (indices into ``grid``, (agents,)), the count of
    each one's valid states n (agents,), and their values packed: (8, agents, T)
    arrays of t (s) and :data:`COLUMNS`, each agent's valid states first in time
    order (row i's first n[i] entries), 0 after them. t: (T,) timestamps (s);
    grid: (tracks, T, 8) states."""
    valid = grid[:, :, 7] != 0
    keep = np.flatnonzero(valid.any(axis=1))
    valid = valid[keep]
    n = valid.sum(axis=1)
    out = np.zeros((8, keep.size, t.size))
    inside = np.arange(t.size) < n[:, None]
    out[0][inside] = np.broadcast_to(t, valid.shape)[valid]
    for j in range(7):
        out[j + 1][inside] = grid[keep, :, j][valid]
    return keep, n, out


def _sorted_prefixes(values: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Each row's first ``n[row]`` values sorted, NaN after them (which sorts last)."""
    return np.sort(np.where(np.arange(values.shape[1]) < n[:, None], values, np.nan), axis=1)


def upper_middle(values: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(rows,) the upper middle of each row's first ``n[row]`` values (NaN, if any,
    counted as largest), as ``np.sort(v)[v.size // 2]`` of each."""
    return _sorted_prefixes(values, n)[np.arange(n.size), n // 2]


def middle(values: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(rows,) the median of each row's first ``n[row]`` values (finite), as
    :func:`.model.median` of each: the mean of the two middle ones for an even count."""
    v, rows, m = _sorted_prefixes(values, n), np.arange(n.size), n // 2
    upper, lower = v[rows, m], v[rows, np.maximum(m - 1, 0)]
    return np.where(n % 2 == 1, upper, (lower + upper) / 2)

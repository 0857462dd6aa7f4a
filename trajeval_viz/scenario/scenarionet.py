"""ScenarioNet scenario pickles (``sd_*.pkl``), read with a restricted unpickler.

``pickle.load`` runs whatever callable a file names, so a pickle from
elsewhere is never loaded with it. :class:`SafeUnpickler` resolves only the
globals these files are made of (numpy array and scalar reconstruction, dtype,
builtin containers and scalars, ``collections.defaultdict``/``OrderedDict``)
and refuses every other by name, before anything is called.
"""

from __future__ import annotations

import _compat_pickle
import io
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError
from .footprints import footprint
from .model import Agent, Lane, MapData, Scenario, check_scenario, hold_still, make_agent
from .params import Params

# Not bytes or bytearray: bytes(10**12) would allocate whatever size a file asks
# for (pickles write bytes with their own opcodes, or _codecs.encode in protocol 2).
ALLOWED = {
    "builtins": {"bool", "complex", "dict", "float", "frozenset", "int", "list", "set"}
    | {"str", "tuple"},
    "collections": {"OrderedDict", "defaultdict"},
    "_codecs": {"encode"},  # how protocol 2 writes bytes (str -> latin-1 bytes)
    "numpy": {"ndarray", "dtype"},
    "numpy.core.multiarray": {"_reconstruct", "scalar"},  # numpy 1.x pickles
    "numpy._core.multiarray": {"_reconstruct", "scalar"},  # numpy 2.x pickles
    "numpy.core.numeric": {"_frombuffer"},  # arrays in pickle protocol 5
    "numpy._core.numeric": {"_frombuffer"},
    "numpy.dtypes": None,  # the dtype classes (Float32DType, ...) numpy 2 may name
}
TOP_KEYS = ("id", "version", "length", "tracks", "dynamic_map_states", "map_features", "metadata")
STATE_KEYS = ("position", "heading", "velocity", "length", "width", "valid")


class RefusedGlobal(pickle.UnpicklingError):
    def __init__(self, module: str, name: str):
        self.module, self.name = module, name
        super().__init__(f"{module}.{name}")


class SafeUnpickler(pickle.Unpickler):
    """Resolves only the globals in ``ALLOWED``; any other raises :class:`RefusedGlobal`."""

    def find_class(self, module: str, name: str) -> Any:
        # protocol 2 names Python 2's modules (``__builtin__.long``): map them as pickle does
        module, name = _compat_pickle.NAME_MAPPING.get((module, name), (module, name))
        module = _compat_pickle.IMPORT_MAPPING.get(module, module)
        names = ALLOWED.get(module, set())
        if names is None:
            allowed = name.endswith("DType")
        else:
            allowed = name in names
        if not allowed:
            raise RefusedGlobal(module, name)
        found = super().find_class(module, name)
        return _empty_reconstruct(found) if name == "_reconstruct" else found

    def persistent_load(self, pid: Any) -> Any:
        raise pickle.UnpicklingError(f"persistent id {pid!r} (not used by ScenarioNet files)")


def _empty_reconstruct(reconstruct):
    """numpy's ``_reconstruct`` as its pickles call it: an empty array (shape (0,)) that
    ``__setstate__`` then fills from the file's own data; any other shape, which
    would allocate a size the file merely names, is refused."""

    def checked(cls, shape, dtype):
        if cls is not np.ndarray or tuple(np.atleast_1d(shape)) != (0,):
            raise pickle.UnpicklingError(f"array reconstruction of shape {shape!r}")
        return reconstruct(cls, shape, dtype)

    return checked


def safe_load(file: str, data: bytes) -> Any:
    """Unpickle ``data`` with :class:`SafeUnpickler`; every failure is a ScenarioError."""
    try:
        return SafeUnpickler(io.BytesIO(data)).load()
    except RefusedGlobal as err:
        raise ScenarioError(
            file,
            "",
            f"refused pickle global {err.module}.{err.name} (a ScenarioNet file needs only "
            "numpy arrays and builtins; this one would run other code, so it is not loaded)",
        ) from None
    except MemoryError:
        raise ScenarioError(file, "", "not a ScenarioNet pickle (too large to unpickle)") from None
    except Exception as err:  # noqa: BLE001 - a damaged pickle raises many types
        raise ScenarioError(
            file, "", f"not a readable pickle ({type(err).__name__}: {err})"
        ) from None


def load_scenarionet(path: str | Path, ego: str | None = None) -> Scenario:
    """Read a ScenarioNet ``.pkl``: tracks as agents (valid states only), the ego
    ``metadata.sdc_id``, time ``metadata.ts`` (else ``arange(length) * metadata.timestep``),
    lanes, road lines, road edges and crosswalks as the map."""
    file = str(path)
    data = safe_load(file, Path(path).read_bytes())
    if not isinstance(data, dict) or not {"tracks", "metadata"} <= set(data):
        have = sorted(map(str, data))[:8] if isinstance(data, dict) else type(data).__name__
        raise ScenarioError(
            file, "", f"not a ScenarioNet scenario dict (needs {', '.join(TOP_KEYS)}; got {have})"
        )
    tracks, meta = data["tracks"], data["metadata"]
    if not isinstance(tracks, dict) or not tracks:
        raise ScenarioError(file, "tracks", "expected a non-empty dict of tracks")
    if not isinstance(meta, dict):
        raise ScenarioError(file, "metadata", "expected a dict")
    t = _time(file, data, meta)
    agents = []
    for tid, track in tracks.items():
        agent = _track_agent(file, tid, track, t)
        if agent is not None:  # None: never valid, not an agent
            agents.append(agent)
    if not agents:
        raise ScenarioError(file, "tracks", "no track has a valid state")
    sdc = meta.get("sdc_id")
    if ego is None and sdc is None:
        raise ScenarioError(file, "metadata.sdc_id", "missing; choose the ego with --ego")
    sid = str(data.get("id", meta.get("scenario_id", Path(path).stem)))
    ego_id = str(ego if ego is not None else sdc)
    sc = Scenario(
        name=sid,
        ego=ego_id,
        agents=hold_still(agents, t, ego_id),
        params=Params(smoothing="savgol"),
        map=_map(file, data.get("map_features") or {}),
        description=(
            f"ScenarioNet {data.get('version', '')} scenario {sid} "
            f"(from {meta.get('dataset', 'an unnamed dataset')})"
        ),
        source=file,
        format="scenarionet",
    )
    return check_scenario(sc)


def _track_agent(file: str, tid: Any, track: Any, t: np.ndarray) -> Agent | None:
    """The agent of one ScenarioNet track on the scenario's times t (s): its valid
    states, its footprint the median of its valid sizes (else its type's); None
    when it is never valid."""
    where = f"tracks[{tid!r}]"
    state = track.get("state") if isinstance(track, dict) else None
    if not isinstance(state, dict):
        raise ScenarioError(file, f"{where}.state", "missing (expected a dict of arrays)")
    arrays = {}
    for key in STATE_KEYS:
        if key not in state:
            raise ScenarioError(file, f"{where}.state.{key}", "missing")
        arr = np.asarray(state[key])
        if arr.shape[:1] != t.shape:
            raise ScenarioError(
                file,
                f"{where}.state.{key}",
                f"has shape {arr.shape}, expected {t.size} steps (metadata.ts)",
            )
        arrays[key] = arr
    if arrays["position"].ndim != 2 or arrays["position"].shape[1] < 2:
        raise ScenarioError(file, f"{where}.state.position", "expected (T, 2) or (T, 3)")
    if arrays["velocity"].ndim != 2 or arrays["velocity"].shape[1] < 2:
        raise ScenarioError(file, f"{where}.state.velocity", "expected (T, 2)")
    ok = arrays["valid"].astype(bool).reshape(-1)
    if not ok.any():
        return None  # never valid: not an agent
    kind = str(track.get("type", "unknown")).lower()
    lengths = arrays["length"].reshape(-1)[ok].astype(np.float64)
    widths = arrays["width"].reshape(-1)[ok].astype(np.float64)
    length, width = float(np.median(lengths)), float(np.median(widths))
    if not (length > 0 and width > 0):
        length, width = footprint(kind)
    pos = arrays["position"][ok].astype(np.float64)
    vel = arrays["velocity"][ok].astype(np.float64)
    return make_agent(
        file,
        where,
        str(tid),
        t[ok],
        pos[:, 0],
        pos[:, 1],
        length,
        width,
        heading=arrays["heading"].reshape(-1)[ok],
        speed=np.hypot(vel[:, 0], vel[:, 1]),
        agent_type=kind,
    )


def _time(file: str, data: dict, meta: dict) -> np.ndarray:
    if "ts" in meta:
        t = np.asarray(meta["ts"], dtype=np.float64).reshape(-1)
        where = "metadata.ts"
    elif "timestep" in meta and "length" in data:
        t = np.arange(int(data["length"])) * float(meta["timestep"])
        where = "metadata.timestep"
    else:
        raise ScenarioError(file, "metadata.ts", "missing (and no metadata.timestep with length)")
    if t.size == 0 or not np.isfinite(t).all():
        raise ScenarioError(file, where, "expected finite times")
    return t


def _map(file: str, features: Any) -> MapData | None:
    """``LANE_*`` polylines as lanes, ``ROAD_LINE_*``/``ROAD_EDGE_*`` as boundaries
    (a lane whose centre and left bound are the line), ``CROSSWALK`` polygons as areas."""
    if not isinstance(features, dict):
        raise ScenarioError(file, "map_features", "expected a dict")
    lanes: list[Lane] = []
    areas: list[np.ndarray] = []
    for fid, f in features.items():
        if not isinstance(f, dict):
            continue
        kind = str(f.get("type", ""))
        if kind.startswith("LANE") and "polyline" in f:
            line = _xy(f["polyline"])
            if len(line) >= 2:
                lanes.append(Lane(str(fid), line))
        elif kind.startswith(("ROAD_LINE", "ROAD_EDGE")) and "polyline" in f:
            line = _xy(f["polyline"])
            if len(line) >= 2:
                lanes.append(Lane(f"{kind.lower()} {fid}", line, left=line))
        elif kind == "CROSSWALK" and "polygon" in f:
            poly = _xy(f["polygon"])
            if len(poly) >= 3:
                areas.append(poly)
    return MapData(tuple(lanes), tuple(areas)) if lanes or areas else None


def _xy(points: Any) -> np.ndarray:
    arr = np.asarray(points, dtype=np.float64)
    return arr.reshape(len(arr), -1)[:, :2] if arr.ndim >= 1 and arr.size else np.empty((0, 2))

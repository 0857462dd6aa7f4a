"""The scenario data model shared by every reader: agents, map, parameters."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..comfort import STOP_SPEED
from ..limits import MAX_EXTENT
from ..safety.zone import Array
from .errors import ScenarioError
from .params import Params

CANDIDATE = "candidate"  # agent type of an alternative ego track (compare, never an opponent)


@dataclass(frozen=True)
class Agent:
    """One traffic participant. t (s, strictly increasing), x, y (m), heading
    (rad), speed (m/s >= 0): arrays of one length. length, width in m.
    sizes: (T, 2) length and width (m) at each sample where the footprint
    changes along the track (a CommonRoad occupancy set's boxes), else None;
    the safety zones use them (``evaluation.footprint``), while length, width
    stay the vehicle's own (drawn, and used where one size is needed)."""

    id: str
    type: str
    length: float
    width: float
    t: Array
    x: Array
    y: Array
    heading: Array
    speed: Array
    sizes: Array | None = None

    @property
    def span(self) -> tuple[float, float]:
        return float(self.t[0]), float(self.t[-1])

    @property
    def course(self) -> Array:
        """Velocity heading from the positions (rad), held where the agent stands."""
        return derived_heading(self.t, self.x, self.y, fallback=self.heading)


@dataclass(frozen=True)
class Lane:
    id: str
    centerline: Array  # (K, 2)
    left: Array | None = None
    right: Array | None = None


@dataclass(frozen=True)
class MapData:
    """Drawing-only map: lanes and drivable areas (closed polygons, (K, 2))."""

    lanes: tuple[Lane, ...] = ()
    areas: tuple[Array, ...] = ()


@dataclass(frozen=True)
class Scenario:
    """Agents, the ego id, an optional reference path (K, 2) for the ego, a map,
    and the parameters. ``source`` names the file it came from."""

    name: str
    ego: str
    agents: tuple[Agent, ...]
    params: Params = field(default_factory=Params)
    path: Array | None = None
    map: MapData | None = None
    description: str = ""
    source: str = "<memory>"
    format: str = "native"

    def agent(self, agent_id: str, role: str = "ego") -> Agent:
        """The agent ``agent_id``; ``role`` names the field an unknown id came from."""
        for a in self.agents:
            if a.id == agent_id:
                return a
        known = ", ".join(a.id for a in self.agents[:20])
        raise ScenarioError(self.source, role, f"unknown agent id {agent_id!r} (known: {known})")

    @property
    def label(self) -> str:
        """The name, with the file's name beside it when they differ (a CommonRoad
        benchmark id that does not match its file: ``ZAM_Tutorial-1_1_T-1
        (ZAM_Tutorial-1_2_T-1.xml)``)."""
        file = Path(self.source)
        if self.source == "<memory>" or file.stem == self.name:
            return self.name
        return f"{self.name} ({file.name})"

    @property
    def ids(self) -> list[str]:
        return [a.id for a in self.agents]

    @property
    def actors(self) -> list[Agent]:
        """Every agent but the candidate tracks (alternative ego tracks)."""
        return [a for a in self.agents if a.type != CANDIDATE]

    def opponents(self, ego: str | None = None) -> list[Agent]:
        """The agents the ego (id ``ego``, default the scenario's) is judged against:
        every agent but the ego and the candidate tracks (alternative ego tracks)."""
        ego = self.ego if ego is None else ego
        return [a for a in self.actors if a.id != ego]

    def candidate_tracks(self, ego: str | None = None) -> list[Agent]:
        """The candidate tracks (alternative tracks of the ego, id ``ego``, default
        the scenario's) but the ego's own."""
        ego = self.ego if ego is None else ego
        return [a for a in self.agents if a.type == CANDIDATE and a.id != ego]

    def of_types(self, types: Sequence[str], role: str = "--types") -> Scenario:
        """A copy whose opponents are the agents of ``types`` (case-insensitive); the
        ego and the candidate tracks stay. A type that is neither a known one
        (``footprints.KNOWN_TYPES``) nor in the scenario is an error (a typo)."""
        from .footprints import KNOWN_TYPES

        wanted = {t.lower() for t in types}
        here = {a.type.lower() for a in self.agents}
        for i, kind in enumerate(types):
            if kind.lower() not in here | {k.lower() for k in KNOWN_TYPES}:
                found = ", ".join(sorted({a.type for a in self.agents}))
                raise ScenarioError(
                    self.source,
                    role,
                    f"unknown agent type {kind!r} (here: {found}; known: {', '.join(KNOWN_TYPES)})",
                    i,
                )
        keep = tuple(
            a
            for a in self.agents
            if a.id == self.ego or a.type == CANDIDATE or a.type.lower() in wanted
        )
        return replace(self, agents=keep)

    def with_params(self, **changes) -> Scenario:
        """A copy with the parameter ``changes``; a refused value raises a
        :class:`~.params.ParamError` naming the parameter, not the file (the
        changes do not come from it)."""
        return replace(self, params=self.params.updated(**changes))

    def with_ego_track(self, agent: Agent) -> Scenario:
        """A copy whose ego agent is replaced (same id)."""
        agents = tuple(agent if a.id == self.ego else a for a in self.agents)
        return replace(self, agents=agents)


def derived_heading(t: Array, x: Array, y: Array, fallback: Array | None = None) -> Array:
    """Course from positions (rad), unwrapped; held while speed < STOP_SPEED.

    A track that never moves takes ``fallback`` (or 0).
    """
    if t.size < 2:
        return np.zeros_like(t) if fallback is None else np.asarray(fallback, float)
    edge = 2 if t.size > 2 else 1  # second order at the ends too: the jerks differentiate it
    vx, vy = np.gradient(x, t, edge_order=edge), np.gradient(y, t, edge_order=edge)
    moving = np.hypot(vx, vy) >= STOP_SPEED
    if not moving.any():
        return np.zeros_like(t) if fallback is None else np.asarray(fallback, float)
    course = np.arctan2(vy, vx)
    index = np.maximum.accumulate(np.where(moving, np.arange(t.size), -1))
    index = np.where(index < 0, int(np.argmax(moving)), index)
    return np.unwrap(course[index])


def derived_speed(t: Array, x: Array, y: Array) -> Array:
    """Speed from positions (m/s), by central differences."""
    if t.size < 2:
        return np.zeros_like(t)
    return np.hypot(np.gradient(x, t), np.gradient(y, t))


def make_agent(
    file: str,
    where: str,
    agent_id: str,
    t: Sequence[float] | Array,
    x: Sequence[float] | Array,
    y: Sequence[float] | Array,
    length: float,
    width: float,
    heading: Sequence[float] | Array | None = None,
    speed: Sequence[float] | Array | None = None,
    agent_type: str = "car",
    rows: Array | None = None,
    sizes: Array | None = None,
) -> Agent:
    """Validate one track and build the :class:`Agent` (heading, speed derived if absent).

    where: how the message names the agent, e.g. ``agents[1]`` or ``track 7``.
    rows: for tabular sources, the source line of each sample (named in errors).
    sizes: (T, 2) per-sample length and width (m), see :class:`Agent`.
    """

    def locate(i: int) -> str:
        return f"{i}, line {int(rows[i])}" if rows is not None else str(i)

    arrays = {"t": t, "x": x, "y": y, "heading": heading, "speed": speed}
    values = _track_arrays(file, where, arrays, locate)
    _check_footprint(file, where, length, width)
    if "speed" in values and (values["speed"] < 0).any():
        i = int(np.argmax(values["speed"] < 0))
        raise ScenarioError(
            file, f"{where}.speed", f"must be >= 0, got {values['speed'][i]}", locate(i)
        )
    if sizes is not None:
        sizes = _track_sizes(file, where, sizes, values["t"].size, locate)
    t_, x_, y_ = values["t"], values["x"], values["y"]
    head = values.get("heading")
    if head is None:
        head = derived_heading(t_, x_, y_)
    spd = values.get("speed")
    if spd is None:
        spd = derived_speed(t_, x_, y_)
    return Agent(
        str(agent_id),
        str(agent_type),
        float(length),
        float(width),
        t_,
        x_,
        y_,
        np.unwrap(head),
        spd,
        sizes,
    )


def _track_arrays(
    file: str, where: str, arrays: dict[str, Any], locate: Callable[[int], str]
) -> dict[str, Array]:
    """The given (not None) arrays of one track as float arrays of one length: a
    ScenarioError naming ``where`` and the field (and ``locate(index)``) for one
    that is not a list, holds NaN or inf, or has another length than t, for an
    empty track, or for timestamps not increasing."""
    values: dict[str, Array] = {}
    for name, value in arrays.items():
        if value is None:
            continue
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim != 1:
            raise ScenarioError(file, f"{where}.{name}", f"expected a list, got shape {arr.shape}")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ScenarioError(
                file, f"{where}.{name}", f"NaN or inf ({arr[bad[0]]})", locate(bad[0])
            )
        values[name] = arr
    n = values["t"].size
    if n == 0:
        raise ScenarioError(file, f"{where}.t", "empty track")
    for name, arr in values.items():
        if arr.size != n:
            raise ScenarioError(
                file,
                f"{where}.{name}",
                f"has {arr.size} values but t has {n} (arrays must have one length)",
            )
    steps = np.diff(values["t"])
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0)) + 1
        what = "duplicate timestamp" if steps[i - 1] == 0 else "timestamps not sorted"
        raise ScenarioError(
            file, f"{where}.t", f"{what} ({values['t'][i]} after {values['t'][i - 1]})", locate(i)
        )
    return values


def _check_footprint(file: str, where: str, length: float, width: float) -> None:
    """A ScenarioError unless length and width (m) are in (0, ``MAX_EXTENT``]."""
    for name, v in (("length", length), ("width", width)):
        if not (np.isfinite(v) and v > 0):
            raise ScenarioError(file, f"{where}.{name}", f"must be > 0, got {v}")
        if v > MAX_EXTENT:
            raise ScenarioError(
                file,
                f"{where}.{name}",
                f"must be at most {MAX_EXTENT:g} m (larger than any road vehicle), got {v:g}",
            )


def _track_sizes(
    file: str, where: str, sizes: Array, n: int, locate: Callable[[int], str]
) -> Array:
    """Per-sample (length, width) pairs (n, 2) as floats; a ScenarioError for
    another shape or a size not > 0."""
    sizes = np.asarray(sizes, dtype=np.float64)
    if sizes.shape != (n, 2):
        raise ScenarioError(
            file, f"{where}.sizes", f"expected {n} (length, width) pairs, got {sizes.shape}"
        )
    bad = np.flatnonzero(~(np.isfinite(sizes) & (sizes > 0)).all(axis=1))
    if bad.size:
        raise ScenarioError(
            file, f"{where}.sizes", f"must be > 0, got {sizes[bad[0]]}", locate(bad[0])
        )
    return sizes


STILL_RADIUS = 0.5  # m: a track whose every position lies this close to its median never moves


def median(values: Array) -> float:
    """``np.median`` of a finite 1-D array (the mean of the two middle values for
    an even count), without its per-call overhead (it is called per agent)."""
    v = np.sort(values)
    m = v.size // 2
    return float(v[m]) if v.size % 2 else float((v[m - 1] + v[m]) / 2)


def never_moves(agent: Agent) -> bool:
    """Whether every position of ``agent`` lies within ``STILL_RADIUS`` of their median."""
    x, y = median(agent.x), median(agent.y)
    return bool(np.hypot(agent.x - x, agent.y - y).max() <= STILL_RADIUS)


def standing(agent: Agent, t: Array) -> Agent:
    """``agent`` standing still at the times ``t`` (s, the whole scenario), at the
    median of its positions and headings, speed 0; id, type and footprint kept."""
    n = t.size
    return replace(
        agent,
        t=np.asarray(t, dtype=np.float64),
        x=np.full(n, median(agent.x)),
        y=np.full(n, median(agent.y)),
        heading=np.full(n, median(agent.heading)),
        speed=np.zeros(n),
    )


def hold_still(
    agents: Sequence[Agent],
    t: Array,
    ego: str | None,
    static_types: Sequence[str] = (),
    still: Sequence[bool] | None = None,
) -> tuple[Agent, ...]:
    """Recorded agents with the static ones standing still for the whole scenario
    (the times ``t``, s): those of a ``static_types`` type and those that never move
    (:func:`never_moves`, or ``still[i]`` for agent i where a reader computed it for
    all at once), seen for part of it or all. The ego keeps its track."""

    def static(i: int, a: Agent) -> bool:
        return a.type in static_types or (never_moves(a) if still is None else bool(still[i]))

    return tuple(
        standing(a, t) if a.id != ego and static(i, a) else a for i, a in enumerate(agents)
    )


def check_scenario(sc: Scenario) -> Scenario:
    """Checks across agents: unique ids, a known ego."""
    seen: set[str] = set()
    for i, a in enumerate(sc.agents):
        if a.id in seen:
            raise ScenarioError(sc.source, "agents", f"duplicate agent id {a.id!r}", i)
        seen.add(a.id)
    if not sc.agents:
        raise ScenarioError(sc.source, "agents", "no agents")
    sc.agent(sc.ego)  # raises for an unknown ego
    if sc.path is not None and (sc.path.ndim != 2 or len(sc.path) < 2):
        raise ScenarioError(sc.source, "path", "needs at least 2 points")
    return sc

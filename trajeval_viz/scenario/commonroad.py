"""CommonRoad XML scenarios (format 2018b and 2020a), read with the standard library.

ElementTree does not fetch external entities, and expat (>= 2.4) refuses entity
expansion bombs: both are "malformed XML" errors.

Not with ``commonroad-io``: it pins ``protobuf==3.20.2`` exactly, which the
Waymo reader's generated module (protobuf 7) cannot run on, and it brings
shapely, matplotlib and more for what is here a few hundred lines of XML
walking.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .model import Agent, Lane, MapData, Scenario, check_scenario, make_agent
from .params import Params

MATCH_POSITION = 0.5  # m: the planning problem's initial state is that of an obstacle
MATCH_SPEED = 0.5  # m/s


def load_commonroad(path: str | Path, ego: str | None = None) -> Scenario:
    """Read a CommonRoad ``.xml``: dynamic obstacles as agents, static obstacles as
    agents standing still for the whole scenario (type kept), lanelets as the map.

    The ego defaults to the dynamic obstacle whose initial state matches the
    planning problem's (same time step, position within 0.5 m, speed within
    0.5 m/s when both are given), else the lowest id (numeric ids in numeric
    order) of those with at least 3 states (evaluating the ego's jerk needs 3),
    else the lowest id.
    """
    file = str(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        line, col = err.position
        reason = str(err).split(":")[0]  # expat's words, e.g. "undefined entity"
        raise ScenarioError(
            file, "", f"malformed XML at line {line}, column {col + 1} ({reason})"
        ) from None
    except OSError as err:
        raise ScenarioError(file, "", f"cannot read it ({err.strerror})") from None
    if root.tag != "commonRoad":
        raise ScenarioError(
            file, "", f"not a CommonRoad scenario (root element <{root.tag}>, not <commonRoad>)"
        )
    version = root.get("commonRoadVersion", "?")
    dt = _float(file, "commonRoad@timeStepSize", root.get("timeStepSize"))
    if not dt > 0:
        raise ScenarioError(file, "commonRoad@timeStepSize", f"must be > 0, got {dt}")
    obstacles = [o for o in root.findall("dynamicObstacle")] + [
        o for o in root.findall("obstacle") if (o.findtext("role") or "").strip() == "dynamic"
    ]
    if not obstacles:
        raise ScenarioError(
            file, "dynamicObstacle", "no dynamic obstacles (nothing moves, so nothing to evaluate)"
        )
    agents = [_agent(file, o, dt) for o in obstacles]
    agents.sort(key=lambda a: _id_key(a[0].id))
    ego_id = str(ego) if ego is not None else _default_ego(file, root, agents)
    span = _span([a for a, _ in agents], dt)
    statics = [_static_agent(file, o, span) for o in _static_obstacles(root)]
    sc = Scenario(
        name=root.get("benchmarkID") or Path(path).stem,
        ego=ego_id,
        agents=tuple(sorted([a for a, _ in agents] + statics, key=lambda a: _id_key(a.id))),
        params=Params(smoothing="savgol"),  # recorded (or quantized) states
        map=_lanelets(file, root),
        description=(
            f"CommonRoad {version} scenario {root.get('benchmarkID', '')}, time step {dt:g} s"
        ).replace("  ", " "),
        source=file,
        format="commonroad",
    )
    return check_scenario(sc)


def _static_obstacles(root: ET.Element) -> list[ET.Element]:
    """``<staticObstacle>`` (2020a) and ``<obstacle>`` with role static (2018b)."""
    return root.findall("staticObstacle") + [
        o for o in root.findall("obstacle") if (o.findtext("role") or "").strip() == "static"
    ]


def _span(agents: list[Agent], dt: float) -> np.ndarray:
    """The scenario's time steps (s): every step of ``dt`` from the first time of any
    dynamic obstacle to the last."""
    first = round(min(a.t[0] for a in agents) / dt)
    last = round(max(a.t[-1] for a in agents) / dt)
    return np.arange(first, last + 1) * dt


def _static_agent(file: str, obstacle: ET.Element, span: np.ndarray) -> Agent:
    """A static obstacle as an agent standing at its initial state for the whole
    scenario (the times ``span``), its type kept."""
    oid = obstacle.get("id")
    if oid is None:
        raise ScenarioError(file, f"{obstacle.tag}.id", "missing")
    where = f"{obstacle.tag} {oid}"
    length, width = _shape(file, where, obstacle)
    initial = obstacle.find("initialState")
    if initial is None:
        raise ScenarioError(file, f"{where}.initialState", "missing")
    x, y = _position(file, f"{where}.initialState", initial)
    h = _value(file, f"{where}.initialState.orientation", initial.find("orientation")) or 0.0
    n = span.size
    return make_agent(
        file,
        where,
        oid,
        span,
        np.full(n, x),
        np.full(n, y),
        length,
        width,
        heading=np.full(n, h),
        speed=np.zeros(n),
        agent_type=(obstacle.findtext("type") or "unknown").strip(),
    )


def _shape(file: str, where: str, obstacle: ET.Element) -> tuple[float, float]:
    """Length and width (m) of an obstacle's rectangle, or a circle's diameter twice."""
    shape = obstacle.find("shape")
    rect = shape.find("rectangle") if shape is not None else None
    circle = shape.find("circle") if shape is not None else None
    if rect is not None:
        length = _float(file, f"{where}.shape.rectangle.length", rect.findtext("length"))
        width = _float(file, f"{where}.shape.rectangle.width", rect.findtext("width"))
        return length, width
    if circle is not None:
        diameter = 2 * _float(file, f"{where}.shape.circle.radius", circle.findtext("radius"))
        return diameter, diameter
    inner = [c.tag for c in shape] if shape is not None else []
    raise ScenarioError(
        file, f"{where}.shape", f"expected a rectangle or a circle, got {inner or 'none'}"
    )


def _id_key(agent_id: str) -> tuple[int, int | str]:
    """Numeric ids in numeric order, then the others by text."""
    return (0, int(agent_id)) if agent_id.lstrip("-").isdigit() else (1, agent_id)


def _float(file: str, where: str, text: str | None) -> float:
    try:
        return float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        what = "missing" if text is None else f"expected a number, got {text.strip()!r}"
        raise ScenarioError(file, where, what) from None


def _value(file: str, where: str, elem: ET.Element | None) -> float | None:
    """An ``<exact>`` value, or the middle of ``<intervalStart>``/``<intervalEnd>``."""
    if elem is None:
        return None
    exact = elem.findtext("exact")
    if exact is not None:
        return _float(file, where, exact)
    lo, hi = elem.findtext("intervalStart"), elem.findtext("intervalEnd")
    if lo is not None and hi is not None:
        return 0.5 * (_float(file, where, lo) + _float(file, where, hi))
    raise ScenarioError(file, where, "expected <exact> or <intervalStart>/<intervalEnd>")


def _position(file: str, where: str, state: ET.Element) -> tuple[float, float]:
    pos = state.find("position")
    if pos is None:
        raise ScenarioError(file, f"{where}.position", "missing")
    point = pos.find("point")
    if point is None:  # a position given as a shape: its centre
        point = pos.find("./*/center")
    if point is None:
        raise ScenarioError(file, f"{where}.position", "expected a <point> (or a shape's centre)")
    return (
        _float(file, f"{where}.position.x", point.findtext("x")),
        _float(file, f"{where}.position.y", point.findtext("y")),
    )


def _agent(file: str, obstacle: ET.Element, dt: float):
    """The agent of one dynamic obstacle, and its initial (step, x, y, speed)."""
    oid = obstacle.get("id")
    if oid is None:
        raise ScenarioError(file, f"{obstacle.tag}.id", "missing")
    where = f"{obstacle.tag} {oid}"
    kind = (obstacle.findtext("type") or "unknown").strip()
    length, width = _shape(file, where, obstacle)
    initial = obstacle.find("initialState")
    if initial is None:
        raise ScenarioError(file, f"{where}.initialState", "missing")
    states = [initial] + obstacle.findall("trajectory/state")
    n = len(states)
    step, x, y = np.empty(n), np.empty(n), np.empty(n)
    heading, speed = np.empty(n), np.empty(n)
    has_heading = has_speed = True
    for i, s in enumerate(states):
        at = f"{where}.initialState" if i == 0 else f"{where}.trajectory.state[{i - 1}]"
        time = _value(file, f"{at}.time", s.find("time"))
        if time is None:
            raise ScenarioError(file, f"{at}.time", "missing")
        step[i] = time
        x[i], y[i] = _position(file, at, s)
        h = _value(file, f"{at}.orientation", s.find("orientation"))
        v = _value(file, f"{at}.velocity", s.find("velocity"))
        has_heading &= h is not None
        has_speed &= v is not None
        heading[i] = h if h is not None else 0.0
        speed[i] = v if v is not None else 0.0
    agent = make_agent(
        file,
        where,
        oid,
        step * dt,
        x,
        y,
        length,
        width,
        heading=heading if has_heading else None,
        # CommonRoad velocities are signed along the orientation; the model's speed is >= 0
        speed=np.abs(speed) if has_speed else None,
        agent_type=kind,
    )
    return agent, (step[0], x[0], y[0], speed[0] if has_speed else None)


def _default_ego(file: str, root: ET.Element, agents) -> str:
    """The obstacle matching the first planning problem's initial state, else the lowest id
    of those with at least 3 states, else the lowest id."""
    problem = root.find("planningProblem/initialState")
    if problem is not None:
        try:
            px, py = _position(file, "planningProblem.initialState", problem)
            pt = _value(file, "planningProblem.initialState.time", problem.find("time"))
            pv = _value(file, "planningProblem.initialState.velocity", problem.find("velocity"))
        except ScenarioError:
            pt = None  # an unusual planning problem: fall back to the lowest id
        if pt is not None:
            for agent, (step, x, y, v) in agents:
                if (
                    step == pt
                    and np.hypot(x - px, y - py) <= MATCH_POSITION
                    and (v is None or pv is None or abs(abs(v) - abs(pv)) <= MATCH_SPEED)
                ):
                    return agent.id
    long_enough = [a for a, _ in agents if a.t.size >= 3]  # the ego's jerk needs 3 steps
    return (long_enough or [agents[0][0]])[0].id


def _points(file: str, where: str, bound: ET.Element | None) -> np.ndarray:
    if bound is None:
        raise ScenarioError(file, where, "missing")
    pts = bound.findall("point")
    out = np.empty((len(pts), 2))
    for i, p in enumerate(pts):
        out[i] = (
            _float(file, f"{where}.point[{i}].x", p.findtext("x")),
            _float(file, f"{where}.point[{i}].y", p.findtext("y")),
        )
    return out


def _lanelets(file: str, root: ET.Element) -> MapData | None:
    """Every lanelet: left and right bounds, the centre their pointwise mean (CommonRoad
    bounds have one point each per station) or else resampled."""
    from .interaction_csv import _centerline

    lanes = []
    for k, lanelet in enumerate(root.findall("lanelet")):
        where = f"lanelet[{k}] (id {lanelet.get('id')})"
        left = _points(file, f"{where}.leftBound", lanelet.find("leftBound"))
        right = _points(file, f"{where}.rightBound", lanelet.find("rightBound"))
        if len(left) < 2 or len(right) < 2:
            continue
        centre = 0.5 * (left + right) if len(left) == len(right) else _centerline(left, right)
        lanes.append(Lane(str(lanelet.get("id")), centre, left, right))
    return MapData(tuple(lanes)) if lanes else None

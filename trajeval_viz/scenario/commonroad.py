"""CommonRoad XML scenarios (format 2018b and 2020a), read with the standard library.

ElementTree does not fetch external entities, and expat (>= 2.4) refuses entity
expansion bombs: both are "malformed XML" errors.

Not with ``commonroad-io``: it pins ``protobuf==3.20.2`` exactly, which the
Waymo reader's generated module (protobuf 7) cannot run on, and it brings
shapely, matplotlib and more for what is here a few hundred lines of XML
walking.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .model import Agent, Lane, MapData, Scenario, check_scenario, derived_speed, make_agent
from .params import Params

MATCH_POSITION = 0.5  # m: the planning problem's initial state is that of an obstacle
MATCH_SPEED = 0.5  # m/s
# An occupancy shape is "too irregular for a box" when it covers less than this
# share of its box (the minimum-area rectangle around it): a circle, read as its
# 2r square everywhere, covers pi/4 = 78.5% and passes
BOX_COVER = 0.75
COVER_ROWS = 64  # scanlines measuring the union of several shapes (their cover)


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
    notes: list[tuple[str, bool]] = []  # occupancy sets read, and whether too irregular
    agents = [_agent(file, o, dt, notes) for o in obstacles]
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
        description=_about(root, version, dt, Path(path))
        + "".join(f". {note}" for note, _ in notes),
        source=file,
        format="commonroad",
    )
    for note, irregular in notes:
        if irregular:
            print(f"trajeval-viz: warning: {file}: {note}", file=sys.stderr)
    return check_scenario(sc)


def _about(root: ET.Element, version: str, dt: float, path: Path) -> str:
    """'CommonRoad 2020a scenario ZAM_Urban-7_1_S-1, time step 0.25 s', and where the
    benchmark id is not the file's name, that it is not (the name shown is the id)."""
    bench = root.get("benchmarkID", "")
    other = f" (its benchmarkID; the file is {path.name})" if bench and bench != path.stem else ""
    return f"CommonRoad {version} scenario {bench}{other}, time step {dt:g} s".replace("  ", " ")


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


def _agent(file: str, obstacle: ET.Element, dt: float, notes: list[tuple[str, bool]]):
    """The agent of one dynamic obstacle, and its initial (step, x, y, speed). An
    obstacle given by an occupancy set (and no trajectory) is read per step
    (:func:`_occupancy_agent`); a note on its irregular shapes joins ``notes``."""
    oid = obstacle.get("id")
    if oid is None:
        raise ScenarioError(file, f"{obstacle.tag}.id", "missing")
    where = f"{obstacle.tag} {oid}"
    kind = (obstacle.findtext("type") or "unknown").strip()
    length, width = _shape(file, where, obstacle)
    initial = obstacle.find("initialState")
    if initial is None:
        raise ScenarioError(file, f"{where}.initialState", "missing")
    occupancies = obstacle.findall("occupancySet/occupancy")
    if occupancies and not obstacle.findall("trajectory/state"):
        return _occupancy_agent(file, where, obstacle, initial, occupancies, dt, notes)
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


def _occupancy_agent(
    file: str,
    where: str,
    obstacle: ET.Element,
    initial: ET.Element,
    occupancies: list[ET.Element],
    dt: float,
    notes: list[tuple[str, bool]],
):
    """An obstacle given by its occupancy set: the initial state (exact, with the
    obstacle's own shape), then one sample per occupancy after it, whose shape's
    box (:func:`_box`) gives the centre, the heading (of its two axes, the one
    nearer the previous sample's heading) and the size. Speeds come from the
    centres (the initial state's velocity where given). ``notes`` gets a
    sentence saying so, flagged when shapes cover less than ``BOX_COVER`` of
    their box."""
    oid = obstacle.get("id")
    length, width = _shape(file, where, obstacle)
    at0 = f"{where}.initialState"
    t0 = _value(file, f"{at0}.time", initial.find("time"))
    if t0 is None:
        raise ScenarioError(file, f"{at0}.time", "missing")
    x0, y0 = _position(file, at0, initial)
    h0 = _value(file, f"{at0}.orientation", initial.find("orientation"))
    v0 = _value(file, f"{at0}.velocity", initial.find("velocity"))
    rows = [(t0, x0, y0, h0 or 0.0, length, width, 1.0, -1)]
    timed = []
    for k, occ in enumerate(occupancies):
        at = f"{where}.occupancySet.occupancy[{k}]"
        time = _value(file, f"{at}.time", occ.find("time"))
        if time is None:
            raise ScenarioError(file, f"{at}.time", "missing")
        if time > t0:  # the initial state is the obstacle's known state at its time
            timed.append((time, k, occ))
    for time, k, occ in sorted(timed, key=lambda e: (e[0], e[1])):
        at = f"{where}.occupancySet.occupancy[{k}]"
        cx, cy, axis, extents, cover = _box(file, f"{at}.shape", occ.find("shape"))
        prev = rows[-1][3]
        if axis is None:  # a circle: no axis of its own
            axis = prev
        turn = np.angle(np.exp(1j * (axis - prev)))  # the nearer of the box's two axes
        if abs(turn) > np.pi / 4 and extents[2]:
            axis, extents = axis + np.pi / 2, (extents[1], extents[0], True)
            turn = np.angle(np.exp(1j * (axis - prev)))
        rows.append((time, cx, cy, prev + turn if extents[2] else axis, *extents[:2], cover, k))
    t, x, y, heading, lengths, widths, cover, index = (np.array(c) for c in zip(*rows, strict=True))
    speed = derived_speed(t * dt, x, y)
    if v0 is not None:
        speed[0] = abs(v0)
    dropped = len(occupancies) - len(timed)
    own = (length, width)
    notes.append(
        _occupancy_note(where, len(occupancies), dropped, t, lengths, widths, cover, index, own)
    )
    agent = make_agent(
        file,
        where,
        oid,
        t * dt,
        x,
        y,
        length,
        width,
        heading=heading,
        speed=speed,
        agent_type=(obstacle.findtext("type") or "unknown").strip(),
        sizes=np.stack((lengths, widths), -1),
    )
    return agent, (t[0], x0, y0, v0)


def _occupancy_note(
    where: str,
    shapes: int,
    dropped: int,
    t: np.ndarray,
    lengths: np.ndarray,
    widths: np.ndarray,
    cover: np.ndarray,
    index: np.ndarray,
    own: tuple[float, float],
) -> tuple[str, bool]:
    """The sentence saying how an occupancy set of ``shapes`` shapes was read
    (``dropped`` at or before the initial state; per sample: time step t, box
    length and width, how much of its box each shape covers, its occupancy
    index; ``own``: the obstacle's own shape), flagged when a shape covers less
    than ``BOX_COVER`` of its box."""
    length, width = own
    kept = f" ({dropped} at or before the initial state's time: that state kept)" if dropped else ""
    note = (
        f"{where}: an occupancy set of {shapes} shapes{kept}, read per time step as "
        f"boxes (centre, heading and size: {lengths[1:].min():.3g}–{lengths[1:].max():.3g} m by "
        f"{widths[1:].min():.3g}–{widths[1:].max():.3g} m; its own shape "
        f"{length:g} × {width:g} m at the initial state)"
        if t.size > 1
        else f"{where}: an occupancy set with no shape after the initial state"
    )
    loose = np.flatnonzero(cover < BOX_COVER)
    if loose.size:
        worst = loose[np.argmin(cover[loose])]
        steps = ", ".join(f"{t[i]:g}" for i in loose)
        note += (
            f"; {loose.size} of the shapes are too irregular for a box (covering less than "
            f"{BOX_COVER:.0%} of it, read as the box all the same): time steps {steps}, the "
            f"least covering {cover[worst]:.0%} (occupancy[{index[worst]}])"
        )
    return note, bool(loose.size)


def _box(
    file: str, where: str, shape: ET.Element | None
) -> tuple[float, float, float | None, tuple[float, float, bool], float]:
    """The box of an occupancy's shape: centre (m), axis (rad; None for a circle),
    (length along the axis, width, whether the axis may be swapped for the
    other one), and the share of the box the shape covers. A rectangle is its
    own box (its orientation kept), a circle its 2r square (covering pi/4), a
    polygon or several shapes (a ``shapeGroup``, or more than one under
    ``shape``) their minimum-area rectangle; a single polygon's cover is
    exact (shoelace), several shapes' the area of their union by scanlines
    (:func:`_union_area`)."""
    parts = [c for c in shape] if shape is not None else []
    if len(parts) == 1 and parts[0].tag == "shapeGroup":
        parts = list(parts[0])
    if not parts:
        raise ScenarioError(file, where, "expected a rectangle, circle, polygon or shapeGroup")
    outlines = []  # each part as a polygon (K, 2)
    for i, part in enumerate(parts):
        at = f"{where}.{part.tag}" if len(parts) == 1 else f"{where}.{part.tag}[{i}]"
        if part.tag == "rectangle":
            ln = _float(file, f"{at}.length", part.findtext("length"))
            wd = _float(file, f"{at}.width", part.findtext("width"))
            h = _float(file, f"{at}.orientation", part.findtext("orientation") or "0")
            c = _centre(file, at, part)
            if len(parts) == 1:
                return float(c[0]), float(c[1]), h, (ln, wd, False), 1.0
            u, v = np.array([np.cos(h), np.sin(h)]), np.array([-np.sin(h), np.cos(h)])
            corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
            outlines.append(np.array([c + a * ln / 2 * u + b * wd / 2 * v for a, b in corners]))
        elif part.tag == "circle":
            r = _float(file, f"{at}.radius", part.findtext("radius"))
            c = _centre(file, at, part)
            if len(parts) == 1:
                return float(c[0]), float(c[1]), None, (2 * r, 2 * r, False), np.pi / 4
            a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
            outlines.append(c + r * np.stack((np.cos(a), np.sin(a)), -1))
        elif part.tag == "polygon":
            poly = _points(file, at, part)
            if len(poly) < 3:
                raise ScenarioError(file, at, f"a polygon needs 3 points, got {len(poly)}")
            outlines.append(poly)
        else:
            raise ScenarioError(
                file, at, f"expected a rectangle, circle, polygon or shapeGroup, got {part.tag}"
            )
    cx, cy, axis, ln, wd = min_area_box(np.concatenate(outlines))
    if not (ln > 1e-9 and wd > 1e-9):
        raise ScenarioError(file, where, f"a shape of no area (its box is {ln:g} x {wd:g} m)")
    if len(outlines) == 1:
        px, py = outlines[0][:, 0], outlines[0][:, 1]
        cover = 0.5 * abs(float(np.dot(px, np.roll(py, -1)) - np.dot(py, np.roll(px, -1))))
        cover /= ln * wd
    else:
        cover = _union_area(outlines, wd) / (ln * wd)
    return cx, cy, axis, (ln, wd, True), min(cover, 1.0)


def _union_area(outlines: list[np.ndarray], span: float, rows: int = COVER_ROWS) -> float:
    """The area (m²) of the union of polygons, by scanlines: on each of ``rows``
    lines of constant y across their extent, the x intervals inside each
    polygon (even-odd rule) are merged and measured; midpoint rule in y."""
    y_lo = min(float(o[:, 1].min()) for o in outlines)
    y_hi = max(float(o[:, 1].max()) for o in outlines)
    h = (y_hi - y_lo) / rows
    y = y_lo + h * (np.arange(rows) + 0.5)[:, None]
    starts, ends = [], []
    for o in outlines:
        a, b = o, np.roll(o, -1, axis=0)
        crosses = (a[:, 1] > y) != (b[:, 1] > y)  # (rows, K)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        m = max(int(crosses.sum(axis=1).max()), 1)  # an even count per row
        x = np.where(crosses, x, np.inf)
        x = np.sort(np.partition(x, m - 1, axis=1)[:, :m] if m < x.shape[1] else x, axis=1)
        x = np.where(np.isfinite(x), x, np.nan)
        starts.append(x[:, 0::2])
        ends.append(x[:, 1::2])
    events = np.concatenate(starts + ends, axis=1)
    step = np.concatenate(
        [np.ones(s.shape) for s in starts] + [-np.ones(e.shape) for e in ends], axis=1
    )
    step[np.isnan(events)] = 0
    order = np.argsort(np.where(np.isnan(events), np.inf, events), axis=1)
    events, step = np.take_along_axis(events, order, 1), np.take_along_axis(step, order, 1)
    inside = np.cumsum(step, axis=1)[:, :-1] > 0  # covered between an event and the next
    widths = np.nan_to_num(np.diff(events, axis=1))
    return float(np.sum(np.where(inside, widths, 0.0)) * h)


def _centre(file: str, where: str, part: ET.Element) -> np.ndarray:
    centre = part.find("center")
    if centre is None:
        return np.zeros(2)
    return np.array(
        [
            _float(file, f"{where}.center.x", centre.findtext("x")),
            _float(file, f"{where}.center.y", centre.findtext("y")),
        ]
    )


def min_area_box(points: np.ndarray) -> tuple[float, float, float, float, float]:
    """The minimum-area rectangle around points (K, 2): centre x, y (m), the
    direction (rad) of its side along one hull edge, that side's length and the
    other's (m). One of its sides lies on an edge of the convex hull (Freeman &
    Shapira 1975), so every hull edge's direction is tried, in one batch."""
    hull = _hull(points)
    edges = np.diff(np.vstack((hull, hull[:1])), axis=0)
    angle = np.arctan2(edges[:, 1], edges[:, 0])
    c, s = np.cos(angle), np.sin(angle)
    u = hull[:, :1] * c + hull[:, 1:] * s  # (K, E): coordinates along each direction
    v = -hull[:, :1] * s + hull[:, 1:] * c
    du, dv = u.max(0) - u.min(0), v.max(0) - v.min(0)
    k = int(np.argmin(du * dv))
    mu, mv = (u.max(0)[k] + u.min(0)[k]) / 2, (v.max(0)[k] + v.min(0)[k]) / 2
    cx, cy = mu * c[k] - mv * s[k], mu * s[k] + mv * c[k]
    return float(cx), float(cy), float(angle[k]), float(du[k]), float(dv[k])


def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (H, 2) of points, counter-clockwise (Andrew's monotone chain,
    on Python floats: a few hundred points per shape)."""
    pts = sorted(set(map(tuple, points.tolist())))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for px, py in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (py - ay) - (by - ay) * (px - ax) > 0:  # a left turn at b
                    break
                out.pop()
            out.append((px, py))
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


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
    from .interaction_csv import centerline

    lanes = []
    for k, lanelet in enumerate(root.findall("lanelet")):
        where = f"lanelet[{k}] (id {lanelet.get('id')})"
        left = _points(file, f"{where}.leftBound", lanelet.find("leftBound"))
        right = _points(file, f"{where}.rightBound", lanelet.find("rightBound"))
        if len(left) < 2 or len(right) < 2:
            continue
        centre = 0.5 * (left + right) if len(left) == len(right) else centerline(left, right)
        lanes.append(Lane(str(lanelet.get("id")), centre, left, right))
    return MapData(tuple(lanes)) if lanes else None

"""The 3D scene: map, agents, safety zones, overlap polygons and gap segments.

Handles are created once per scenario and then mutated in place on every time
or parameter change. Every line handle has one uniform colour for its whole
life (viser renders a line whose colours later become per-vertex grey, and
per-vertex colours washed out), so lines are grouped by colour.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import viser

from trajeval_viz.drawing import (
    GROUND_GRID,
    NEAREST_GAPS,
    RING_MARGIN,
    ZONE_GROUPS,
    agent_text,
    boxes,
    car_points,
    chevrons,
    edge_points,
    gap_text,
    heading_wxyz,
    linear_rgb,
    map_lines,
    map_strokes,
    outlines,
    step_zones,
    worst_ring,
)
from trajeval_viz.evaluation import DISAGREE_RATIO, align, zones_at
from trajeval_viz.palette import (
    CANDIDATE,
    EGO,
    GAP,
    MAP,
    OPPONENTS,
    OPTIMIZED,
    OVERLAP,
    RGB,
    agent_color,
    tint,
)
from trajeval_viz.scenario import Scenario
from trajeval_viz.viser_scene import (
    BOX_HEIGHT,
    add_agent_boxes,
    add_lines,
    add_polygons,
    box_sizes,
    move_boxes,
    set_lines,
    set_polygons,
)

from .camera import visible_box
from .fmt import interaction, short_id
from .replays import is_closed_loop, tick_at, tick_strips
from .session import OPTIMIZED as SHOWN_OPTIMIZED
from .session import ORIGINAL, Session

FIRST_OVERLAP: RGB = (236, 72, 153)  # pink: the ego's footprint at its first overlap
WORST_RING: RGB = (17, 24, 39)  # the ring around the worst opponent
EXACT_GAP: RGB = (192, 38, 211)  # fuchsia: the exact gap where the method's D is off
Z_ZONE, Z_POLY, Z_GAP, Z_MARK = 0.06, 0.1, 0.14, 1.5
GROUND_MARGIN = 150.0  # m the ground grid reaches beyond the tracks and the map
Z_LABEL = 2.0  # m: the highest label (id and moment labels; gap labels at 0.5)
LAYERS = ("map", "trajectories", "closed_loop", "zones", "ghosts", "polygons", "gaps", "labels")
GHOST_TINT = 0.55  # the track not shown, and future zones: lighter
PREDICTION_ERROR: RGB = (55, 65, 81)  # the closed loop's predicted-to-real segments
Z_PLAN = 0.08


LABEL_PRIORITY = (  # the first keeps its place when two labels collide
    "labels/worst",
    "labels/selected",
    "labels/ego",
    "gap_label",
    "exact_gap_label",
    "labels/first_overlap",
    "labels/contact_at",
)
# a label's text size on screen at font_screen_scale 1 (a character's width scales
# with it): a little more than drawn, 5.65 px a character measured in Chromium
# (7.5 took labels' boxes 13 px beyond the text either side of a 15-character one)
CHAR_PX, LINE_PX = 6.0, 18.0
LABEL_CLEARANCE_PX = 4.0  # px kept free around what labels explain
SEGMENT_PIECES = 16  # a gap segment kept free as this many boxes along it
LABEL_STEPS_PX = (6.0, 12.0, 20.0, 30.0, 42.0, 56.0, 72.0, 90.0, 110.0, 135.0, 160.0)
"""px from a label's home: the places tried, each on 17 sides; the nearest good one wins"""
LEADER_PX = 12.0  # px: a label further from what it names gets a leader line to it
# what a place costs beyond its distance (px): text over a box it does not name, over
# a zone's edge, a leader across a box or an overlap area, across a car, across a label
COVER_BOX_PX, COVER_EDGE_PX, LEADER_SOLID_PX, LEADER_CAR_PX = 1000.0, 90.0, 150.0, 150.0
LEADER_LABEL_PX = 600.0  # a leader through another label's text: worse than most
COVER_TRACK_PX = 45.0  # text over the shown ego track (bold, through the ego's label's home)
OFF_SIDE_PX = 2.0  # a side other than the preferred one
STAY_PX = 20.0  # the side and step a label took last time: it stays unless 20 px better
FAR_PX = 60.0  # px: beyond it, a place's distance counts double (long leaders clutter)
LEADER: RGB = (75, 85, 99)  # dark grey, thin: a leader line from a label to what it names


def _text_box(label, mpp: float, at=None, anchor: str | None = None) -> tuple[float, ...]:
    """The ground box (x0, y0, x1, y1) a label's text covers from its anchor (or
    were it at ``at`` with ``anchor``)."""
    scale = float(getattr(label, "font_screen_scale", 1.0))
    w, h = len(label.text) * CHAR_PX * scale * mpp, LINE_PX * mpp
    x, y = (float(v) for v in (label.position if at is None else at)[:2])
    vert, horiz = (label.anchor if anchor is None else anchor).split("-")
    x0 = {"left": x, "center": x - w / 2, "right": x - w}[horiz]
    y0 = {"bottom": y, "center": y - h / 2, "top": y - h}[vert]
    return x0, y0, x0 + w, y0 + h


def _overlaps(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _hits(box: tuple[float, ...], boxes: np.ndarray) -> bool:
    """Whether the ground box ``box`` overlaps any of ``boxes`` (B, 4)."""
    b = boxes
    across = (box[0] < b[:, 2]) & (b[:, 0] < box[2])
    return bool(np.any(across & (box[1] < b[:, 3]) & (b[:, 1] < box[3])))


def _nearest_on(box: tuple[float, ...], point: np.ndarray) -> np.ndarray:
    """The point of the ground box (x0, y0, x1, y1) nearest ``point`` (2,)."""
    return np.clip(point, box[:2], box[2:])


def _segment_boxes(a: np.ndarray, b: np.ndarray, pieces: int) -> list[tuple[float, ...]]:
    """The segment from ``a`` to ``b`` (m) as ``pieces`` ground boxes along it."""
    ends = a + np.linspace(0, 1, pieces + 1)[:, None] * (b - a)
    return [
        (*np.minimum(p, q), *np.maximum(p, q)) for p, q in zip(ends[:-1], ends[1:], strict=True)
    ]


_LEADER_F = np.linspace(0.0, 1.0, 32)[:, None]


def _padded(boxes: list, pad: float) -> np.ndarray:
    """Ground boxes (B, 4) (x0, y0, x1, y1), each grown by ``pad`` (m) on every side."""
    b = np.asarray(boxes, float).reshape(-1, 4)
    return b + np.array([-pad, -pad, pad, pad])


def _leader_points(home, end, pad: float) -> np.ndarray:
    """Points (n, 2) along a leader line from ``home`` to ``end`` (m), beyond
    ``3 pad`` from home (where it leaves what it names)."""
    pts = home + _LEADER_F * (end - home)
    return pts[np.hypot(*(pts - home).T) > 3 * pad]


def _crosses(points: np.ndarray, boxes: np.ndarray) -> bool:
    """Whether any of ``points`` (n, 2) lies inside any of ``boxes`` (B, 4)."""
    if not len(boxes) or not len(points):
        return False
    p, b = points[:, None, :], boxes[None]
    inside = (p[..., 0] > b[..., 0]) & (p[..., 0] < b[..., 2])
    return bool((inside & (p[..., 1] > b[..., 1]) & (p[..., 1] < b[..., 3])).any())


class Around(NamedTuple):
    """What a label is placed among (ground boxes (x0, y0, x1, y1), points (n, 2),
    m): ``mpp`` m per px; ``taken`` the boxes no text covers; ``view`` the canvas;
    ``solid`` and ``thin`` the boxes (agents', overlap areas; placed labels) a
    leader had rather not cross; ``pieces`` the other gaps' segments no leader
    crosses; ``cars`` the points of each box it does not name; ``edges`` the
    zones' outlines' points (n, 3): x, y (m) and the zone's index; ``track`` the
    shown ego track's points (n, 2)."""

    mpp: float
    taken: list
    view: tuple
    solid: list
    thin: list
    pieces: list
    cars: list
    edges: np.ndarray
    track: np.ndarray = np.zeros((0, 2))


def _covers(box: tuple[float, ...], points: np.ndarray) -> bool:
    """Whether any of ``points`` (n, 2) lies inside the ground box ``box``."""
    x, y = points[:, 0], points[:, 1]
    return bool(np.any((x > box[0]) & (x < box[2]) & (y > box[1]) & (y < box[3])))


def _crossed(box: tuple[float, ...], edges: np.ndarray) -> int:
    """How many zones' edges cross the ground box ``box``: ``edges`` (n, 3) holds
    their points (x, y, m) and each one's zone (its index)."""
    x, y = edges[:, 0], edges[:, 1]
    inside = (x > box[0]) & (x < box[2]) & (y > box[1]) & (y < box[3])
    return int(np.unique(edges[inside, 2]).size)


def _near(points: np.ndarray, home: np.ndarray, reach: float) -> np.ndarray:
    """``points`` (n, 2) within ``reach`` (m, per axis) of ``home``."""
    return points[np.all(np.abs(points - home) <= reach, axis=1)]


def _exact_if_off(pr, i: int) -> tuple[float, np.ndarray | None] | None:
    """The exact Int of pair ``pr`` at its step ``i`` and its gap segment (2, 2)
    (m; None where the exact zones overlap) when the method's value there is off
    by more than ``DISAGREE_RATIO`` or in sign; None when they agree (always
    with the exact method)."""
    if pr.interaction.method == "exact":
        return None
    p, e = float(pr.int[i]), float(pr.exact.value[i])
    agree = (p > 0) == (e > 0) and max(abs(p), abs(e)) <= DISAGREE_RATIO * min(abs(p), abs(e))
    if agree or not np.isfinite(e):
        return None
    seg = np.stack((pr.exact.n_v[i], pr.exact.n_o[i]))
    return e, (seg if e <= 0 and np.isfinite(seg).all() else None)


def track_color(shown: str) -> RGB:
    """The colour of an ego track: original and closed loops blue (the ego drives
    them), optimized purple, a candidate grey."""
    if is_closed_loop(shown):
        return EGO
    return {ORIGINAL: EGO, SHOWN_OPTIMIZED: OPTIMIZED}.get(shown, CANDIDATE)


def label_anchor(direction: np.ndarray) -> str:
    """The label anchor that puts text on the side ``direction`` points to, so a
    label placed there never covers what lies the other way."""
    dx, dy = float(direction[0]), float(direction[1])
    if abs(dx) >= abs(dy):
        return "center-left" if dx >= 0 else "center-right"
    return "bottom-center" if dy >= 0 else "top-center"


class SceneView:
    """Draws a :class:`Session` into a viser scene."""

    def __init__(self, server: viser.ViserServer):
        self.server = server
        self.scene = server.scene
        self.handles: dict[str, object] = {}
        self.agent_ids: list[str] = []
        self.visible = dict.fromkeys(LAYERS, True)
        self.visible["ghosts"] = False
        self.selected: str | None = None
        self.positions: dict[str, tuple[float, float, float]] = {}
        self._pose_key: object = None
        self._ego_color: RGB | None = None
        self._pose_cache: dict[str, np.ndarray] = {}
        self._tick_key: object = None  # the closed-loop tick drawn
        self._tick_strips: dict[int, tuple] = {}  # id(tick): (tick, its tick_strips)
        # per label: where it belongs and the side it prefers; ground boxes no label covers
        self._homes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._protected: list[tuple[float, float, float, float]] = []
        self._named: dict[str, list] = {}  # a label's protected boxes: what it names
        self._agent_of: dict[str, str] = {}  # an id label's agent: the box it may sit by
        self._last: dict[str, tuple[np.ndarray, float]] = {}  # a label's side and step taken
        self._pieces: list[tuple[float, float, float, float]] = []  # the gap segments'
        self._wanted: list[str] = []  # the labels the last redraw shows
        # the places labels avoid where they can: every box (by agent) and zone edge now
        self._cars: dict[str, np.ndarray] = {}
        self._edges: list[np.ndarray] = []
        self._track: list[np.ndarray] = []  # the shown ego track (labels keep off it too)
        self.on_select: Callable[[str], None] | None = None
        self.scene.configure_fog(0.0, 1e6, enabled=False)
        # no environment map: the client draws the scene faded until one has loaded
        # (seconds on a large scene); the flat colours need none
        self.scene.configure_environment_map(None)

    # --- building ---------------------------------------------------------

    def build(self, s: Session) -> None:
        """(Re)create the handles for the session's scenario."""
        for h in self.handles.values():
            h.remove()
        self.handles.clear()
        self.selected, self._pose_key, self._ego_color, self._tick_key = None, None, EGO, None
        self._last = {}
        self._tick_strips = {}
        self._build_ground(s.scenario)
        self._build_agents(s)
        self._build_layers()
        self.update(s)

    def _build_ground(self, sc: Scenario) -> None:
        """The ground grid around every agent's track and the map, GROUND_MARGIN
        beyond (a close frame of a long straight road showed the grid's edge across
        the canvas), and the map's lanes and areas."""
        xy = [np.stack((a.x, a.y), -1) for a in sc.agents]
        xy += [line for line, _ in map_strokes(sc.map)]
        xy = np.concatenate(xy)
        lo, hi = xy.min(axis=0) - GROUND_MARGIN, xy.max(axis=0) + GROUND_MARGIN
        centre = (lo + hi) / 2
        self.handles["grid"] = self.scene.add_grid(
            "/ground",
            width=float(hi[0] - lo[0]),
            height=float(hi[1] - lo[1]),
            position=(float(centre[0]), float(centre[1]), -0.01),
            **GROUND_GRID,
        )
        if sc.map is not None:
            lanes, bounds = map_lines(sc.map)
            self._lines("map/lanes", lanes, 0.0, tint(MAP, 0.4), 1.0)
            self._lines("map/bounds", bounds, 0.0, MAP, 1.5)

    def _build_agents(self, s: Session) -> None:
        """The agents' boxes, the ego's ghost box and the other agents' tracks."""
        sc = s.scenario
        # every agent's box in one batched mesh: one message per time step, not one per agent
        self.agent_ids = [a.id for a in sc.agents]
        self.sizes = box_sizes(sc.agents)
        colors = np.array([self.agent_color(s, a) for a in sc.agents])
        self.handles["agents"] = agents = add_agent_boxes(self.scene, "/agents/boxes", colors)
        agents.on_click(lambda e: self._clicked(self.agent_ids[e.instance_index]))
        ego = sc.agent(s.ego)
        self.handles["ghost_ego"] = self.scene.add_box(
            "/agents/__ghost_ego",
            color=EGO,
            dimensions=(ego.length, ego.width, BOX_HEIGHT),
            material="toon3",
            opacity=0.3,
            visible=False,
        )
        groups: dict[RGB, list[np.ndarray]] = {}
        for a in sc.agents:
            if a.id != s.ego:
                groups.setdefault(self.agent_color(s, a), []).append(np.stack((a.x, a.y), -1))
        for k, (color, strips) in enumerate(groups.items()):
            self._lines(f"trajectories/others/{k}", strips, 0.02, tint(color, 0.35), 1.5)

    def _build_layers(self) -> None:
        """The layers each redraw fills: tracks, closed-loop ticks, zones, gaps,
        marks, the overlap polygons and the labels."""
        for name in ("shown", "other"):
            self._lines(f"trajectories/{name}", [], 0.03, EGO, 3.0)
        self._lines("trajectories/swarm", [], 0.05, OPTIMIZED, 2.0)
        self._lines("closed_loop/plan", [], Z_PLAN, EGO, 3.5)
        for k, color in enumerate(OPPONENTS):
            self._lines(f"closed_loop/prediction/{k}", [], Z_PLAN, color, 2.0)
            self._lines(f"closed_loop/real/{k}", [], Z_PLAN / 2, tint(color, GHOST_TINT), 1.5)
        self._lines("closed_loop/error", [], Z_PLAN, PREDICTION_ERROR, 1.5)
        self._lines("zones/ego", [], Z_ZONE, EGO, 2.5)
        for k, color in enumerate(OPPONENTS):
            self._lines(f"zones/others/{k}", [], Z_ZONE, color, 2.0)
        self._lines("zones/others/overlap", [], Z_ZONE, OVERLAP, 3.0)
        self._lines("ghosts", [], Z_ZONE / 2, tint(EGO, GHOST_TINT), 1.5)
        self._lines("gaps/paper", [], Z_GAP, GAP, 2.0)  # beside gaps/exact, not its parent
        self._lines("gaps/exact", [], Z_GAP, EXACT_GAP, 2.5)
        self._lines("labels/headings", [], Z_MARK, GAP, 2.0)
        self._lines("labels/worst_ring", [], Z_MARK, WORST_RING, 3.5)
        self._lines("labels/first_overlap", [], Z_MARK, FIRST_OVERLAP, 3.5)
        self._lines("labels/contact", [], Z_MARK, FIRST_OVERLAP, 2.0)
        self._lines("labels/leaders", [], Z_MARK, LEADER, 1.5)
        self.handles["polygons"] = add_polygons(
            self.scene, "/polygons", material="toon3", cast_shadow=False, receive_shadow=False
        )
        for name in ("gap_label", "exact_gap_label"):
            self.handles[name] = self.scene.add_label(f"/{name}", "", font_screen_scale=1.1)
        for name in ("ego", "worst", "selected", "first_overlap", "contact_at"):
            self.handles[f"labels/{name}"] = self.scene.add_label(
                f"/labels/{name}", "", font_screen_scale=1.0, anchor="bottom-center"
            )

    @staticmethod
    def agent_color(s: Session, agent) -> RGB:
        """The colour of ``agent`` (an Agent) in the session's scene."""
        return agent_color(agent, s.ego, s.colors)

    def _lines(self, name: str, strips, z: float, color: RGB, width: float) -> None:
        self.handles[name] = add_lines(self.scene, name, strips, z, color, width)

    def _clicked(self, agent: str) -> None:
        self.selected = None if self.selected == agent else agent
        if self.on_select is not None:
            self.on_select(agent)

    def set_layer(self, layer: str, on: bool) -> None:
        """Show or hide a layer; the drawn-once parts (map, others' tracks) at once, the
        rest at the next :meth:`update`."""
        self.visible[layer] = on
        for name, h in self.handles.items():
            if name.startswith(("map/", "trajectories/others/")) and name.split("/")[0] == layer:
                h.visible = on

    # --- per time step ----------------------------------------------------

    def _poses(self, s: Session) -> dict[str, np.ndarray]:
        """Every agent's (x, y, heading) on the evaluation's time steps, (T, 3), NaN
        where absent; computed once per shown track, so a time move only indexes."""
        ev = s.evaluation
        key = (
            s.shown,
            id(s.scenario),
            id(s.optimization),
            id(s.replays.get(s.shown)),
            ev.t.tobytes(),
        )
        if self._pose_key != key:
            self._pose_key, self._pose_cache = key, {}
            for a in s.shown_scenario().agents:
                steps, x, y, h, _ = align(a, ev.t)
                pose = np.full((ev.t.size, 3), np.nan)
                pose[steps] = np.stack((x, y, h), -1)
                self._pose_cache[a.id] = pose
        return self._pose_cache

    def update(self, s: Session) -> None:
        """Move everything to the session's current time."""
        ev, k, t = s.evaluation, s.time_index, s.time
        poses = self._poses(s)
        now = np.array([poses[a][k] if a in poses else (np.nan,) * 3 for a in self.agent_ids])
        agents = self.handles["agents"]
        present = move_boxes(agents, now, self.sizes)  # an absent agent: no size
        ego_color = track_color(s.shown)
        if ego_color != self._ego_color:  # the ego's box in the shown track's colour
            self._ego_color = ego_color
            colors = np.array([self.agent_color(s, a) for a in s.scenario.agents])
            colors[self.agent_ids.index(s.ego)] = ego_color
            agents.batched_colors = linear_rgb(colors)
        positions = {
            a: (float(x), float(y), float(h))
            for a, (x, y, h), here in zip(self.agent_ids, now, present, strict=True)
            if here
        }
        self.positions = positions
        ids = list(positions)
        if ids:
            sc = s.shown_scenario()
            size = np.array([(sc.agent(a).length, sc.agent(a).width) for a in ids])
            grid = car_points(np.array([positions[a] for a in ids]), size)
            self._cars = dict(zip(ids, grid, strict=True))
        else:
            self._cars = {}
        self._edges = []  # filled by _zones
        self._homes, self._protected = {}, []  # filled by the layers, used by place_labels
        self._named, self._pieces = {}, []  # what each label names; the gap segments'
        self._agent_of = {}
        self._zones(s, k)
        self._tracks(s, t)
        self._closed_loop(s, t)
        self._marks(s, positions)
        ghosts = []
        if self.visible["ghosts"]:
            ahead = np.arange(k, min(k + 40, ev.t.size), 5)
            ghosts += list(outlines(ev.ego_zone[ahead]))
            worst = ev.worst
            if worst is not None:
                sel = np.flatnonzero((worst.steps >= k) & (worst.steps < k + 40))[::5]
                ghosts += list(outlines(worst.other_zone[sel])) if sel.size else []
        self._set("ghosts", ghosts, Z_ZONE / 2)
        self._wanted = [n for n in LABEL_PRIORITY if self.handles[n].visible]
        self.place_labels()

    def place_labels(self) -> None:
        """Put each label, most important first, at the nearest place beside its
        home where its text covers neither what the labels explain (the gap
        segment, the overlap areas, the ego's and the worst opponent's boxes) nor
        a label already placed, within the canvas (between the docked panels);
        among those, one clear of the other boxes and of the zones' edges, with a
        leader clear of boxes and labels, unless it is much further away
        (:meth:`_place`); hidden where no place is free or what it names is off
        the canvas. As seen from the first
        client's camera (labels are shared)."""
        clients = list(self.server.get_clients().values())
        if not clients:
            return
        cam = clients[0].camera
        height_px = float(cam.image_height or 0)
        if height_px <= 0:
            return
        mpp = 2 * abs(float(cam.position[2])) * np.tan(float(cam.fov) / 2) / height_px  # m/px
        pad = LABEL_CLEARANCE_PX * mpp
        homes, protected = self._homes, list(self._protected)
        kept = [(b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad) for b in protected]
        lo, hi = visible_box(cam, Z_LABEL)  # (labels float above the ground: seen further out)
        view = (lo[0] + pad, lo[1] + pad, hi[0] - pad, hi[1] - pad)
        step = LINE_PX * mpp / 4
        edges = [edge_points([o], step) for o in self._edges]  # one zone's, tagged with it
        tags = np.concatenate([np.full(len(e), k) for k, e in enumerate(edges)] or [[]])
        edges = np.column_stack((np.concatenate(edges or [np.zeros((0, 2))]), tags))
        track = edge_points(self._track, step)
        leaders = []  # from what a label names to the label, where it had to move away
        placed = []  # the labels' boxes placed so far (leaders may fan out from one spot)
        for name in self._wanted:  # the labels the last redraw shows, most important first
            if name not in homes:  # (being redrawn meanwhile: that redraw places it)
                continue
            label = self.handles[name]
            home, prefer = homes[name]
            named = self._named.get(name, ())
            pieces = [b for b in self._pieces if b not in named]  # other gaps' segments
            solid = [b for b in protected if b not in named and b not in self._pieces]
            mine = self._agent_of.get(name)
            cars = [p for a, p in self._cars.items() if a != mine]
            around = Around(mpp, kept, view, solid, placed, pieces, cars, edges, track)
            found = self._place(label, home, prefer, around, self._last.get(name))
            box = found[0] if found is not None else None
            if found is not None:
                self._last[name] = found[1]
            if label.visible != (box is not None):
                label.visible = box is not None
            if box is not None:
                kept.append(box)
                placed.append(box)
                end = _nearest_on(box, home)
                if np.hypot(*(end - home)) > LEADER_PX * mpp:
                    leaders.append(np.stack((home, end)))
                    kept += _segment_boxes(home, end, SEGMENT_PIECES // 2)  # kept clear
        self._set("labels/leaders", leaders, Z_MARK)

    @staticmethod
    def _place(label, home: np.ndarray, prefer: np.ndarray, at: Around, last=None):
        """Move ``label`` to the best free place around ``home`` (m; ``prefer``: the
        side tried first) and return the ground box its text covers there and the
        (side, px) taken (None: none is free; the label is left where it was).
        Free: within ``at.view``,
        clear of ``at.taken``, its leader (if it needs one) clear of the other
        gaps' ``at.pieces``. Best: the nearest (px), plus COVER_BOX_PX if the text
        covers a car's box (``at.cars``, but the one it names), COVER_EDGE_PX if it
        covers a zone's edge (``at.edges``; as many times as it covers edges of
        different zones), COVER_TRACK_PX if it covers the shown ego track
        (``at.track``), LEADER_SOLID_PX if its leader crosses
        a ``solid`` box (agents' boxes, overlap areas; but what it names),
        LEADER_LABEL_PX a placed label (``thin``), LEADER_CAR_PX another car; beyond
        FAR_PX, a px counts double: a label rather 60 px further out than on a
        zone's edge, rather on it than 110 px away; the ``last`` (side, px) taken
        STAY_PX less, so that a label keeps its place while it plays. None either
        when ``home`` is off the canvas. Only the place taken is sent."""
        sides = [prefer] + [np.array([np.cos(a), np.sin(a)]) for a in np.arange(16) * np.pi / 8]
        if last is not None:  # where it was: tried too, STAY_PX cheaper (no flicker in play)
            sides.append(last[0])
        mpp, pad = at.mpp, LABEL_CLEARANCE_PX * at.mpp / 2
        reach = (LABEL_STEPS_PX[-1] + LINE_PX) * mpp + len(label.text) * 1.1 * CHAR_PX * mpp
        near = [c for c in (_near(c, home, reach) for c in at.cars) if len(c)]
        car_pts = np.concatenate(near) if near else np.zeros((0, 2))
        car_boxes = [(*c.min(axis=0), *c.max(axis=0)) for c in near]
        edges = at.edges[np.all(np.abs(at.edges[:, :2] - home) <= reach, axis=1)]
        track = _near(at.track, home, reach)
        pieces, solid, texts = (_padded(b, pad) for b in (at.pieces, at.solid, at.thin))
        cars, taken = _padded(car_boxes, pad), _padded(at.taken, 0.0)
        best, best_cost = None, np.inf
        if not (at.view[0] <= home[0] <= at.view[2] and at.view[1] <= home[1] <= at.view[3]):
            return None  # what it names is off the canvas
        for px in LABEL_STEPS_PX:
            if px + max(0.0, px - FAR_PX) - (STAY_PX if last else 0.0) >= best_cost:
                break  # no place further out can do better
            for j, side in enumerate(sides):
                cost = px + max(0.0, px - FAR_PX) + (OFF_SIDE_PX if j else 0.0)
                if last is not None and j == len(sides) - 1:
                    cost -= STAY_PX if px == last[1] else 0.0
                if cost >= best_cost:
                    continue
                where, anchor = home + side * px * mpp, label_anchor(side)
                box = _text_box(label, mpp, where, anchor)
                inside = at.view[0] <= box[0] and box[2] <= at.view[2]
                if not (inside and at.view[1] <= box[1] and box[3] <= at.view[3]):
                    continue
                if _hits(box, taken):
                    continue
                cost += COVER_BOX_PX * _covers(box, car_pts) + COVER_EDGE_PX * _crossed(box, edges)
                cost += COVER_TRACK_PX * _covers(box, track)
                if cost < best_cost and px > LEADER_PX:
                    line = _leader_points(home, _nearest_on(box, home), pad)
                    if _crosses(line, pieces):
                        continue  # a leader never crosses another gap's segment
                    cost += LEADER_SOLID_PX * _crosses(line, solid)
                    cost += LEADER_LABEL_PX * _crosses(line, texts)
                    cost += LEADER_CAR_PX * _crosses(line, cars)
                if cost < best_cost:
                    best, best_cost, chosen = (where, anchor, box), cost, (side, px)
        if best is None:
            return None
        return SceneView._move(label, *best), chosen

    @staticmethod
    def _move(label, at: np.ndarray, anchor: str, box: tuple) -> tuple:
        """Put ``label`` at ``at`` with ``anchor`` (sent only if it moved); its box."""
        where = (float(at[0]), float(at[1]), float(label.position[2]))
        if tuple(label.position) != where or label.anchor != anchor:
            label.position, label.anchor = where, anchor
        return box

    def _zones(self, s: Session, k: int) -> None:
        ev = s.evaluation
        zones = step_zones(ev.pairs, k, s.colors)
        for key in ZONE_GROUPS:
            self._set(f"zones/others/{key}", zones.outlines.get(key, []), Z_ZONE)
        ego = self.handles["zones/ego"]
        ego.colors = np.array(OVERLAP if zones.overlapping else EGO, np.uint8)
        ego_outline = list(outlines(ev.ego_zone[k : k + 1]))
        self._set("zones/ego", ego_outline, Z_ZONE)
        if self.visible["zones"]:
            self._edges = ego_outline + [o for group in zones.outlines.values() for o in group]
        drawn = zones.gaps[:NEAREST_GAPS]
        self._set("gaps/paper", [g.segment for g in drawn], Z_GAP)
        # where the method's value and the exact one disagree at this step, the exact
        # gap beside it (the nearest drawn pair's first: the labelled one)
        exact = [  # (pair, exact Int, its gap segment or None, the method's or None, its Int)
            (pr, *x, gap, float(pr.int[i]))
            for gap, pr, i in [(g.segment, g.pair, g.index) for g in drawn]
            + [(None, pr, i) for pr, i in zones.overlapping]
            if (x := _exact_if_off(pr, i)) is not None and (x[1] is not None or gap is not None)
        ]  # (an exact gap without its closest points, beside an overlap: nothing to draw)
        self._set("gaps/exact", [x[2] for x in exact if x[2] is not None], Z_GAP)
        label, exact_label = self.handles["gap_label"], self.handles["exact_gap_label"]
        first = drawn[0] if drawn else None
        off = next((x for x in exact if first is not None and x[0] is first[2]), None)
        off = off or (exact[0] if exact else None)
        if first is not None:
            distance, gap, pr, _ = first
            paper = off is not None and off[0] is pr
            name = f"{pr.interaction.method} D" if paper else "D"
            self._gap_label("gap_label", gap_text(distance, pr.other, name), gap)
        if off is not None:
            pr, value, seg, gap, sampled = off
            who = short_id(pr.other)
            if first is None or pr is not first[2]:  # the method's value is labelled nowhere
                method = pr.interaction.method
                who += f"; {method} D {-sampled:.2f} m" if sampled <= 0 else f"; {method} overlap"
            text = (
                f"exact: overlap {interaction(value)} ({who})"
                if value > 0
                else f"exact gap {-value:.2f} m ({who})"
            )
            self._gap_label("exact_gap_label", text, seg if seg is not None else gap)
            if first is not None and pr is first[2]:  # one pair's two gaps, side by side:
                both = self._named["gap_label"] + self._named["exact_gap_label"]
                self._named["gap_label"] = self._named["exact_gap_label"] = (
                    both  # a leader may leave either
                )
        label.visible = first is not None and self.visible["gaps"]
        exact_label.visible = off is not None and self.visible["gaps"]
        set_polygons(self.handles["polygons"], zones.polygons, Z_POLY, self.visible["polygons"])
        if self.visible["polygons"]:  # the overlap area is what the labels explain too
            self._protected += [(*p.min(axis=0), *p.max(axis=0)) for p in zones.polygons]

    def _gap_label(self, name: str, text: str, gap: np.ndarray) -> None:
        """Put label ``name`` beside the segment ``gap`` (2, 2) (m) and keep the
        segment free of labels."""
        label = self.handles[name]
        mid, along = gap.mean(axis=0), gap[1] - gap[0]
        side = np.array([-along[1], along[0]])
        side = side / np.hypot(*side) if np.hypot(*side) > 0 else np.array([0.0, 1.0])
        at = mid + 0.3 * side  # beside the segment (moved clear of it by place_labels)
        label.position, label.anchor = (float(at[0]), float(at[1]), 0.5), label_anchor(side)
        label.text = text
        self._homes[name] = (mid, side)
        pieces = _segment_boxes(gap[0], gap[1], SEGMENT_PIECES)
        self._protected += pieces
        self._named[name] = pieces
        self._pieces += pieces

    def _tracks(self, s: Session, t: float) -> None:
        """The shown ego track in its colour; the other one (original or optimized) as
        a ghost line with a ghost box where it would be now."""
        shown = s.shown_scenario().agent(s.ego)
        self.handles["trajectories/shown"].colors = np.array(track_color(s.shown), np.uint8)
        self._set("trajectories/shown", [np.stack((shown.x, shown.y), -1)], 0.03)
        self._track = [np.stack((shown.x, shown.y), -1)] if self.visible["trajectories"] else []
        other_name = None
        if s.optimization is not None or s.shown in s.replays:  # a closed loop: vs the log
            other_name = ORIGINAL if s.shown != ORIGINAL else SHOWN_OPTIMIZED
        ghost = self.handles["ghost_ego"]
        line = self.handles["trajectories/other"]
        if other_name is None:
            self._set("trajectories/other", [], 0.025)
            ghost.visible = False
            return
        sc = s.scenario if other_name == ORIGINAL else s.optimization.scenario
        other = sc.agent(s.ego)
        color = tint(track_color(other_name), GHOST_TINT)
        line.colors = np.array(color, np.uint8)
        self._set("trajectories/other", [np.stack((other.x, other.y), -1)], 0.025)
        steps, x, y, h, _ = align(other, np.array([t]))
        ghost.color = track_color(other_name)
        ghost.visible = bool(steps.size) and self.visible["trajectories"]
        if steps.size:
            ghost.position = (float(x[0]), float(y[0]), BOX_HEIGHT / 2)
            ghost.wxyz = heading_wxyz(float(h[0]))

    def _closed_loop(self, s: Session, t: float) -> None:
        """The closed loop's tick in force at ``t`` when one is shown: its plan
        dashed in the ego's colour, each opponent's prediction dashed in its
        colour and its real future faint, both with footprints every second, and
        the prediction error between them (see ``replays.tick_strips``)."""
        replay = s.replays.get(s.shown) if self.visible["closed_loop"] else None
        tick = tick_at(replay, t) if replay is not None else None
        key = (id(replay), tick.index if tick else None, id(s.colors))
        if key == self._tick_key:
            return
        self._tick_key = key
        plan, others, errors = self.tick_drawing(s, tick) if tick else ([], {}, [])
        drawn: dict[str, list] = {}
        for other, (predicted, real) in others.items():
            k = OPPONENTS.index(s.colors.get(other, OPPONENTS[0]))
            drawn.setdefault(f"prediction/{k}", []).extend(predicted)
            drawn.setdefault(f"real/{k}", []).extend(real)
        self._set("closed_loop/plan", plan, Z_PLAN)
        for k in range(len(OPPONENTS)):
            self._set(f"closed_loop/prediction/{k}", drawn.get(f"prediction/{k}", []), Z_PLAN)
            self._set(f"closed_loop/real/{k}", drawn.get(f"real/{k}", []), Z_PLAN / 2)
        self._set("closed_loop/error", errors, Z_PLAN)

    def tick_drawing(self, s: Session, tick) -> tuple:
        """``replays.tick_strips`` of ``tick`` against the session's logged
        tracks, computed once per tick (the Closed loop tab fills this after a
        replay, so that moving the time only draws)."""
        hit = self._tick_strips.get(id(tick))
        if hit is None or hit[0] is not tick:
            hit = self._tick_strips[id(tick)] = (tick, tick_strips(s.scenario, tick))
        return hit[1]

    def _marks(self, s: Session, positions: dict[str, tuple[float, float, float]]) -> None:
        """Heading chevrons, id labels (ego, worst opponent, selected agent), the ring
        around the worst opponent and the ego's footprint at its first overlap."""
        sc, ev = s.shown_scenario(), s.evaluation
        marks = []
        if positions:
            pose = np.array(list(positions.values()))
            size = np.array([(sc.agent(a).length, sc.agent(a).width) for a in positions])
            marks = list(chevrons(pose[:, 0], pose[:, 1], pose[:, 2], size[:, 0], size[:, 1]))
        self._set("labels/headings", marks, Z_MARK)
        worst = ev.worst.other if ev.worst is not None else None
        for name, agent in (("ego", s.ego), ("worst", worst), ("selected", self.selected)):
            label = self.handles[f"labels/{name}"]
            shown = agent in positions and (name != "selected" or agent not in (s.ego, worst))
            label.visible = shown and self.visible["labels"]
            if shown:  # behind the box's rear: gap labels sit beside zones, ahead
                x, y, h = positions[agent]
                back = sc.agent(agent).length / 2
                rear, behind = (
                    np.array([x, y]) - back * np.array([np.cos(h), np.sin(h)]),
                    -np.array([np.cos(h), np.sin(h)]),
                )
                label.position, label.anchor = (*map(float, rear), Z_LABEL), label_anchor(behind)
                label.text = agent_text(agent, s.ego, worst)
                self._homes[f"labels/{name}"] = (rear, behind)
                self._agent_of[f"labels/{name}"] = agent
        for agent, ring in ((s.ego, 0.0), (worst, RING_MARGIN)):  # the worst with its ring
            if agent in positions:
                x, y, h = positions[agent]
                a = sc.agent(agent)
                corners = boxes(
                    np.array([x]), np.array([y]), np.array([h]), a.length + ring, a.width + ring
                )[0]
                self._protected.append((*corners.min(axis=0), *corners.max(axis=0)))
                self._named["labels/ego" if agent == s.ego else "labels/worst"] = [
                    self._protected[-1]
                ]
        ring = []
        if worst in positions:
            x, y, h = positions[worst]
            a = sc.agent(worst)
            ring = [worst_ring(x, y, h, a.length, a.width)]
        self._set("labels/worst_ring", ring, Z_MARK)
        first = next((m for m in s.moments if m.key == "first_overlap"), None)
        footprint, label = [], self.handles["labels/first_overlap"]
        if first is not None:
            ego = sc.agent(s.ego)
            steps, x, y, h, _ = align(ego, np.array([first.t]))
            if steps.size:
                footprint = list(boxes(x, y, h, ego.length, ego.width))
                ahead = np.array([np.cos(h[0]), np.sin(h[0])])  # ahead of that footprint
                front = np.array([x[0], y[0]]) + ego.length / 2 * ahead
                label.position = (float(front[0]), float(front[1]), Z_LABEL)
                label.anchor = label_anchor(ahead)
                label.text = f"first overlap {first.t:.2f} s"
                self._homes["labels/first_overlap"] = (front, ahead)
        self._set("labels/first_overlap", footprint, Z_MARK)
        label.visible = bool(footprint) and self.visible["labels"]
        self._contact(s)

    def _contact(self, s: Session) -> None:
        """Both zones at the first contact the samples missed (continuous=True), as
        the model between samples has them (docs/metrics.md)."""
        ev, sc = s.evaluation, s.shown_scenario()
        missed = [p for p in ev.pairs if p.missed_contact]
        label, strips = self.handles["labels/contact_at"], []
        if missed:
            pair = min(missed, key=lambda p: p.first_contact_t)
            t = float(pair.first_contact_t)
            strips = [
                outline
                for agent in (sc.agent(s.ego), sc.agent(pair.other))
                for outline in outlines(zones_at(agent, [t], ev.params))
            ]
            if strips:
                c = strips[0].mean(axis=0)
                label.position, label.anchor = (float(c[0]), float(c[1]), Z_LABEL), "bottom-center"
                label.text = f"missed contact {t:.3f} s ({short_id(pair.other)})"
                self._homes["labels/contact_at"] = (c, np.array([0.0, 1.0]))
        self._set("labels/contact", strips, Z_MARK)
        label.visible = bool(strips) and self.visible["labels"]

    def show_track(self, xy: np.ndarray, zones_xy: list[np.ndarray]) -> None:
        """Draw a track being scrubbed (e.g. the swarm's best at an iteration)."""
        self._set("trajectories/swarm", [xy] + zones_xy, 0.05)

    def hide_track(self) -> None:
        self._set("trajectories/swarm", [], 0.05)

    def _set(self, name: str, strips, z: float) -> None:
        """Draw ``strips`` with a line handle (hidden when empty or its layer is off);
        an empty handle already hidden is left alone (each change is a message)."""
        shown = self.visible.get(name.split("/")[0], True) or name.endswith("swarm")
        set_lines(self.handles[name], strips, z, shown)


def zone_outlines_of(track, params, every: int = 10) -> list[np.ndarray]:
    """Safety-zone outlines along a track, every ``every`` steps (for scrubbing)."""
    return list(outlines(zones_at(track, track.t[::every], params), 32))

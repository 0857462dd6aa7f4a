"""The HTML replay: one self-contained file that replays a clip in any browser, with
no server and nothing to install.

It is viser's own web client (bundled in viser's wheel, ~0.8 MB of HTML and
JavaScript) with the scene recorded in it by viser's scene serializer
(``ViserServer.get_scene_serializer``, zstd-compressed, base64): the static
scene once (map, tracks, the Int(t) strip's curves), then for every frame of
the clip, 1/fps s apart, what moves (boxes, zones red while overlapping, the
intersection polygons, the gap segments, the labels, the strip's cursor).
viser's player gives the time control: play and pause, a scrubber, the
speed. The scene is drawn in the ground plane and seen from above; the strip
and the title lie in that plane too, under and over the scene, so the one
camera frames all three (pan and zoom with the mouse).

A private viser server on a free loopback port is started to record the
scene, and stopped before the file is written; no browser connects to it.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import viser_scene as vs
from ..drawing import (
    ASINH,
    GROUND_GRID,
    NEAREST_GAPS,
    ZONE_GROUPS,
    agent_text,
    chevrons,
    gap_text,
    heading_wxyz,
    int_text,
    int_ticks,
    map_lines,
    outlines,
    step_zones,
    worst_ring,
)
from ..evaluation import align
from ..ids import short_id
from ..palette import GAP, MAP, OPPONENTS, OVERLAP, RGB, tint
from . import Clip
from .frames import GHOST_TINT, INK, MIN_EXTENT, ClipData, action_box

Z_TRACK, Z_ZONE, Z_POLY, Z_GAP, Z_MARK = 0.02, 0.06, 0.1, 0.14, 1.5
Z_PANEL = 2.0  # m: the strip and the title, over a white sheet above the boxes
ASPECT = 1.6  # the framed region's width to height
FOV = 75.0  # degrees: viser's default vertical field of view
STRIP = 0.3  # the strip's height, as a share of the scene's


def write_html(clip: Clip, times: np.ndarray, path: Path, tick: Callable[[int], None]) -> None:
    """Record ``clip`` at ``times`` (s) into a standalone HTML file at ``path``;
    ``tick(i)`` before frame i (it raises to cancel)."""
    import viser

    with contextlib.redirect_stdout(io.StringIO()):  # viser prints its address, always
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        serializer = server.get_scene_serializer()
        scene = _ReplayScene(server, clip, times)
        for i in range(len(times)):
            tick(i)
            scene.show(i)
            serializer.insert_sleep(float(times[1] - times[0]) if len(times) > 1 else 0.1)
        tick(len(times))
        html = serializer.as_html()
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
    path.write_text(html, encoding="utf-8")


class _ReplayScene:
    """The viser handles of a replay: created once, moved frame after frame. Each
    line handle keeps one colour (viser washes out colours changed later), so
    lines are grouped by colour."""

    def __init__(self, server, clip: Clip, times: np.ndarray):
        self.r = r = ClipData(
            clip.evaluation,
            times,
            ghost=clip.ghost,
            ghost_color=clip.ghost_color,
            ego_color=clip.ego_color,
        )
        self.clip, self.scene, self.server = clip, server.scene, server
        ev = clip.evaluation
        lo, hi = clip.box if clip.box is not None else action_box(ev, r.times, r.others)
        centre = (np.asarray(lo) + np.asarray(hi)) / 2
        half = np.maximum((np.asarray(hi) - np.asarray(lo)) / 2, MIN_EXTENT / 2)
        half = np.maximum(half, half[::-1] * (ASPECT, 1 / ASPECT))  # a 16:10 region
        self.lo, self.hi = centre - half, centre + half
        self.unit = float(2 * half[1])  # m: the scene's height sets every size below
        self.handles: dict[str, object] = {}
        self.scene.configure_fog(0.0, 1e6, enabled=False)
        self._static()
        self._strip()
        self._movers()
        self._camera()

    # --- drawn once -------------------------------------------------------

    def _lines(self, name: str, strips, z: float, color: RGB, width: float, visible=True):
        self.handles[name] = vs.add_lines(self.scene, name, strips, z, color, width, visible)

    def _text(self, name: str, text: str, xy, height: float, anchor: str = "top-left"):
        """A label lying on a panel, ``height`` m high (it scales with the zoom)."""
        self.handles[name] = self.scene.add_label(
            f"/{name}",
            text,
            position=(float(xy[0]), float(xy[1]), Z_PANEL + 0.05),
            font_size_mode="scene",
            font_scene_height=height,
            anchor=anchor,
        )

    def _static(self) -> None:
        ev, r = self.clip.evaluation, self.r
        sc = ev.scenario
        lo, hi = self.lo, self.hi
        self.scene.add_grid(
            "/ground",
            width=float(hi[0] - lo[0]) * 1.6,
            height=float(hi[1] - lo[1]) * 1.2,
            position=(float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2), -0.01),
            **GROUND_GRID,
        )
        if sc.map is not None:
            lanes, bounds = map_lines(sc.map)
            self._lines("map/lanes", lanes, 0.0, tint(MAP, 0.4), 1.0)
            self._lines("map/bounds", bounds, 0.0, MAP, 1.5)
        groups: dict[RGB, list[np.ndarray]] = {}
        for a, color in zip(r.agents, r.agent_colors, strict=True):
            if a.id != ev.ego and a.t.size > 1:
                groups.setdefault(tint(color, 0.35), []).append(np.stack((a.x, a.y), -1))
        for k, (color, strips) in enumerate(groups.items()):
            self._lines(f"tracks/others/{k}", strips, Z_TRACK, color, 1.5)
        if r.ghost is not None:
            g = [np.stack((r.ghost.x, r.ghost.y), -1)]
            self._lines("tracks/ghost", g, Z_TRACK, tint(r.ghost_color, GHOST_TINT), 2.5)
        ego = sc.agent(ev.ego)
        self._lines("tracks/ego", [np.stack((ego.x, ego.y), -1)], Z_TRACK, r.ego_color, 3.0)
        u = self.unit
        title, *rest = [self.clip.title, *self.clip.subtitle.split("\n")]
        top = hi[1] + 0.2 * u
        self._sheet("title/sheet", (lo[0], hi[1] + 0.03 * u), (hi[0], top + 0.02 * u))
        self._text("title/0", title, (lo[0], top), 0.045 * u)
        for n, line in enumerate(rest[:2]):
            self._text(f"title/{n + 1}", line, (lo[0], top - (0.065 + 0.045 * n) * u), 0.032 * u)

    def _strip(self) -> None:
        """Int(t) of the most critical opponents in the plane under the scene."""
        r, u = self.r, self.unit
        x0, x1 = float(self.lo[0]), float(self.hi[0])
        y1 = float(self.lo[1]) - 0.08 * u
        y0 = y1 - STRIP * u
        self.plot = (x0, y0, x1, y1)
        t0, t1 = float(r.times[0]) - 1e-9, float(r.times[-1]) + 1e-9
        lo, hi = r.int_range()
        self.y_range = (float(np.arcsinh(lo / ASINH)), float(np.arcsinh(hi / ASINH)))
        ticks, names = int_ticks(lo, hi, count=5)
        frame = [np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])]
        self._sheet("strip/sheet", (x0 - 0.1 * u, y0 - 0.06 * u), (x1 + 0.02 * u, y1 + 0.07 * u))
        self._lines("strip/frame", frame, Z_PANEL, MAP, 1.0)
        grid = [np.array([[x0, self._y(v)], [x1, self._y(v)]]) for v in ticks]
        self._lines("strip/grid", grid, Z_PANEL, tint(MAP, 0.5), 1.0)
        h = 0.025 * u
        for n, (v, name) in enumerate(zip(ticks, names, strict=True)):
            self._text(f"strip/tick/{n}", name, (x0 - 0.01 * u, self._y(v)), h, "center-right")
        for n, t in enumerate(np.linspace(float(r.times[0]), float(r.times[-1]), 6)):
            self._text(
                f"strip/time/{n}", f"{t:.1f} s", (self._x(t), y0 - 0.01 * u), h, "top-center"
            )
        name = "Int(t): overlap A (m²) up, gap −D (m) down"
        self._text("strip/name", name, (x0, y1 + 0.035 * u), h, "bottom-left")
        for k, (_, color, t, v) in enumerate(r.series):
            keep = (t >= t0) & (t <= t1)
            runs = np.split(np.flatnonzero(keep), np.flatnonzero(np.diff(t[keep]) > 0.5) + 1)
            curves = [np.stack((self._x(t[i]), self._y(v[i])), -1) for i in runs if i.size > 1]
            self._lines(f"strip/series/{k}", curves, Z_PANEL + 0.01, color, 2.0)
        self._lines("strip/cursor", [np.array([[x0, y0], [x0, y1]])], Z_PANEL + 0.02, INK, 1.5)
        self._text("strip/values", "", (x1, y1 + 0.035 * u), h, "bottom-right")

    def _sheet(self, name: str, lo, hi) -> None:
        """A white sheet just under the panels' height: the scene under a panel is
        hidden, not mixed with it."""
        (x0, y0), (x1, y1) = lo, hi
        z = Z_PANEL - 0.05
        corners = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]])
        self.handles[name] = self.scene.add_mesh_simple(
            f"/{name}",
            vertices=corners,
            faces=np.array([[0, 1, 2], [0, 2, 3]]),
            color=(255, 255, 255),
            flat_shading=True,
            side="double",
        )

    def _x(self, t):
        x0, _, x1, _ = self.plot
        t0, t1 = float(self.r.times[0]), float(self.r.times[-1])
        return x0 + (np.asarray(t, float) - t0) / max(t1 - t0, 1e-9) * (x1 - x0)

    def _y(self, v):
        _, y0, _, y1 = self.plot
        lo, hi = self.y_range
        return y0 + (np.arcsinh(np.asarray(v, float) / ASINH) - lo) / (hi - lo) * (y1 - y0)

    def _movers(self) -> None:
        r = self.r
        self.sizes = vs.box_sizes(r.agents)
        self.handles["agents"] = vs.add_agent_boxes(self.scene, "/agents", np.array(r.agent_colors))
        if r.ghost is not None:
            self.handles["ghost"] = self.scene.add_box(
                "/ghost",
                color=tint(r.ghost_color, 0.4),
                dimensions=(r.ghost.length, r.ghost.width, vs.BOX_HEIGHT),
                opacity=0.35,
                visible=False,
            )
        self._lines("zones/ego", [], Z_ZONE, r.ego_color, 2.5, visible=False)
        for k, color in enumerate(OPPONENTS):
            self._lines(f"zones/{k}", [], Z_ZONE, color, 2.0, visible=False)
        self._lines("zones/overlap", [], Z_ZONE, OVERLAP, 3.0, visible=False)
        self._lines("gaps", [], Z_GAP, GAP, 2.0, visible=False)
        self._lines("marks/headings", [], Z_MARK, (255, 255, 255), 2.0, visible=False)
        self._lines("marks/ring", [], Z_MARK, INK, 3.0, visible=False)
        self.handles["polygons"] = vs.add_polygons(self.scene, "/polygons", visible=False)
        for name in ("ego", "worst", "gap"):
            self.handles[f"labels/{name}"] = self.scene.add_label(
                f"/labels/{name}", "", font_screen_scale=1.0, anchor="top-center", visible=False
            )

    def _camera(self) -> None:
        """Straight down at the scene, its strip and its title (in a 3:2 window or wider)."""
        x0, y0, x1, _ = self.plot
        top = float(self.hi[1]) + 0.25 * self.unit
        cx, cy = (x0 + x1) / 2, (y0 - 0.05 * self.unit + top) / 2
        half_h = (top - y0 + 0.05 * self.unit) / 2
        half = max(half_h, (x1 - x0) / 2 / 1.5)  # a window at least 3:2
        height = 1.05 * half / np.tan(np.radians(FOV) / 2)
        cam = self.server.initial_camera
        cam.up = (0.0, 1.0, 0.0)
        cam.position = (cx, cy - 1e-3, float(height))
        cam.look_at = (cx, cy, 0.0)

    # --- per frame ----------------------------------------------------------

    def _set(self, name: str, strips, z: float) -> None:
        vs.set_lines(self.handles[name], strips, z)

    def show(self, i: int) -> None:
        """Move everything to frame ``i``."""
        r, ev = self.r, self.clip.evaluation
        k, t = int(r.steps[i]), float(r.times[i])
        pose = r.pose[:, k]
        here = vs.move_boxes(self.handles["agents"], pose, self.sizes)
        idx = np.flatnonzero(here)
        marks = chevrons(*pose[idx].T, r.size[idx, 0], r.size[idx, 1]) if idx.size else []
        self._set("marks/headings", list(marks), Z_MARK)
        if r.ghost is not None:
            steps, x, y, h, _ = align(r.ghost, np.array([t]))
            ghost = self.handles["ghost"]
            if steps.size:
                ghost.position = (float(x[0]), float(y[0]), vs.BOX_HEIGHT / 2)
                ghost.wxyz = heading_wxyz(h[0])
            ghost.visible = bool(steps.size)
        zones = step_zones(ev.pairs, k, r.colors)
        for key in ZONE_GROUPS:
            self._set(f"zones/{key}", zones.outlines.get(key, []), Z_ZONE)
        ego_zone = list(outlines(ev.ego_zone[k : k + 1]))
        self._set("zones/ego", [] if r.overlap_any[k] else ego_zone, Z_ZONE)
        if r.overlap_any[k]:  # the ego's zone red while it overlaps
            self._set("zones/overlap", zones.outlines.get("overlap", []) + ego_zone, Z_ZONE)
        vs.set_polygons(self.handles["polygons"], zones.polygons, Z_POLY)
        self._set("gaps", [g.segment for g in zones.gaps[:NEAREST_GAPS]], Z_GAP)
        label = self.handles["labels/gap"]
        if zones.gaps:
            nearest = zones.gaps[0]
            mid = nearest.segment.mean(axis=0)
            label.position = (float(mid[0]), float(mid[1]), Z_MARK)
            label.text = gap_text(nearest.distance, nearest.pair.other)
        label.visible = bool(zones.gaps)
        self._labels(pose, here)
        self._cursor(k, t)

    def _labels(self, pose: np.ndarray, here: np.ndarray) -> None:
        r, ev = self.r, self.clip.evaluation
        ids = [a.id for a in r.agents]
        ring = []
        for name, agent in (("ego", ev.ego), ("worst", r.worst)):
            label = self.handles[f"labels/{name}"]
            j = ids.index(agent) if agent in ids else None
            shown = j is not None and bool(here[j])
            label.visible = shown
            if not shown:
                continue
            x, y, h = pose[j]
            a = r.agents[j]
            reach = (abs(np.sin(h)) * a.length + abs(np.cos(h)) * a.width) / 2
            label.position = (float(x), float(y - reach - 0.5), Z_MARK)
            label.text = agent_text(agent, ev.ego, r.worst)
            if name == "worst":
                ring = [worst_ring(x, y, h, a.length, a.width)]
        self._set("marks/ring", ring, Z_MARK)

    def _cursor(self, k: int, t: float) -> None:
        _, y0, _, y1 = self.plot
        x = float(self._x(t))
        self._set("strip/cursor", [np.array([[x, y0], [x, y1]])], Z_PANEL + 0.02)
        parts = []
        for other, _, ts, v in self.r.series[:3]:
            hit = np.flatnonzero(np.abs(ts - self.clip.evaluation.t[k]) < 1e-9)
            if hit.size:
                parts.append(f"{short_id(other)} {int_text(float(v[hit[0]]))}")
        self.handles["strip/values"].text = f"t = {t:.2f} s   " + "   ".join(parts)

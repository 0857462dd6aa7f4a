"""The 3D scene: map, agents, safety zones, overlap polygons and gap segments.

Handles are created once per scenario and then mutated in place on every time
or parameter change.
"""

from __future__ import annotations

import numpy as np
import viser

from trajeval_viz.evaluation import align
from trajeval_viz.recording import CLEAR, EGO, OTHER, OVERLAP, outlines
from trajeval_viz.safety.zone import safety_zone

from .session import Session

CANDIDATE = (160, 160, 160)  # the other colours are the recordings' (trajeval_viz.recording)
GAP = (40, 40, 40)
OPTIMIZED = (155, 89, 182)
GHOST = (120, 150, 200)
Z_ZONE, Z_POLY, Z_GAP = 0.06, 0.1, 0.14
LAYERS = ("map", "trajectories", "zones", "ghosts", "polygons", "gaps", "optimized")
NEAREST_GAPS = 5  # gap segments drawn: to the nearest opponents only (a busy scene has dozens)


def segments(strips: list[np.ndarray], z: float) -> np.ndarray:
    """Polylines (K_i, 2) -> line segments (N, 2, 3) at height z."""
    parts = [np.stack((s[:-1], s[1:]), axis=1) for s in strips if len(s) > 1]
    if not parts:
        return np.zeros((1, 2, 3))
    seg = np.concatenate(parts)
    return np.concatenate((seg, np.full(seg.shape[:2] + (1,), z)), axis=-1)


def _wxyz(heading: float) -> tuple[float, float, float, float]:
    return (float(np.cos(heading / 2)), 0.0, 0.0, float(np.sin(heading / 2)))


class SceneView:
    """Draws a :class:`Session` into a viser scene."""

    def __init__(self, server: viser.ViserServer):
        self.server = server
        self.scene = server.scene
        self.handles: dict[str, object] = {}
        self.boxes: dict[str, object] = {}
        self.visible = dict.fromkeys(LAYERS, True)
        self.visible["ghosts"] = False

    # --- building ---------------------------------------------------------

    def build(self, s: Session) -> None:
        """(Re)create the handles for the session's scenario."""
        for h in list(self.handles.values()) + list(self.boxes.values()):
            h.remove()
        self.handles.clear()
        self.boxes.clear()
        sc = s.scenario
        xy = np.concatenate([np.stack((a.x, a.y), -1) for a in sc.agents])
        lo, hi = xy.min(axis=0) - 15, xy.max(axis=0) + 15
        self.centre, self.extent = (lo + hi) / 2, float(np.max(hi - lo))
        self.handles["grid"] = self.scene.add_grid(
            "/ground",
            width=float(hi[0] - lo[0]),
            height=float(hi[1] - lo[1]),
            position=(float(self.centre[0]), float(self.centre[1]), -0.01),
            cell_size=5.0,
            section_size=25.0,
            plane="xy",
        )
        if sc.map is not None:
            lanes = [lane.centerline for lane in sc.map.lanes]
            bounds = [b for lane in sc.map.lanes for b in (lane.left, lane.right) if b is not None]
            areas = [np.concatenate((a, a[:1])) for a in sc.map.areas]
            self._lines("map/lanes", lanes, 0.0, (150, 150, 150), 1.0)
            self._lines("map/bounds", bounds + areas, 0.0, (90, 90, 90), 1.5)
        for a in sc.agents:
            color = EGO if a.id == s.ego else (CANDIDATE if a.type == "candidate" else OTHER)
            self.boxes[a.id] = self.scene.add_box(
                f"/agents/{a.id}",
                color=color,
                dimensions=(a.length, a.width, 1.4),
                position=(float(a.x[0]), float(a.y[0]), 0.7),
                wxyz=_wxyz(float(a.heading[0])),
                opacity=0.9,
            )
        ego = sc.agent(s.ego)
        self.handles["original_ego"] = self.scene.add_box(
            "/agents/__original_ego",
            color=EGO,
            dimensions=(ego.length, ego.width, 1.4),
            opacity=0.3,
            visible=False,
        )
        others = [np.stack((a.x, a.y), -1) for a in sc.agents if a.id != s.ego]
        self._lines("trajectories/others", others, 0.02, OTHER, 1.5)
        self._lines("trajectories/ego", [np.stack((ego.x, ego.y), -1)], 0.03, EGO, 2.5)
        for name in ("zones/ego", "zones/others", "ghosts", "gaps"):
            self._lines(name, [], 0.0, EGO, 2.5)
        self._lines("trajectories/optimized", [], 0.04, OPTIMIZED, 3.0)
        self.handles["polygons"] = self.scene.add_mesh_simple(
            "/polygons",
            vertices=np.zeros((3, 3)),
            faces=np.array([[0, 1, 2]]),
            color=OVERLAP,
            opacity=0.6,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
        )
        self.handles["gap_label"] = self.scene.add_label("/gap_label", "", font_screen_scale=1.2)
        self.update(s)

    def _lines(self, name: str, strips, z: float, color, width: float) -> None:
        self.handles[name] = self.scene.add_line_segments(
            f"/{name}", segments(strips, z), color, thickness=width, thickness_units="screen"
        )

    def set_layer(self, layer: str, on: bool) -> None:
        self.visible[layer] = on
        for name, h in self.handles.items():
            if name.split("/")[0] == layer or (layer == "gaps" and name == "gap_label"):
                h.visible = on
        if layer == "trajectories":
            self.handles["trajectories/optimized"].visible = on and self.visible["optimized"]

    def camera_top_down(self, client: viser.ClientHandle) -> None:
        c = self.centre
        client.camera.up_direction = (0.0, 1.0, 0.0)
        client.camera.position = (float(c[0]), float(c[1]) - 0.01, 0.6 * self.extent)
        client.camera.look_at = (float(c[0]), float(c[1]), 0.0)

    # --- per time step ----------------------------------------------------

    def update(self, s: Session) -> None:
        """Move everything to the session's current time."""
        ev, k = s.evaluation, s.time_index
        t = s.time
        sc = s.optimization.scenario if s.optimization is not None else s.scenario
        for a in sc.agents:
            box = self.boxes.get(a.id)
            if box is None:
                continue
            steps, x, y, h, _ = align(a, np.array([t]))
            box.visible = bool(steps.size)
            if steps.size:
                box.position = (float(x[0]), float(y[0]), 0.7)
                box.wxyz = _wxyz(float(h[0]))
        ego_zone = ev.ego_zone[k : k + 1]
        overlap_now = any(pr.overlap[i] for pr in ev.pairs for i in np.flatnonzero(pr.steps == k))
        self._set("zones/ego", list(outlines(ego_zone)), Z_ZONE, OVERLAP if overlap_now else EGO)
        strips, colors, polys, gaps = [], [], [], []
        for pr in ev.pairs:
            hit = np.flatnonzero(pr.steps == k)
            if not hit.size:
                continue
            i = int(hit[0])
            strips.append(outlines(pr.other_zone[i : i + 1])[0])
            colors.append(OVERLAP if pr.overlap[i] else CLEAR)
            if pr.overlap[i]:
                poly = pr.interaction.polygon(i)
                if len(poly) >= 3:
                    polys.append(poly)
            else:
                gap = np.stack((pr.interaction.n_v[i], pr.interaction.n_o[i]))
                gaps.append((float(pr.interaction.distance[i]), gap, pr.other))
        gaps.sort(key=lambda g: g[0])  # the nearest first; far ones only clutter
        focus = gaps[0] if gaps else None
        self._set("zones/others", strips, Z_ZONE, colors)
        self._set("gaps", [g for _, g, _ in gaps[:NEAREST_GAPS]], Z_GAP, GAP)
        label = self.handles["gap_label"]
        if focus is not None:
            distance, gap, other = focus
            mid = gap.mean(axis=0)
            label.position = (float(mid[0]), float(mid[1]), 0.5)
            label.text = f"D = {distance:.2f} m ({other})"
        label.visible = focus is not None and self.visible["gaps"]
        self._set_polygons(polys)
        ghosts = []
        if self.visible["ghosts"]:
            ahead = np.arange(k, min(k + 40, ev.t.size), 5)
            ghosts += list(outlines(ev.ego_zone[ahead]))
            worst = ev.worst
            if worst is not None:
                sel = np.flatnonzero((worst.steps >= k) & (worst.steps < k + 40))[::5]
                ghosts += list(outlines(worst.other_zone[sel])) if sel.size else []
        self._set("ghosts", ghosts, Z_ZONE / 2, GHOST)
        opt = s.optimization
        ghost = self.handles["original_ego"]
        ghost.visible = opt is not None and self.visible["optimized"]
        if opt is not None:  # where the original ego would be now, beside the optimized one
            steps, x, y, h, _ = align(s.scenario.agent(s.ego), np.array([t]))
            ghost.visible = ghost.visible and bool(steps.size)
            if steps.size:
                ghost.position, ghost.wxyz = (float(x[0]), float(y[0]), 0.7), _wxyz(float(h[0]))
            tr = opt.track
            self._set("trajectories/optimized", [np.stack((tr.x, tr.y), -1)], 0.04, OPTIMIZED)
            orig = s.scenario.agent(s.ego)
            self._set("trajectories/ego", [np.stack((orig.x, orig.y), -1)], 0.03, EGO)
        self.handles["trajectories/optimized"].visible = (
            opt is not None and self.visible["optimized"] and self.visible["trajectories"]
        )

    def show_track(self, xy: np.ndarray, zones_xy: list[np.ndarray]) -> None:
        """Draw a track being scrubbed (e.g. the swarm's best at an iteration)."""
        self._set("trajectories/optimized", [xy] + zones_xy, 0.04, OPTIMIZED)
        self.handles["trajectories/optimized"].visible = True

    def _set(self, name: str, strips, z: float, colors) -> None:
        h = self.handles[name]
        seg = segments(strips, z)
        if isinstance(colors, list):  # one colour per strip
            per = [
                np.tile(np.array(c, np.uint8), (len(s) - 1, 2, 1))
                for s, c in zip(strips, colors, strict=True)
            ]
            col = np.concatenate(per) if per else np.zeros((1, 2, 3), np.uint8)
        else:
            col = np.broadcast_to(np.array(colors, np.uint8), seg.shape).copy()
        h.points = seg
        h.colors = col
        layer = name.split("/")[0]
        h.visible = bool(strips) and self.visible.get(layer, True)

    def _set_polygons(self, polys: list[np.ndarray]) -> None:
        h = self.handles["polygons"]
        if not polys:
            h.visible = False
            return
        verts, faces, base = [], [], 0
        for poly in polys:  # convex: a fan from the first vertex
            n = len(poly)
            verts.append(np.concatenate((poly, np.full((n, 1), Z_POLY)), axis=1))
            faces.append(
                np.stack((np.zeros(n - 2, int), np.arange(1, n - 1), np.arange(2, n)), 1) + base
            )
            base += n
        h.vertices = np.concatenate(verts).astype(np.float32)
        h.faces = np.concatenate(faces).astype(np.uint32)
        h.visible = self.visible["polygons"]


def zone_outlines_of(track, params, every: int = 10) -> list[np.ndarray]:
    """Safety-zone outlines along a track, every ``every`` steps (for scrubbing)."""
    k = np.arange(0, track.t.size, every)
    z = safety_zone(
        track.x[k],
        track.y[k],
        track.heading[k],
        track.speed[k],
        track.length,
        track.width,
        params.ttc_th,
        params.d_safe,
    )
    return list(outlines(z, 32))

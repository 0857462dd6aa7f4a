"""The top-down camera: frame a region of the ground, follow the ego.

The scene's canvas lies between the docked panels, and each client reports its
own aspect ratio and vertical field of view, so a region framed here is inside
what that client sees, whatever the window size.
"""

from __future__ import annotations

import numpy as np
import viser

from trajeval_viz.evaluation import align

from .session import Session

MARGIN = 1.5  # the framed region fills 1/MARGIN of the canvas (room for labels)
MIN_EXTENT = 30.0  # m: never closer than this across
WINDOW = 2.0  # s: the action around a moment, before and after
FOLLOW_HALF = 25.0  # m: what "follow ego" keeps in view around the ego


def frame(client: viser.ClientHandle, lo: np.ndarray, hi: np.ndarray) -> None:
    """Look straight down at the box ``lo``-``hi`` (m, (2,) each), fitted to the canvas."""
    centre = (lo + hi) / 2
    half = np.maximum((hi - lo) / 2, MIN_EXTENT / 2)
    aspect = float(client.camera.aspect) or 1.0
    tan = float(np.tan(client.camera.fov / 2))
    height = MARGIN * max(half[1], half[0] / aspect) / tan
    client.camera.up_direction = (0.0, 1.0, 0.0)
    client.camera.position = (float(centre[0]), float(centre[1]) - 1e-2, float(height))
    client.camera.look_at = (float(centre[0]), float(centre[1]), 0.0)


def action_box(
    s: Session, t: float | None = None, other: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The ground box (lo, hi) around the ego and ``other`` (default: the worst
    opponent) within :data:`WINDOW` of ``t`` (default: the current time; the ego
    alone if there is no opponent)."""
    ev = s.evaluation
    worst = ev.worst
    if other is not None:
        worst = next((p for p in ev.pairs if p.other == other), worst)
    t = s.time if t is None else t
    sc = s.shown_scenario()
    ids = [s.ego] + ([worst.other] if worst is not None else [])
    ts = np.linspace(t - WINDOW, t + WINDOW, 9)
    pts = []
    for agent in ids:
        _, x, y, _, _ = align(sc.agent(agent), ts)
        pts.append(np.stack((x, y), -1))
    k = int(np.argmin(np.abs(ev.t - t)))
    zones = [ev.ego_zone[k : k + 1]]
    if worst is not None and worst.steps.size:
        i = int(np.argmin(np.abs(worst.steps - k)))
        zones.append(worst.other_zone[i : i + 1])
    for z in zones:  # a zone's bounding circle
        r = float(np.maximum(z.rx, z.ry)[0])
        c = np.array([float(z.cx[0]), float(z.cy[0])])
        pts.append(np.stack((c - r, c + r)))
    xy = np.concatenate(pts)
    if xy.size == 0:
        ego = sc.agent(s.ego)
        xy = np.stack((ego.x, ego.y), -1)
    return xy.min(axis=0), xy.max(axis=0)


def around(client: viser.ClientHandle, x: float, y: float, half: float = FOLLOW_HALF) -> None:
    """Frame the square of half-side ``half`` (m) around (x, y)."""
    frame(client, np.array([x - half, y - half]), np.array([x + half, y + half]))


def follow(client: viser.ClientHandle, x: float, y: float) -> None:
    """Keep the zoom, put (x, y) at the centre."""
    height = float(client.camera.position[2])
    client.camera.position = (x, y - 1e-2, height)
    client.camera.look_at = (x, y, 0.0)

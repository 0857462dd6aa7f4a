"""The top-down camera: frame a region of the ground, follow the ego.

The scene's canvas lies between the docked panels, and each client reports its
own aspect ratio and vertical field of view, so a region framed here is inside
what that client sees, whatever the window size.
"""

from __future__ import annotations

import numpy as np
import viser

from trajeval_viz.drawing import boxes
from trajeval_viz.evaluation import align

from .session import Session

MARGIN = 1.5  # the framed region fills 1/MARGIN of the canvas (room for labels)
MIN_EXTENT = 30.0  # m: never closer than this across
WINDOW = 2.0  # s: an agent absent at a moment is framed where it is nearest, this close
FOLLOW_HALF = 25.0  # m: what "follow ego" keeps in view around the ego
KEEP_MARGIN = 0.08  # of the canvas's smaller extent: the ego nearer an edge is re-centred


# per client id: the box last framed and the canvas aspect it was fitted to
_framed: dict[int, tuple[np.ndarray, np.ndarray, float]] = {}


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
    _framed[client.client_id] = (lo, hi, aspect)


def refit(client: viser.ClientHandle) -> None:
    """Frame the box last framed again once the canvas has changed shape (the
    docked panels take their width after the first frame), while the camera
    still looks where that frame put it."""
    if client.client_id not in _framed:
        return
    lo, hi, aspect = _framed[client.client_id]
    now = float(client.camera.aspect) or 1.0
    centre = (lo + hi) / 2
    still = np.allclose(np.asarray(client.camera.look_at, float)[:2], centre, atol=1e-3)
    if still and abs(now - aspect) > 0.01 * aspect:
        frame(client, lo, hi)


def action_box(
    s: Session, t: float | None = None, other: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The ground box (lo, hi) of the action at ``t`` (default: the current time):
    the ego's and ``other``'s (default: the worst opponent's) boxes, and their
    zones' overlap area or the gap segment between them; not the whole zones,
    which stretch TTC_th v ahead (DEU_Gar's 60 m framed the cars at a fifth of
    the canvas). An agent absent at ``t``: where it is within :data:`WINDOW`."""
    ev = s.evaluation
    worst = ev.worst
    if other is not None:
        worst = next((p for p in ev.pairs if p.other == other), worst)
    t = s.time if t is None else t
    sc = s.shown_scenario()
    pts = [_footprint(sc.agent(s.ego), t)]
    if worst is not None:
        pts.append(_footprint(sc.agent(worst.other), t))
        k = int(np.argmin(np.abs(ev.t - t)))
        hit = np.flatnonzero(worst.steps == k)
        if hit.size:  # what the scene explains between the two: the area, or the gap
            i = int(hit[0])
            r = worst.interaction
            between = r.polygon(i) if worst.overlap[i] else np.stack((r.n_v[i], r.n_o[i]))
            pts.append(np.asarray(between, float).reshape(-1, 2))
    xy = np.concatenate(pts)
    xy = xy[np.isfinite(xy).all(axis=1)]
    if xy.size == 0:
        ego = sc.agent(s.ego)
        xy = np.stack((ego.x, ego.y), -1)
    return xy.min(axis=0), xy.max(axis=0)


def _footprint(agent, t: float) -> np.ndarray:
    """The corners (4, 2) (m) of ``agent``'s box at ``t``, or where it is nearest
    ``t`` within :data:`WINDOW` (none there: (0, 2))."""
    ts = np.array([t, *np.linspace(t - WINDOW, t + WINDOW, 9)])
    steps, x, y, h, _ = align(agent, ts)
    if not steps.size:
        return np.zeros((0, 2))
    j = int(np.argmin(np.abs(ts[steps] - t)))
    return boxes(x[j : j + 1], y[j : j + 1], h[j : j + 1], agent.length, agent.width)[0, :4]


def visible_box(camera, z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The box (lo, hi) (m, (2,) each) of the plane at height ``z`` (m) a camera
    looking down sees: its canvas, which lies between the docked panels (the
    client's aspect ratio is the canvas's), around the point it looks at."""
    eye, target = np.asarray(camera.position, float), np.asarray(camera.look_at, float)
    depth = max(float(np.linalg.norm(eye - target)) - z, 0.0)  # nearer: a smaller box
    half_h = depth * float(np.tan(camera.fov / 2))
    half = np.array([half_h * (float(camera.aspect) or 1.0), half_h])
    return target[:2] - half, target[:2] + half


def ego_circle(s: Session) -> tuple[float, float, float] | None:
    """The circle (x, y, radius, m) around the ego's safety zone now, which covers
    its box; None when the ego has no step now."""
    ev, k = s.evaluation, s.time_index
    if not 0 <= k < ev.t.size:
        return None
    z = ev.ego_zone[k : k + 1]
    return float(z.cx[0]), float(z.cy[0]), float(np.maximum(z.rx, z.ry)[0])


def shows(client: viser.ClientHandle, x: float, y: float, radius: float = 0.0) -> bool:
    """Whether the client's canvas shows the circle of ``radius`` (m) around the
    ground point (x, y), with ``KEEP_MARGIN`` of its extent to spare on every
    side (a circle larger than a third of the canvas: its centre)."""
    lo, hi = visible_box(client.camera)
    extent = float(np.min(hi - lo))
    margin = KEEP_MARGIN * extent + (radius if radius < extent / 3 else 0.0)
    return bool(lo[0] + margin <= x <= hi[0] - margin and lo[1] + margin <= y <= hi[1] - margin)


def keep(client: viser.ClientHandle, s: Session) -> None:
    """Bring the ego's zone back to the centre of the canvas, at the same zoom,
    once part of it has left the canvas (a time moved by hand)."""
    circle = ego_circle(s)
    if circle is not None and not shows(client, *circle):
        follow(client, circle[0], circle[1])


def around(client: viser.ClientHandle, x: float, y: float, half: float = FOLLOW_HALF) -> None:
    """Frame the square of half-side ``half`` (m) around (x, y)."""
    frame(client, np.array([x - half, y - half]), np.array([x + half, y + half]))


def follow(client: viser.ClientHandle, x: float, y: float) -> None:
    """Keep the zoom, put (x, y) at the centre."""
    height = float(client.camera.position[2])
    client.camera.position = (x, y - 1e-2, height)
    client.camera.look_at = (x, y, 0.0)

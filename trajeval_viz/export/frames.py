"""One video frame of an evaluation: the top view of the scene as the debugger draws
it, the strip under it (Int(t), and TTC(t) when the pairs have it) and a title,
as an RGB array (H, W, 3) uint8.

Drawn with Pillow. What never moves (grid, map, every track, the strip's curves and
axes, the title) is drawn once per clip; a frame copies it and draws what moves:
boxes with heading chevrons, zones (red while overlapping), the intersection
polygon, the gap segments, the labels and the strip's time cursor. The scene is
drawn at twice the size and halved (antialiased lines); text is drawn at size.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..drawing import (
    ASINH,
    GRID,
    GRID_CELL,
    GRID_MAJOR,
    GRID_SECTION,
    NEAREST_GAPS,
    agent_text,
    at_step,
    boxes,
    chevrons,
    gap_at,
    gap_text,
    int_text,
    int_ticks,
    map_strokes,
    outlines,
    worst_ring,
)
from ..evaluation import Evaluation, align
from ..ids import short_id
from ..palette import EGO, GAP, MAP, OPPONENTS, OVERLAP, RGB, agent_color, opponent_colors, tint
from ..scenario import Agent

WHITE: RGB = (255, 255, 255)
INK: RGB = (17, 24, 39)  # text, the worst opponent's ring, the time cursor
MUTED: RGB = (100, 116, 139)
POLYGON_FILL: RGB = tint(OVERLAP, 0.55)
GHOST_TINT = 0.55  # the track not shown: lighter, as in the debugger
TTC_MAX = 10.0  # s: the top of the strip's TTC axis at most
MAX_SERIES = 5  # opponents drawn on the strip: the most critical ones
SUPER = 2  # the scene is drawn at SUPER times the size, then reduced
MIN_EXTENT = 30.0  # m: the view is never closer than this across
NEAR = 30.0  # m: an opponent farther from the ego is not framed
MARGIN = 1.15  # the framed box fills 1/MARGIN of the scene area
MAX_CANVAS = 40e6  # px of the background canvas (at SUPER times the size) a camera may pan
BASE_HEIGHT = 720  # px: the sizes below are for this frame height and scale with it
TITLE_PX, TEXT_PX, SMALL_PX = 21, 17, 14  # font sizes at BASE_HEIGHT


FONT_FILES = ("DejaVuSans.ttf", "LiberationSans-Regular.ttf")  # found by Pillow in system fonts
BOLD_FILES = ("DejaVuSans-Bold.ttf", "LiberationSans-Bold.ttf")
ASCII = str.maketrans(
    {"²": "^2", "−": "-", "…": "...", "·": "|", "∞": "inf"}
)  # for Pillow's own font


@functools.cache
def font(px: int, bold: bool = False) -> ImageFont.FreeTypeFont:
    """A system sans-serif font (DejaVu or Liberation) at ``px`` pixels, else
    Pillow's bundled one (Aileron, which lacks ² and −: see :func:`printable`)."""
    for name in BOLD_FILES + FONT_FILES if bold else FONT_FILES:
        try:
            return ImageFont.truetype(name, max(px, 8))
        except OSError:
            continue
    return ImageFont.load_default(size=max(px, 8))


def printable(text: str, f: ImageFont.FreeTypeFont) -> str:
    """``text`` as ``f`` can draw it: ASCII stand-ins for ² and − in Pillow's own font."""
    return text if f.getname()[0] in ("DejaVu Sans", "Liberation Sans") else text.translate(ASCII)


@dataclass(frozen=True)
class Layout:
    """Where each part of a W x H frame lies (pixels): the title band on top, the
    scene in the middle, the strip at the bottom."""

    width: int
    height: int

    @property
    def unit(self) -> float:
        """The scale of every font size and line width: 1 at 720 px high."""
        return self.height / BASE_HEIGHT

    @property
    def title(self) -> tuple[int, int, int, int]:
        return (0, 0, self.width, int(88 * self.unit))

    @property
    def strip(self) -> tuple[int, int, int, int]:
        return (0, self.height - int(150 * self.unit), self.width, self.height)

    @property
    def scene(self) -> tuple[int, int, int, int]:
        return (0, self.title[3], self.width, self.strip[1])


class View:
    """World (m, x east, y north) to the pixels (x right, y down) of a w x h canvas
    centred on ``centre`` (m) at ``scale`` px per m."""

    def __init__(self, centre: np.ndarray, scale: float, w: int, h: int):
        self.centre, self.scale, self.w, self.h = np.asarray(centre, float), scale, w, h

    def px(self, xy: np.ndarray) -> np.ndarray:
        """Points (..., 2) in m -> pixels (..., 2)."""
        xy = np.asarray(xy, float)
        u = (xy[..., 0] - self.centre[0]) * self.scale + self.w / 2
        v = (self.centre[1] - xy[..., 1]) * self.scale + self.h / 2
        return np.stack((u, v), -1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The ground box (lo, hi) in m that the canvas shows."""
        half = np.array([self.w, self.h]) / (2 * self.scale)
        return self.centre - half, self.centre + half


def fit_scale(half: np.ndarray, w: int, h: int) -> float:
    """px per m at which a box of half-sizes ``half`` (m, at least MIN_EXTENT / 2)
    fills 1/MARGIN of a w x h pixel area."""
    half = np.maximum(np.asarray(half, float), MIN_EXTENT / 2)
    return float(min(w / (2 * half[0] * MARGIN), h / (2 * half[1] * MARGIN)))


def _fixed(box, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A camera that stays on the ground box ``box`` = (lo, hi) for n frames."""
    lo, hi = (np.asarray(v, float) for v in box)
    return np.tile((lo + hi) / 2, (n, 1)), (hi - lo) / 2


def _zone_boxes(z) -> tuple[np.ndarray, np.ndarray]:
    """Each ellipse's axis-aligned box (lo, hi), (N, 2) each, in m."""
    c, s = np.abs(np.cos(z.theta)), np.abs(np.sin(z.theta))
    half = np.stack((np.hypot(z.rx * c, z.ry * s), np.hypot(z.rx * s, z.ry * c)), -1)
    centre = np.stack((np.asarray(z.cx), np.asarray(z.cy)), -1)
    return centre - half, centre + half


def camera_path(data: ClipData, smooth: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A camera that follows the action: per frame, the centre (n, 2) of the box
    around the ego, its safety zone and the worst opponent while within NEAR of the
    ego, averaged over ``smooth`` s (no jitter); and one half-size (2,) in m that
    holds every frame's box (a steady zoom)."""
    ev, k = data.ev, data.steps
    lo, hi = _zone_boxes(ev.ego_zone)
    ego = data.pose[data.agents.index(ev.scenario.agent(ev.ego)), k, :2]
    lo, hi = np.minimum(lo[k], ego), np.maximum(hi[k], ego)
    if data.worst is not None:
        other = data.pose[[a.id for a in data.agents].index(data.worst), k, :2]
        near = np.hypot(*(other - ego).T) <= NEAR  # False where absent (NaN)
        lo[near], hi[near] = np.minimum(lo[near], other[near]), np.maximum(hi[near], other[near])
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    n = max(int(round(smooth / max(_dt(data.times), 1e-9))), 1)
    kernel = np.ones(2 * n + 1) / (2 * n + 1)
    padded = np.pad(centre, ((n, n), (0, 0)), mode="edge")
    centre = np.stack([np.convolve(padded[:, j], kernel, "valid") for j in range(2)], -1)
    return centre, half.max(axis=0) + np.abs(centre - (lo + hi) / 2).max(axis=0)


def action_box(ev: Evaluation, times: np.ndarray, others: list[str]) -> tuple[np.ndarray, ...]:
    """The ground box (lo, hi) around the ego and its safety zone over ``times`` (s),
    and ``others`` while within NEAR of the ego."""
    sc, inside = ev.scenario, (ev.t >= times[0] - 1e-9) & (ev.t <= times[-1] + 1e-9)
    z = ev.ego_zone
    c, s = np.abs(np.cos(z.theta)), np.abs(np.sin(z.theta))
    half = np.stack((np.hypot(z.rx * c, z.ry * s), np.hypot(z.rx * s, z.ry * c)), -1)[inside]
    centre = np.stack((np.asarray(z.cx), np.asarray(z.cy)), -1)[inside]
    pts = [centre - half, centre + half]
    steps, x, y, _, _ = align(sc.agent(ev.ego), times)
    ego = np.full((times.size, 2), np.nan)
    ego[steps] = np.stack((x, y), -1)
    pts.append(ego[steps])
    for agent in others:
        steps, x, y, _, _ = align(sc.agent(agent), times)
        near = np.hypot(x - ego[steps, 0], y - ego[steps, 1]) <= NEAR
        pts.append(np.stack((x, y), -1)[near])
    xy = np.concatenate(pts)
    return xy.min(axis=0), xy.max(axis=0)


def _flat(strip: np.ndarray) -> list[float]:
    return np.asarray(strip, float).ravel().tolist()


class ClipData:
    """What a clip shows at each of its frame times ``times`` (s), whatever draws it:
    the nearest evaluation step of each frame, every agent's pose at each step,
    the colours, the worst opponent, where any zone overlaps the ego's, and the
    strip's Int(t) series (the most critical opponents within the clip)."""

    def __init__(
        self,
        ev: Evaluation,
        times: np.ndarray,
        *,
        ghost: Agent | None = None,
        ghost_color: RGB = EGO,
        ego_color: RGB = EGO,
    ):
        self.ev, self.times = ev, np.asarray(times, float)
        self.ego_color, self.ghost, self.ghost_color = ego_color, ghost, ghost_color
        self.colors = opponent_colors(ev.scenario, ev.ego)
        self.worst = ev.worst.other if ev.worst is not None else None
        self.others = [self.worst] if self.worst else []  # framed beside the ego
        steps = np.clip(np.searchsorted(ev.t, self.times - 1e-9), 0, ev.t.size - 1)
        before = np.maximum(steps - 1, 0)
        nearer = np.abs(ev.t[before] - self.times) < np.abs(ev.t[steps] - self.times)
        self.steps = np.where(nearer, before, steps)  # each frame's nearest step
        self.agents = list(ev.scenario.agents)
        pose = np.full((len(self.agents), ev.t.size, 3), np.nan)
        for j, a in enumerate(self.agents):
            steps, x, y, h, _ = align(a, ev.t)
            pose[j, steps] = np.stack((x, y, h), -1)
        self.pose = pose  # (agents, steps, 3): x, y (m), heading (rad); NaN where absent
        self.size = np.array([(a.length, a.width) for a in self.agents])
        self.agent_colors = [self._color(a) for a in self.agents]
        self.overlap_any = np.zeros(ev.t.size, bool)
        for p in ev.pairs:
            self.overlap_any[p.steps[p.overlap]] = True
        self.series = self._strip_series()
        pairs = {p.other: p for p in ev.pairs}
        self.ttc_series = [  # TTC(t) (s, inf: no contact ahead) of the same opponents
            (other, color, t, pairs[other].ttc)
            for other, color, t, _ in self.series
            if getattr(pairs[other], "ttc", None) is not None
        ]

    def _color(self, a: Agent) -> RGB:
        return agent_color(a, self.ev.ego, self.colors, self.ego_color)

    def _strip_series(self) -> list[tuple[str, RGB, np.ndarray, np.ndarray]]:
        """(id, colour, t, Int) of the most critical opponents within the clip."""
        t0, t1 = self.times[0], self.times[-1]
        ranked = sorted(
            (p for p in self.ev.pairs if p.max_int is not None), key=lambda p: -p.max_int
        )
        out = []
        for p in ranked[:MAX_SERIES]:
            inside = (p.t >= t0 - 1e-9) & (p.t <= t1 + 1e-9)
            if inside.any():
                out.append((p.other, self.colors.get(p.other, OPPONENTS[0]), p.t, p.int))
        return out

    def int_range(self) -> tuple[float, float]:
        """The strip's Int axis (lo, hi): the series within the clip, at least -1..1,
        with room."""
        t0, t1 = float(self.times[0]) - 1e-9, float(self.times[-1]) + 1e-9
        values = [v[(t >= t0) & (t <= t1)] for _, _, t, v in self.series]
        lo = min([-1.0] + [float(np.nanmin(v)) for v in values if v.size]) * 1.15
        hi = max([1.0] + [float(np.nanmax(v)) for v in values if v.size]) * 1.15
        return lo, hi


class FrameRenderer(ClipData):
    """Frames (H, W, 3) uint8 of ``ev`` for the clip times ``times`` (s).

    ``title`` and ``subtitle``: the title band's two lines; ``ghost``: the ego track
    not shown (drawn lighter, with its box at the frame's time); ``ego_color``: the
    shown track's colour; ``box``: the ground box (lo, hi) in m to frame (default:
    the ego and the worst opponent over the clip).
    """

    def __init__(
        self,
        ev: Evaluation,
        times: np.ndarray,
        size: tuple[int, int] = (1280, 720),
        *,
        title: str = "",
        subtitle: str = "",
        ghost: Agent | None = None,
        ghost_color: RGB = EGO,
        ego_color: RGB = EGO,
        box: tuple[np.ndarray, np.ndarray] | None = None,
    ):
        super().__init__(ev, times, ghost=ghost, ghost_color=ghost_color, ego_color=ego_color)
        self.layout = lay = Layout(*size)
        x0, y0, x1, y1 = lay.scene
        w, h = (x1 - x0) * SUPER, (y1 - y0) * SUPER  # the scene area, at SUPER times the size
        centres, half = camera_path(self) if box is None else _fixed(box, len(self.times))
        scale = fit_scale(half, w, h)
        room = np.array([w, h]) / (2 * scale)  # m from a frame's centre to its edges
        lo, hi = centres.min(axis=0) - room, centres.max(axis=0) + room
        if np.prod((hi - lo) * scale) > MAX_CANVAS:  # a long drive: one fixed view of it all
            centres, half = _fixed(action_box(ev, self.times, self.others), len(self.times))
            scale = fit_scale(half, w, h)
            room = np.array([w, h]) / (2 * scale)
            lo, hi = centres.min(axis=0) - room, centres.max(axis=0) + room
        W, H = (2 * np.ceil((hi - lo) * scale / 2)).astype(int)  # the canvas every frame crops
        self.view = View((lo + hi) / 2, scale, int(W), int(H))
        corner = np.round(self.view.px(centres) / SUPER - np.array([w, h]) / (2 * SUPER))
        self.corners = (corner * SUPER).astype(int)  # each frame's window in the canvas
        self.window = (w, h)
        u = lay.unit
        self.fonts = {
            "title": font(round(TITLE_PX * u), bold=True),
            "text": font(round(TEXT_PX * u)),
            "small": font(round(SMALL_PX * u)),
        }
        self.ego_outline = self.view.px(outlines(ev.ego_zone))  # every step's, in one batch
        self.pair_outline = [self.view.px(outlines(p.other_zone)) for p in ev.pairs]
        self.scene_bg = self._scene_background()  # the whole canvas, at SUPER times the size
        self.scene_1x = self.scene_bg.reduce(SUPER)
        self.base = self._frame_background(title, subtitle)  # title band and strip, at size
        self.frame = self.base.copy()  # redrawn in place, frame after frame

    # --- what is drawn once ----------------------------------------------

    def _scene_background(self) -> Image.Image:
        view, sc = self.view, self.ev.scenario
        img = Image.new("RGB", (view.w, view.h), WHITE)
        d = ImageDraw.Draw(img)
        lo, hi = view.bounds()
        for step, color in ((GRID_CELL, GRID), (GRID_SECTION, GRID_MAJOR)):
            for x in np.arange(np.ceil(lo[0] / step) * step, hi[0], step):
                u = view.px(np.array([x, 0.0]))[0]
                d.line([u, 0, u, view.h], fill=color, width=SUPER)
            for y in np.arange(np.ceil(lo[1] / step) * step, hi[1], step):
                v = view.px(np.array([0.0, y]))[1]
                d.line([0, v, view.w, v], fill=color, width=SUPER)
        w = max(int(round(SUPER * self.layout.unit)), 1)
        for line, centre in map_strokes(sc.map):
            style = (
                {"fill": tint(MAP, 0.4), "width": w}
                if centre
                else {"fill": MAP, "width": int(1.5 * w)}
            )
            d.line(_flat(view.px(line)), **style)
        for a, color in zip(self.agents, self.agent_colors, strict=True):
            if a.id != self.ev.ego and a.t.size > 1:
                d.line(_flat(view.px(np.stack((a.x, a.y), -1))), fill=tint(color, 0.35), width=w)
        if self.ghost is not None:
            g = np.stack((self.ghost.x, self.ghost.y), -1)
            d.line(_flat(view.px(g)), fill=tint(self.ghost_color, GHOST_TINT), width=2 * w)
        ego = self.ev.scenario.agent(self.ev.ego)
        d.line(_flat(view.px(np.stack((ego.x, ego.y), -1))), fill=self.ego_color, width=3 * w)
        return img

    def _frame_background(self, title: str, subtitle: str) -> Image.Image:
        lay, u = self.layout, self.layout.unit
        img = Image.new("RGB", (lay.width, lay.height), WHITE)
        d = ImageDraw.Draw(img)
        pad = int(14 * u)
        room = int(lay.width * 0.75) - 2 * pad  # the time stands on the right
        self._write(d, (pad, int(8 * u)), self._fit(d, title, "title", room), "title", INK)
        for n, line in enumerate(subtitle.split("\n")[:2]):
            line = self._fit(d, line, "text", lay.width - 2 * pad)
            self._write(d, (pad, int((37 + 24 * n) * u)), line, "text", INK if n else MUTED)
        d.line([0, lay.title[3] - 1, lay.width, lay.title[3] - 1], fill=GRID_MAJOR, width=1)
        self._strip_background(d)
        return img

    # --- the Int(t) strip ------------------------------------------------------

    def _strip_background(self, d: ImageDraw.ImageDraw) -> None:
        lay, u = self.layout, self.layout.unit
        x0, y0, x1, y1 = lay.strip
        d.line([0, y0, lay.width, y0], fill=GRID_MAJOR, width=1)
        self.plot = (x0 + int(80 * u), y0 + int(30 * u), x1 - int(20 * u), y1 - int(26 * u))
        self.plot_ttc = None
        if self.ttc_series:  # Int(t) on the left, TTC(t) on the right
            px0, py0, px1, py1 = self.plot
            split = px0 + int(0.64 * (px1 - px0))
            self.plot = (px0, py0, split, py1)
            self.plot_ttc = (split + int(70 * u), py0, px1, py1)
            self._ttc_background(d)
        px0, py0, px1, py1 = self.plot
        series = self.series
        lo, hi = self.int_range()
        self.y_range = (float(np.arcsinh(lo / ASINH)), float(np.arcsinh(hi / ASINH)))
        ticks, names = int_ticks(lo, hi, count=max(int((py1 - py0) / (22 * u)), 2))
        for v, name in zip(ticks, names, strict=True):
            y = self._y(v)
            d.line([px0, y, px1, y], fill=GRID if v else MAP, width=1)
            self._write(d, (px0 - int(6 * u), y), name, "small", MUTED, "rm")
        t0, t1 = float(self.times[0]), float(self.times[-1])
        self._time_axis(d, self.plot)
        d.rectangle([px0, py0, px1, py1], outline=MAP, width=1)
        width = max(int(round(2 * u)), 1)
        for _, color, t, v in series:
            runs = np.split(np.arange(t.size), np.flatnonzero(np.diff(t) > 1.5 * _dt(t)) + 1)
            for run in runs:
                keep = run[(t[run] >= t0 - 1e-9) & (t[run] <= t1 + 1e-9)]
                if keep.size > 1:
                    pts = np.stack((self._x(t[keep]), self._y(v[keep])), -1)
                    d.line(_flat(pts), fill=color, width=width)
        self._write(
            d, (px0, y0 + int(6 * u)), "Int(t): overlap A (m²) up, gap −D (m) down", "small", MUTED
        )

    def _time_axis(self, d: ImageDraw.ImageDraw, plot) -> None:
        """Round time ticks (s) under ``plot``, at most one per 90 px."""
        u = self.layout.unit
        px0, _, px1, py1 = plot
        t0, t1 = float(self.times[0]), float(self.times[-1])
        step = _nice_step((t1 - t0) / max((px1 - px0) / (90 * u), 1)) if t1 > t0 else 1.0
        for t in np.arange(np.ceil(t0 / step) * step, t1 + 1e-9, step):
            x = self._x(t, plot)
            d.line([x, py1, x, py1 + int(4 * u)], fill=MUTED, width=1)
            self._write(d, (x, py1 + int(6 * u)), f"{t:g} s", "small", MUTED, "mt")

    def _ttc_background(self, d: ImageDraw.ImageDraw) -> None:
        """TTC(t) of the strip's opponents (their boxes at constant velocity, see
        docs/metrics.md): 0 to the largest finite value within the clip (at most
        TTC_MAX s), a gap where it is infinite (no contact ahead), the zones' TTC
        threshold dashed for reference."""
        u, plot = self.layout.unit, self.plot_ttc
        px0, py0, px1, py1 = plot
        t0, t1 = float(self.times[0]) - 1e-9, float(self.times[-1]) + 1e-9
        finite = [v[(t >= t0) & (t <= t1) & np.isfinite(v)] for _, _, t, v in self.ttc_series]
        top = max([1.0] + [float(v.max()) for v in finite if v.size])
        self.ttc_top = min(1.15 * top, TTC_MAX)
        step = _nice_step(self.ttc_top / 3)
        for v in np.arange(0.0, self.ttc_top + 1e-9, step):
            y = self._y_ttc(v)
            d.line([px0, y, px1, y], fill=GRID, width=1)
            self._write(d, (px0 - int(6 * u), y), f"{v:g} s", "small", MUTED, "rm")
        th = float(self.ev.params.ttc_th)
        if th <= self.ttc_top:
            y = float(self._y_ttc(th))
            for x in np.arange(px0, px1, 8 * u):
                d.line([x, y, min(x + 4 * u, px1), y], fill=MUTED, width=1)
        self._time_axis(d, plot)
        d.rectangle([px0, py0, px1, py1], outline=MAP, width=1)
        width = max(int(round(2 * u)), 1)
        for _, color, t, v in self.ttc_series:
            shown = (t >= t0) & (t <= t1) & (v <= self.ttc_top)  # beyond the axis: a gap
            gaps = np.flatnonzero(np.diff(np.flatnonzero(shown)) > 1) + 1
            for run in np.split(np.flatnonzero(shown), gaps):
                if run.size > 1:
                    pts = np.stack((self._x(t[run], plot), self._y_ttc(v[run])), -1)
                    d.line(_flat(pts), fill=color, width=width)
        title = "TTC(t) of the boxes; dashed: TTC_th"
        self._write(d, (px0, self.layout.strip[1] + int(6 * u)), title, "small", MUTED)

    def _y_ttc(self, v):
        _, py0, _, py1 = self.plot_ttc
        return py1 - np.asarray(v, float) / self.ttc_top * (py1 - py0)

    def _x(self, t, plot=None):
        px0, _, px1, _ = plot or self.plot
        t0, t1 = float(self.times[0]), float(self.times[-1])
        return px0 + (np.asarray(t, float) - t0) / max(t1 - t0, 1e-9) * (px1 - px0)

    def _y(self, v):
        _, py0, _, py1 = self.plot
        lo, hi = self.y_range
        return py1 - (np.arcsinh(np.asarray(v, float) / ASINH) - lo) / (hi - lo) * (py1 - py0)

    # --- one frame ---------------------------------------------------------

    def render(self, i: int) -> np.ndarray:
        """Frame ``i`` (at ``times[i]``) as an RGB array (H, W, 3) uint8."""
        return np.asarray(self.image(i))

    def image(self, i: int) -> Image.Image:
        """Frame ``i`` as a Pillow RGB image, redrawn in place by the next call.

        The frame's window of the background canvas is pasted, the title band and
        the strip are restored, and the moving shapes are drawn at SUPER times the
        size on a crop of the canvas that just holds them, then reduced."""
        k, t = int(self.steps[i]), float(self.times[i])
        frame, lay = self.frame, self.layout
        sx, sy, _, _ = lay.scene
        cx, cy = self.corners[i]
        w, h = self.window
        frame.paste(self.scene_1x.crop((cx // SUPER, cy // SUPER, (cx + w) // SUPER,
                                        (cy + h) // SUPER)), (sx, sy))  # fmt: skip
        for rect in (lay.title, lay.strip):
            frame.paste(self.base.crop(rect), rect[:2])
        shapes, labels = self._shapes(k, t)
        box = self._extent(shapes, (cx, cy, cx + w, cy + h))
        if box is not None:
            region = self.scene_bg.crop(box)
            _paint(ImageDraw.Draw(region), shapes, box[:2])
            frame.paste(region.reduce(SUPER), (sx + (box[0] - cx) // SUPER,
                                                sy + (box[1] - cy) // SUPER))  # fmt: skip
        d = ImageDraw.Draw(frame)
        placed: list[tuple[float, ...]] = []
        for text, (u, v), anchor, color in labels:
            self._label(d, (sx + (u - cx) / SUPER, sy + (v - cy) / SUPER), text, anchor, color,
                        placed)  # fmt: skip
        self._cursor(d, k, t)
        return frame

    def to_frame(self, i: int, xy: np.ndarray) -> np.ndarray:
        """Ground points (..., 2) in m -> their pixels (..., 2) in frame ``i``."""
        sx, sy, _, _ = self.layout.scene
        return (self.view.px(xy) - self.corners[i]) / SUPER + (sx, sy)

    def _extent(self, shapes: list, window) -> tuple[int, int, int, int] | None:
        """The rectangle (x0, y0, x1, y1) of the canvas that holds ``shapes`` (with room
        for line widths) within ``window``, on the SUPER grid; None if none is in it."""
        if not shapes:
            return None
        pts = np.concatenate([np.asarray(pts, float).reshape(-1, 2) for _, pts, _ in shapes])
        pad = 8 * SUPER * self.layout.unit
        lo = np.floor((pts.min(axis=0) - pad) / SUPER) * SUPER
        hi = np.ceil((pts.max(axis=0) + pad) / SUPER) * SUPER
        lo = np.maximum(lo, window[:2]).astype(int)
        hi = np.minimum(hi, window[2:]).astype(int)
        if np.any(hi <= lo):
            return None
        return int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])

    def _shapes(self, k: int, t: float) -> tuple[list, list]:
        """What moves at step ``k`` (time ``t``), in SUPER-size scene pixels, in drawing
        order: (kind, points, style) for :func:`_paint`, and the labels to write at
        size as (text, point, anchor, colour)."""
        ev, view, u = self.ev, self.view, self.layout.unit
        w = max(int(round(SUPER * u)), 1)
        shapes, labels = [], []
        if self.ghost is not None:  # the other track's box where it would be now
            steps, x, y, h, _ = align(self.ghost, np.array([t]))
            if steps.size:
                g = view.px(boxes(x, y, h, self.ghost.length, self.ghost.width)[0, :4])
                shapes.append(("polygon", g, {"fill": tint(self.ghost_color, 0.7)}))
        polys, gaps = [], []
        for n, p, i in at_step(ev.pairs, k):
            outline = self.pair_outline[n]
            if p.overlap[i]:
                shapes.append(("line", outline[i], {"fill": OVERLAP, "width": int(2.5 * w)}))
                poly = p.interaction.polygon(i)
                if len(poly) >= 3:
                    polys.append(view.px(poly))
            else:
                color = self.colors.get(p.other, OPPONENTS[0])
                shapes.append(("line", outline[i], {"fill": color, "width": 2 * w}))
                gaps.append(gap_at(p, i))
        ego_zone = OVERLAP if self.overlap_any[k] else self.ego_color
        shapes.append(("line", self.ego_outline[k], {"fill": ego_zone, "width": int(2.5 * w)}))
        for poly in polys:
            style = {"fill": POLYGON_FILL, "outline": OVERLAP, "width": w}
            shapes.append(("polygon", poly, style))
        self._agents(shapes, labels, k, w)
        gaps.sort(key=lambda g: g.distance)
        for n, (distance, seg, pair, _) in enumerate(gaps[:NEAREST_GAPS]):
            pts = view.px(seg)
            shapes.append(("line", pts, {"fill": GAP, "width": 2 * w}))
            shapes += [("dot", p[None], {"fill": GAP, "r": 3 * w}) for p in pts]
            if n == 0:
                labels.append((gap_text(distance, pair.other), pts.mean(0), "lb", GAP))
        return shapes, labels

    def _agents(self, shapes: list, labels: list, k: int, w: int) -> None:
        """Every agent's box and heading chevron at step ``k``, the ring of the worst
        opponent, and the labels of the ego and the worst opponent."""
        view = self.view
        pose = self.pose[:, k]
        here = np.flatnonzero(np.isfinite(pose[:, 0]))
        if not here.size:
            return
        x, y, h = pose[here].T
        length, width = self.size[here].T
        c, s = np.cos(h)[:, None], np.sin(h)[:, None]
        corner = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float)
        along, across = corner[:, 0] * length[:, None] / 2, corner[:, 1] * width[:, None] / 2
        feet = view.px(
            np.stack((x[:, None] + c * along - s * across, y[:, None] + s * along + c * across), -1)
        )  # (n, 4, 2): each box's corners, as boxes() has them
        marks = view.px(chevrons(x, y, h, length, width))
        for j, a in enumerate(here):
            color = self.agent_colors[a]
            shapes.append(
                ("polygon", feet[j], {"fill": color, "outline": _darker(color), "width": w})
            )
            shapes.append(("line", marks[j], {"fill": WHITE, "width": w}))
        ids = [self.agents[a].id for a in here]
        if self.worst in ids:
            j = ids.index(self.worst)
            a = self.agents[here[j]]
            ring = worst_ring(x[j], y[j], h[j], a.length, a.width)
            shapes.append(("line", view.px(ring), {"fill": INK, "width": int(1.5 * w)}))
            name = agent_text(a.id, self.ev.ego, self.worst)
            labels.append((name, self._below(x[j], y[j], h[j], a), "mt", INK))
        if self.ev.ego in ids:
            j = ids.index(self.ev.ego)
            a = self.agents[here[j]]
            name = agent_text(a.id, self.ev.ego, self.worst)
            labels.append((name, self._below(x[j], y[j], h[j], a), "mt", self.ego_color))

    def _below(self, x: float, y: float, h: float, a: Agent) -> np.ndarray:
        """The pixel point just below a box on screen (labels never cover the box)."""
        p = self.view.px(np.array([x, y]))
        reach = (abs(np.sin(h)) * a.length + abs(np.cos(h)) * a.width) / 2
        return p + np.array([0.0, reach * self.view.scale + 6 * SUPER])

    def _label(self, d, xy, text: str, anchor: str, color: RGB, placed: list) -> None:
        """Text with a white halo, so it reads over lines; moved down, below the
        labels ``placed`` before it, while it would cover one of them."""
        s = max(int(round(2 * self.layout.unit)), 1)
        f = self.fonts["text"]
        x, y = xy
        for _ in range(4):
            box = d.textbbox((x, y), printable(text, f), font=f, anchor=anchor, stroke_width=s)
            hit = [b for b in placed if box[0] < b[2] and b[0] < box[2] and box[1] < b[3]
                   and b[1] < box[3]]  # fmt: skip
            if not hit:
                break
            y += max(b[3] for b in hit) - box[1] + 1
        placed.append(box)
        self._write(d, (x, y), text, "text", color, anchor, stroke_width=s, stroke_fill=WHITE)

    def _write(self, d, xy, text: str, key: str, fill: RGB, anchor: str = "la", **kw) -> None:
        f = self.fonts[key]
        d.text(xy, printable(text, f), fill=fill, font=f, anchor=anchor, **kw)

    def _fit(self, d, text: str, key: str, room: float) -> str:
        """``text`` cut with an ellipsis to fit ``room`` pixels."""
        f = self.fonts[key]
        if d.textlength(printable(text, f), font=f) <= room:
            return text
        while text and d.textlength(printable(text + "…", f), font=f) > room:
            text = text[:-1]
        return text.rstrip() + "…"

    def _cursor(self, d: ImageDraw.ImageDraw, k: int, t: float) -> None:
        """The strip's time cursor and the values at it; the time in the title band."""
        lay, u = self.layout, self.layout.unit
        px0, py0, px1, py1 = self.plot
        for plot in (self.plot, self.plot_ttc):
            if plot is not None:
                x = float(self._x(t, plot))
                d.line([x, plot[1], x, plot[3]], fill=INK, width=max(int(round(1.5 * u)), 1))
        parts = []
        for other, color, ts, v in self.series[: 2 if self.plot_ttc else 3]:
            hit = np.flatnonzero(np.abs(ts - self.ev.t[k]) < 1e-9)
            if hit.size:
                value = float(v[hit[0]])
                parts.append((f"{short_id(other)} {int_text(value)}", color))
        if self.plot_ttc is not None:
            other, color, ts, v = self.ttc_series[0]
            hit = np.flatnonzero(np.abs(ts - self.ev.t[k]) < 1e-9)
            if hit.size:
                value = float(v[hit[0]])
                text = f"{value:.2f} s" if np.isfinite(value) else "∞"
                at = (self.plot_ttc[2], lay.strip[1] + int(6 * u))
                self._write(d, at, text, "small", color, "ra")
        right, small = px1, self.fonts["small"]
        for text, color in reversed(parts):
            self._write(d, (right, lay.strip[1] + int(6 * u)), text, "small", color, "ra")
            right -= d.textlength(printable(text, small), font=small) + int(16 * u)
        self._write(d, (lay.width - int(14 * u), int(8 * u)), f"t = {t:.2f} s", "title", INK, "ra")


def _darker(rgb: RGB, amount: float = 0.3) -> RGB:
    return tuple(int(c * (1 - amount)) for c in rgb)  # type: ignore[return-value]


def _dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if t.size > 1 else 1.0


def _nice_step(raw: float) -> float:
    """The 1-2-5 step at or above ``raw``."""
    mag = 10 ** np.floor(np.log10(max(raw, 1e-9)))
    return float(next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw))


def _paint(d: ImageDraw.ImageDraw, shapes: list, origin: tuple[int, int]) -> None:
    """Draw ``shapes`` (kind, points (n, 2) px, style) with ``origin`` at (0, 0)."""
    off = np.asarray(origin, float)
    for kind, pts, style in shapes:
        xy = _flat(np.asarray(pts, float) - off)
        if kind == "line":
            d.line(xy, **style)
        elif kind == "polygon":
            d.polygon(xy, **style)
        else:  # a dot of radius r
            r = style["r"]
            d.ellipse([xy[0] - r, xy[1] - r, xy[0] + r, xy[1] + r], fill=style["fill"])

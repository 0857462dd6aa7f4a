"""Geometry that every view draws, whatever draws it (the viser scene, the rerun
recordings, the exported videos and replays): zone outlines, footprints,
heading chevrons, the ground grid and the map's lines, the zones, overlap
polygons and gaps of one time step with the gap's label, the ticks of the
arcsinh Int axis, and the floored log scale of Q's terms.

Plain numpy: no drawing library is imported here.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from .ids import short_id
from .palette import OPPONENTS, RGB
from .safety.zone import Array, Ellipse

OUTLINE_SAMPLES = 48
GRID_CELL, GRID_SECTION = 5.0, 25.0  # m between the ground grid's thin and its thick lines
GRID: RGB = (236, 236, 236)  # the grid's thin lines
GRID_MAJOR: RGB = (215, 215, 215)  # its thick ones
GROUND_GRID = {
    "cell_size": GRID_CELL,
    "section_size": GRID_SECTION,
    "cell_color": GRID,
    "section_color": GRID_MAJOR,
    "plane": "xy",
}
"""The ground grid's look as keyword arguments of viser's ``add_grid`` (the app's
scene and the HTML replay; the video frames draw the same lines)."""
NEAREST_GAPS = 5  # gap segments drawn: to the nearest opponents only (a busy scene has dozens)
RING_MARGIN = 1.2  # m the worst opponent's ring is longer and wider than its box
ZONE_GROUPS = (*(str(j) for j in range(len(OPPONENTS))), "overlap")
"""The keys of :attr:`StepZones.outlines`: each opponent colour's index in
``OPPONENTS``, and the overlapping zones (one line a colour in viser)."""
ASINH = 1.0  # Int axis: linear within +-1 (m or m^2), logarithmic beyond
INT_TICKS = (-200, -100, -50, -20, -10, -5, -2, -1, 0, 1, 2, 5, 10, 20, 50, 100, 200)
CAR_GRID = 7  # a box stood for by CAR_GRID x CAR_GRID points over it (labels keep off it)
TERM_FLOOR = 1e-3  # terms of Q below it (0 when a constraint holds) are drawn at log10 = -3


def log10_floored(values) -> np.ndarray:
    """log10 of Q or its terms for a log-scaled plot, floored at TERM_FLOOR."""
    return np.log10(np.maximum(np.asarray(values, float), TERM_FLOOR))


def outlines(zones: Ellipse, samples: int = OUTLINE_SAMPLES) -> Array:
    """Closed outlines (N, samples + 1, 2) of a flat batch of ellipses."""
    pts = zones.boundary(samples)
    return np.concatenate((pts, pts[:, :1]), axis=1)


def boxes(x: Array, y: Array, heading: Array, length: float, width: float) -> Array:
    """Closed footprint rectangles (N, 5, 2) of poses x, y (m), heading (rad), each (N,)."""
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * [length / 2, width / 2]
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    return np.stack(
        (
            x[:, None] + c * corners[:, 0] - s * corners[:, 1],
            y[:, None] + s * corners[:, 0] + c * corners[:, 1],
        ),
        axis=-1,
    )


def car_points(pose: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Points (N, CAR_GRID², 2) (m) covering the boxes at ``pose`` (N, 3) (x, y in m,
    heading in rad) of ``size`` (N, 2) (length, width in m), their edges included."""
    u = np.linspace(-0.5, 0.5, CAR_GRID)
    local = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)[None] * size[:, None, :]
    c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
    x = pose[:, 0:1] + c * local[..., 0] - s * local[..., 1]
    y = pose[:, 1:2] + s * local[..., 0] + c * local[..., 1]
    return np.stack((x, y), -1)


def edge_points(strips: list[np.ndarray], step: float) -> np.ndarray:
    """Points (n, 2) (m) along the polylines ``strips``, at most ``step`` (m) apart."""
    out = [np.zeros((0, 2))]
    for line in strips:
        d = np.diff(line, axis=0)
        k = max(1, int(np.ceil(float(np.hypot(*d.T).max(initial=0.0)) / step)))
        f = np.arange(k)[None, :, None] / k
        out.append((line[:-1, None, :] + f * d[:, None, :]).reshape(-1, 2))
        out.append(line[-1:])
    return np.concatenate(out)


def worst_ring(x: float, y: float, heading: float, length: float, width: float) -> Array:
    """The closed ring (5, 2) (m) around the worst opponent's box of ``length`` and
    ``width`` (m) at pose x, y (m), heading (rad): RING_MARGIN longer and wider."""
    pose = (np.array([v], float) for v in (x, y, heading))
    return boxes(*pose, length + RING_MARGIN, width + RING_MARGIN)[0]


def chevrons(x: Array, y: Array, heading: Array, length: Array, width: Array) -> Array:
    """Heading chevrons (N, 3, 2) drawn on footprints: a 'V' pointing ahead, its tip
    at the front edge, its arms a third of the width out, from a sixth of the
    length ahead of the centre. Every argument (N,) (lengths and widths in m)."""
    c, s = np.cos(heading), np.sin(heading)
    tip = np.stack((x + c * length / 2, y + s * length / 2), -1)
    back = np.stack((x + c * length / 6, y + s * length / 6), -1)
    side = np.stack((-s, c), -1) * (np.asarray(width) / 3)[..., None]
    return np.stack((back + side, tip, back - side), axis=-2)


def int_ticks(lo: float, hi: float, count: int = 7) -> tuple[tuple[float, ...], tuple[str, ...]]:
    """Unit-labelled ticks of the arcsinh Int axis in [lo, hi]: 0, and on each side the
    1-2-5 values from the outermost inwards, each at least 1/count of the axis from
    the ticks kept (so labels never overlap, and the largest magnitudes are named)."""
    pos = lambda v: float(np.arcsinh(v / ASINH))  # noqa: E731
    gap = (pos(hi) - pos(lo)) / count
    kept = [0.0] if lo <= 0 <= hi else []
    for side in (1, -1):
        last = None
        for v in sorted((c for c in INT_TICKS if c * side > 0 and lo <= c <= hi), key=abs)[::-1]:
            far = abs(pos(v)) >= gap and (last is None or abs(pos(v) - pos(last)) >= gap)
            if far:
                kept.append(float(v))
                last = v
    ticks = tuple(sorted(kept))
    names = tuple("0" if v == 0 else (f"{v:g} m²" if v > 0 else f"{v:g} m") for v in ticks)
    return ticks, tuple(n.replace("-", "−") for n in names)


UNIT_BOX = (
    np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]),
    np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    ),
)  # fmt: skip
"""A unit cube's vertices (8, 3) and triangles (12, 3): an agent's box, scaled."""


def heading_wxyz(heading) -> np.ndarray:
    """Quaternions (..., 4) of rotations by ``heading`` (rad) about the vertical."""
    h = np.asarray(heading, dtype=np.float64) / 2
    return np.stack((np.cos(h), np.zeros_like(h), np.zeros_like(h), np.sin(h)), axis=-1)


def linear_rgb(srgb: np.ndarray) -> np.ndarray:
    """sRGB colours (..., 3) 0-255 as the linear values viser's per-instance colours
    expect (it hands them to three.js as linear, which washes sRGB values out)."""
    c = np.asarray(srgb, float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(255 * lin).astype(np.uint8)


def segments(strips: list[np.ndarray], z: float) -> np.ndarray:
    """Polylines (K_i, 2) -> line segments (N, 2, 3) at height z (one degenerate
    segment at the origin when there is none: viser needs at least one)."""
    parts = [np.stack((s[:-1], s[1:]), axis=1) for s in strips if len(s) > 1]
    if not parts:
        return np.zeros((1, 2, 3))
    seg = np.concatenate(parts)
    return np.concatenate((seg, np.full(seg.shape[:2] + (1,), z)), axis=-1)


def fan_mesh(polys: list[np.ndarray], z: float) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of convex polygons (each (n >= 3, 2), m), each a fan of triangles
    from its first vertex, at height ``z`` (m): vertices (V, 3) float32 and faces
    (V - 2 len(polys), 3) uint32."""
    verts, faces, base = [], [], 0
    for poly in polys:
        n = len(poly)
        verts.append(np.concatenate((poly, np.full((n, 1), z)), axis=1))
        faces.append(
            np.stack((np.zeros(n - 2, int), np.arange(1, n - 1), np.arange(2, n)), 1) + base
        )
        base += n
    return np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32)


def dashes(xy: Array, on: float, off: float) -> list[Array]:
    """A polyline (K, 2) (m) cut into dashes: the pieces (each (k, 2), k >= 2)
    covering arc lengths [j (on + off), j (on + off) + on] for j = 0, 1, ...
    (``on`` and ``off`` in m, > 0), each following the line's bends."""
    xy = np.asarray(xy, float)
    if len(xy) < 2:
        return []
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    period = on + off
    starts = np.arange(0.0, s[-1], period)
    ends = np.minimum(starts + on, s[-1])
    out = []
    for a, b in zip(starts, ends, strict=True):
        if b - a <= 0:
            continue
        inside = np.flatnonzero((s > a) & (s < b))
        at = np.concatenate(([a], s[inside], [b]))
        out.append(np.stack((np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])), -1))
    return out


def map_strokes(m) -> list[tuple[Array, bool]]:
    """A scenario map's lines (each (K, 2), m) in the order a painter draws them,
    each with whether it is a lane's centreline (drawn thin and light): lane by
    lane its centreline and its boundaries, then the areas' outlines, closed.
    None without a map (``m`` None)."""
    if m is None:
        return []
    lanes = [
        (line, k == 0)
        for lane in m.lanes
        for k, line in enumerate((lane.centerline, lane.left, lane.right))
        if line is not None
    ]
    return lanes + [(np.concatenate((a, a[:1])), False) for a in m.areas]


def map_lines(m) -> tuple[list[Array], list[Array]]:
    """The lines of :func:`map_strokes` in two layers: the lanes' centrelines, and
    the lanes' boundaries with the areas' outlines."""
    strokes = map_strokes(m)
    return [s for s, centre in strokes if centre], [s for s, centre in strokes if not centre]


class Gap(NamedTuple):
    """The gap between the ego's zone and an apart one at a time step: D (m), the
    segment N_v-N_o between their closest points (2, 2) (m), the pair and the
    step's index in the pair's steps."""

    distance: float
    segment: Array
    pair: Any
    index: int


class StepZones(NamedTuple):
    """The other agents' zones at one time step, as every view draws them:
    outlines (each (S, 2), m) by :data:`ZONE_GROUPS` key (the opponent's colour,
    or red while it overlaps the ego's), the overlap polygons (each (n >= 3, 2)),
    the gaps nearest first, and the overlapping (pair, index)s."""

    outlines: dict[str, list[Array]]
    polygons: list[Array]
    gaps: list[Gap]
    overlapping: list[tuple[Any, int]]


def at_step(pairs: Sequence, k: int) -> Iterator[tuple[int, Any, int]]:
    """(n, pair, i) for each pair ``pairs[n]`` of an evaluation present at its
    time step ``k``, ``i`` the step's index in the pair's steps."""
    for n, pair in enumerate(pairs):
        hit = np.flatnonzero(pair.steps == k)
        if hit.size:
            yield n, pair, int(hit[0])


def gap_at(pair, i: int) -> Gap:
    """The gap of ``pair`` at its step index ``i`` (its zones apart there)."""
    r = pair.interaction
    return Gap(float(r.distance[i]), np.stack((r.n_v[i], r.n_o[i])), pair, i)


def step_zones(pairs: Sequence, k: int, colors: Mapping[str, RGB]) -> StepZones:
    """The zones of ``pairs`` (an evaluation's) at time step ``k``, each apart one
    in its opponent's colour of ``colors`` (the first of ``OPPONENTS`` if none)."""
    by_group: dict[str, list[Array]] = {}
    polygons, gaps, overlapping = [], [], []
    for _, pair, i in at_step(pairs, k):
        outline = outlines(pair.other_zone[i : i + 1])[0]
        if pair.overlap[i]:
            overlapping.append((pair, i))
            by_group.setdefault("overlap", []).append(outline)
            poly = pair.interaction.polygon(i)
            if len(poly) >= 3:
                polygons.append(poly)
        else:
            color = colors.get(pair.other, OPPONENTS[0])
            by_group.setdefault(str(OPPONENTS.index(color)), []).append(outline)
            gaps.append(gap_at(pair, i))
    gaps.sort(key=lambda g: g.distance)  # the nearest first; far ones only clutter
    return StepZones(by_group, polygons, gaps, overlapping)


def gap_text(distance: float, other: str, name: str = "D") -> str:
    """A gap segment's label: its length ``distance`` (m) named ``name``, and the
    other agent's short id."""
    return f"{name} = {distance:.2f} m ({short_id(other)})"


def agent_text(agent: str, ego: str, worst: str | None) -> str:
    """The label of the ego (``ego: id``, or ``ego`` when that is its id) or of the
    worst opponent (``worst: id``) in a scene."""
    if agent == ego:
        return "ego" if agent == "ego" else f"ego: {short_id(agent)}"
    return f"worst: {short_id(agent)}" if agent == worst else short_id(agent)


def int_text(v: float) -> str:
    """Int with its unit: an overlap in m², a gap (negative) in m (with a true minus)."""
    return (f"{v:.3g} m²" if v > 0 else f"{v:.3g} m").replace("-", "−")

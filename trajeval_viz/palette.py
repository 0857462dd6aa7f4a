"""Colours shared by the debugger's scene and plots and by the recordings (RGB 0-255).

One meaning per colour: the ego is blue, the optimized track purple, an overlap
red; every opponent keeps one colour of :data:`OPPONENTS` for a given scenario
and ego, whatever the parameters (see :func:`opponent_colors`).
"""

from __future__ import annotations

import numpy as np

from .evaluation import CANDIDATE as CANDIDATE_TYPE
from .evaluation import align
from .scenario import Scenario

RGB = tuple[int, int, int]

EGO: RGB = (37, 99, 235)
OPTIMIZED: RGB = (147, 51, 234)
OVERLAP: RGB = (220, 38, 38)
GAP: RGB = (100, 116, 139)  # slate grey: gap segments
CANDIDATE: RGB = (107, 114, 128)
MAP: RGB = (160, 160, 160)
# opponents: hues from orange to cyan only (reds, pinks, purples and blues mean the
# ego, the optimized track, an overlap, the exact gap or a first overlap), told apart
# by lightness as well as hue: every two at least 20 apart in CIEDE2000 (orange and
# gold were 15 apart, teal and cyan 18), and at least 20 from every fixed colour of the
# scene (tests/test_palette.py). The nearest opponents take the first, most distinct
# ones. Not colourblind-safe: eight hues between orange and cyan cannot be.
OPPONENTS: tuple[RGB, ...] = (
    (234, 138, 0),  # orange
    (40, 184, 192),  # cyan
    (56, 136, 0),  # green
    (104, 56, 24),  # brown
    (168, 160, 8),  # yellow
    (8, 96, 72),  # dark teal
    (16, 192, 128),  # mint
    (80, 80, 0),  # dark olive
)


def agent_color(agent, ego: str, colors: dict[str, RGB], ego_color: RGB = EGO) -> RGB:
    """The colour of ``agent`` (an :class:`~trajeval_viz.scenario.Agent`) in a scene
    of ``ego``: ``ego_color``, grey for a candidate track, else its colour of
    ``colors`` (:func:`opponent_colors`; the first opponent colour if it has none)."""
    if agent.id == ego:
        return ego_color
    if agent.type == CANDIDATE_TYPE:
        return CANDIDATE
    return colors.get(agent.id, OPPONENTS[0])


def hex_color(rgb: RGB) -> str:
    """'#rrggbb' for CSS and uPlot."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def tint(rgb: RGB, amount: float) -> RGB:
    """``rgb`` blended towards white by ``amount`` in [0, 1] (ghosts, faded tracks)."""
    return tuple(int(round(c + (255 - c) * amount)) for c in rgb)  # type: ignore[return-value]


def opponent_colors(scenario: Scenario, ego: str) -> dict[str, RGB]:
    """One colour per agent other than ``ego``, stable for this scenario and ego.

    Agents are ranked by their closest centre distance (m) to the ego over the
    ego's time steps (those never present come last, then by id) and take the
    palette in that order, so the nearest eight never share a colour. The rank
    depends on the recorded tracks only, so no parameter change recolours an
    opponent.
    """
    me = scenario.agent(ego)
    closest = {}
    for a in scenario.agents:
        if a.id == ego:
            continue
        steps, x, y, _, _ = align(a, me.t)
        d = np.hypot(x - me.x[steps], y - me.y[steps]) if steps.size else np.array([np.inf])
        closest[a.id] = float(d.min())
    ranked = sorted(closest, key=lambda i: (closest[i], i))
    return {i: OPPONENTS[k % len(OPPONENTS)] for k, i in enumerate(ranked)}


# plot families: jerks and the terms of Q (a comfort term has its jerk's colour)
J_LONG: RGB = (14, 116, 144)
J_LAT: RGB = (217, 119, 6)
BEST_Q: RGB = OPTIMIZED  # the best Q so far is the optimized track's
TERM_COLORS: dict[str, RGB] = {
    "time": EGO,
    "safety": OVERLAP,
    "comfort_long": J_LONG,
    "comfort_lat": J_LAT,
}
THRESHOLD: RGB = (120, 120, 120)

"""A generated, categorised set of ellipse pairs for the exactness tests.

Every category is built from the geometry alone (shifts along the reference
closest-point direction, scaled copies, shared centres), so the expected
classification is known without the library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from reference import reference_gap

import trajeval_viz as tv

# hypothesis: one ellipse as (cx, cy, rx, ry, theta), aspect ratios up to 40:1
ELLIPSES = st.builds(
    lambda cx, cy, rx, ratio, th: (cx, cy, rx, rx / ratio, th),
    st.floats(-15, 15),
    st.floats(-15, 15),
    st.floats(0.5, 40.0),
    st.floats(1.0, 40.0),
    st.floats(-math.pi, math.pi),
)

# the profile's example sequence (derandomized in the ci profile, tests/conftest.py,
# so that a failure reproduces on every run) at 3/4 of its budget: these tests run
# once per sample count
PINNED = settings(
    deadline=None,
    max_examples=max(20, settings.default.max_examples * 3 // 4),
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)

Params = tuple[float, float, float, float, float]


def _beside(
    first: Params, rx: float, ry: float, heading: float, along: float, across: float
) -> tuple[Params, Params]:
    """first and an ellipse (rx, ry, heading) centred at (along, across) in first's
    frame (m), heading relative to first's."""
    cx, cy, _, _, th = first
    c, s = math.cos(th), math.sin(th)
    return first, (cx + c * along - s * across, cy + s * along + c * across, rx, ry, th + heading)


def _side_by_side(first: Params, ratio: float, along: float, gap: float, flip: bool):
    """A parallel ellipse beside ``first`` across its minor axis, offset by ``along``
    (a fraction of the two major semi-axes) along it: separated by at least ``gap``."""
    rx, ry = first[2], first[2] / ratio
    across = (first[3] + ry + gap) * (-1 if flip else 1)
    return _beside(first, rx, ry, math.pi if flip else 0.0, along * (first[2] + rx), across)


def _end_to_end(first: Params, ratio: float, across: float, gap: float):
    """A parallel ellipse ahead of ``first`` on its major axis, offset across it by
    ``across`` (a fraction of the two minor semi-axes): separated by at least ``gap``."""
    rx = first[2] / ratio
    return _beside(first, rx, rx / 2, 0.0, first[2] + rx + gap, across * (first[3] + rx / 2))


def _small_beside_long(rx: float, ratio: float, heading: float, along: float, gap: float):
    """A small ellipse (any heading) beside a 40:1 one (40 m x 1 m), outside its strip."""
    long = (0.0, 0.0, 40.0, 1.0, 0.0)
    ry = rx / ratio
    return _beside(long, rx, ry, heading, along, 1.0 + max(rx, ry) + gap)


def _apart(pair: tuple[Params, Params], angle: float, spread: float):
    """The second ellipse moved to ``spread`` times the sum of the largest semi-axes
    from the first, in direction ``angle`` (separated or not: filter afterwards)."""
    (a, b), reach = pair, max(pair[0][2:4]) + max(pair[1][2:4])
    return a, (
        a[0] + spread * reach * math.cos(angle),
        a[1] + spread * reach * math.sin(angle),
        *b[2:],
    )


def _disjoint(pair: tuple[Params, Params]) -> bool:
    res = tv.interaction(tv.Ellipse(*pair[0]), tv.Ellipse(*pair[1]), method="exact")
    return not bool(res.overlap) and float(res.distance) > 1e-6


_FRACTION = st.floats(-1.5, 1.5)
_GAP = st.floats(1e-4, 5.0)

# separated pairs ((cx, cy, rx, ry, theta), (...)): random placements, long
# ellipses side by side and end to end, a small ellipse beside a 40:1 one
SEPARATED_PAIRS = st.one_of(
    st.builds(
        _apart, st.tuples(ELLIPSES, ELLIPSES), st.floats(-math.pi, math.pi), st.floats(0.3, 1.5)
    ).filter(_disjoint),
    st.builds(_side_by_side, ELLIPSES, st.floats(1.0, 40.0), _FRACTION, _GAP, st.booleans()),
    st.builds(_end_to_end, ELLIPSES, st.floats(0.5, 4.0), _FRACTION, _GAP),
    st.builds(
        _small_beside_long,
        st.floats(0.3, 2.0),
        st.floats(1.0, 3.0),
        st.floats(-math.pi, math.pi),
        st.floats(-45.0, 45.0),
        _GAP,
    ),
)


@dataclass(frozen=True)
class Case:
    name: str
    e1: tv.Ellipse
    e2: tv.Ellipse
    overlap: bool | None  # None: not known in advance (random placement)
    gap: float | None = None  # the known gap where the construction fixes it


def _random_ellipse(rng: np.random.Generator, max_ratio: float = 40.0) -> tv.Ellipse:
    ry = rng.uniform(0.5, 2.0)
    rx = ry * np.exp(rng.uniform(0.0, np.log(max_ratio)))
    return tv.Ellipse(
        rng.uniform(-10, 10), rng.uniform(-10, 10), rx, ry, rng.uniform(-np.pi, np.pi)
    )


def _shift(e: tv.Ellipse, v: np.ndarray) -> tv.Ellipse:
    return tv.Ellipse(float(e.cx) + v[0], float(e.cy) + v[1], e.rx, e.ry, e.theta)


def _at_gap(rng: np.random.Generator, gap: float) -> tuple[tv.Ellipse, tv.Ellipse]:
    """A pair whose boundary gap is exactly ``gap`` (negative: penetration depth).

    A disjoint pair is translated along its closest-point direction u: moving
    the second ellipse by -delta*u changes the distance by exactly delta.
    """
    e1 = _random_ellipse(rng)
    while True:
        e2 = _random_ellipse(rng)
        u = rng.normal(size=2)
        e2 = _shift(e2, 60 * u / np.linalg.norm(u))
        d, p1, p2 = reference_gap(e1, e2)
        if d > 1.0:
            break
    u = (p2 - p1) / np.linalg.norm(p2 - p1)
    return e1, _shift(e2, -(d - gap) * u)


def generate(seed: int = 7) -> list[Case]:
    rng = np.random.default_rng(seed)
    cases: list[Case] = []
    for k in range(12):
        e1, e2 = _random_ellipse(rng), _random_ellipse(rng)
        cases.append(Case(f"random-{k}", e1, e2, None))
    for k in range(6):
        e1, e2 = _at_gap(rng, rng.uniform(0.5, 5.0))
        cases.append(Case(f"separated-{k}", e1, e2, False, None))
    for gap in (1e-4, 3e-4, 1e-3, 1e-2, 1e-1):
        for k in range(3):
            e1, e2 = _at_gap(rng, gap)
            cases.append(Case(f"near-touching-{gap:g}-{k}", e1, e2, False, gap))
    for depth in (1e-3, 1e-2, 5e-2):
        for k in range(3):
            e1, e2 = _at_gap(rng, -depth)
            cases.append(Case(f"sliver-{depth:g}-{k}", e1, e2, True))
    for k in range(4):
        outer = _random_ellipse(rng, 10.0)
        f = rng.uniform(0.2, 0.6)
        inner = tv.Ellipse(
            float(outer.cx) + 0.2 * float(outer.ry) * rng.uniform(-1, 1),
            float(outer.cy) + 0.2 * float(outer.ry) * rng.uniform(-1, 1),
            f * float(outer.ry),
            f * float(outer.ry) * rng.uniform(0.3, 1.0),
            rng.uniform(-3, 3),
        )
        cases.append(Case(f"inside-{k}", inner, outer, True))
        cases.append(Case(f"contains-{k}", outer, inner, True))
    for k in range(4):
        e1, e2 = _random_ellipse(rng), _random_ellipse(rng)
        e2 = tv.Ellipse(e1.cx, e1.cy, e2.rx, e2.ry, e2.theta)
        cases.append(Case(f"coincident-centres-{k}", e1, e2, True))
    for k in range(3):
        e1 = _random_ellipse(rng)
        cases.append(
            Case(f"identical-{k}", e1, tv.Ellipse(e1.cx, e1.cy, e1.rx, e1.ry, e1.theta), True)
        )
    for k in range(3):  # the same ellipse rotated by pi: identical set, different parameters
        e1 = _random_ellipse(rng)
        cases.append(
            Case(
                f"identical-flipped-{k}",
                e1,
                tv.Ellipse(e1.cx, e1.cy, e1.rx, e1.ry, float(e1.theta) + np.pi),
                True,
            )
        )
    for k in range(4):  # homothetic pairs: same shape and heading (degenerate quartic form)
        e1 = _random_ellipse(rng)
        f = rng.uniform(0.5, 1.5)
        e2 = tv.Ellipse(
            float(e1.cx) + rng.uniform(-2, 2),
            float(e1.cy) + rng.uniform(-2, 2),
            f * float(e1.rx),
            f * float(e1.ry),
            e1.theta,
        )
        cases.append(Case(f"homothetic-{k}", e1, e2, None))
    for k in range(4):  # 40:1 crossing at all rotations
        e1 = tv.Ellipse(0.0, 0.0, 40.0, 1.0, rng.uniform(-np.pi, np.pi))
        e2 = tv.Ellipse(
            rng.uniform(-5, 5), rng.uniform(-5, 5), 40.0, 1.0, rng.uniform(-np.pi, np.pi)
        )
        cases.append(Case(f"aspect-40-{k}", e1, e2, None))
    return cases

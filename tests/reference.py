"""Independent references for the geometry tests (slow, high precision, per pair).

Nothing here uses the library's algorithms:

* area: the overlap is integrated as ``int L(x) dx``, the length of the common
  vertical chord of the two ellipses, with mpmath's tanh-sinh quadrature at 40
  digits between breakpoints found by a dense scan and refined by bisection;
* gap: the squared distance between parametrised boundary points is minimised
  on a 720 x 720 grid and polished by Newton's method in 40-digit arithmetic;
* the paper's sampled algorithm is transcribed loop by loop from its equations;
* the sampled polygon is also built by a full sort of the inside samples
  (:func:`argsort_polygon`), against which the library's merge is checked.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np

mp.mp.dps = 40


def _params(e) -> tuple[float, ...]:
    return tuple(float(np.asarray(getattr(e, f))) for f in ("cx", "cy", "rx", "ry", "theta"))


def _chord_quadratic(p, x):
    """Coefficients of the quadratic in y whose roots bound the vertical chord at x.
    p: (cx, cy, a, b, cos theta, sin theta)."""
    cx, cy, a, b, c, s = p
    dx = x - cx
    qa = s**2 / a**2 + c**2 / b**2
    qb = 2 * dx * c * s * (1 / a**2 - 1 / b**2)
    qc = dx**2 * (c**2 / a**2 + s**2 / b**2) - 1
    return qa, qb, qc, cy


def _chord(p, x):
    qa, qb, qc, cy = _chord_quadratic(p, x)
    disc = qb**2 - 4 * qa * qc
    if disc < 0:
        return None
    r = mp.sqrt(disc)
    return cy + (-qb - r) / (2 * qa), cy + (-qb + r) / (2 * qa)


def _x_extent(p):
    cx, _, a, b, c, s = p
    half = mp.sqrt((a * c) ** 2 + (b * s) ** 2)
    return cx - half, cx + half


def _mp_params(e):
    cx, cy, a, b, th = (mp.mpf(v) for v in _params(e))
    return cx, cy, a, b, mp.cos(th), mp.sin(th)


def reference_area(e1, e2, scan: int = 20000) -> float:
    """Overlap area (m^2) by quadrature of the common chord length."""
    p1, p2 = _mp_params(e1), _mp_params(e2)
    lo1, hi1 = _x_extent(p1)
    lo2, hi2 = _x_extent(p2)
    lo, hi = max(lo1, lo2), min(hi1, hi2)
    if lo >= hi:
        return 0.0

    def diffs(x):
        c1, c2 = _chord(p1, x), _chord(p2, x)
        if c1 is None or c2 is None:
            return None
        return (c1[1] - c2[1], c1[0] - c2[0], c1[1] - c2[0], c1[0] - c2[1])

    xs = [lo + (hi - lo) * k / scan for k in range(1, scan)]
    d = _diffs_float(_params(e1), _params(e2), np.array([float(x) for x in xs]))
    breaks = [lo, hi]
    for j in range(4):
        col = d[:, j]
        change = (
            np.isfinite(col[:-1]) & np.isfinite(col[1:]) & (np.sign(col[:-1]) != np.sign(col[1:]))
        )
        # a difference that is zero up to rounding all along (coincident arcs) has no breakpoint
        change &= np.maximum(np.abs(col[:-1]), np.abs(col[1:])) > 1e-9
        for k in np.flatnonzero(change):
            a, b = xs[k], xs[k + 1]
            fa = diffs(a)[j]
            for _ in range(120):  # bisection to ~36 digits
                m = (a + b) / 2
                fm = diffs(m)[j]
                if mp.sign(fm) == mp.sign(fa):
                    a, fa = m, fm
                else:
                    b = m
            breaks.append((a + b) / 2)
    breaks = sorted(breaks)

    def length(x):
        c1, c2 = _chord(p1, x), _chord(p2, x)
        if c1 is None or c2 is None:
            return mp.mpf(0)
        return max(mp.mpf(0), min(c1[1], c2[1]) - max(c1[0], c2[0]))

    return float(mp.quad(length, breaks))


def _diffs_float(p1, p2, x: np.ndarray) -> np.ndarray:
    """The four chord-end differences at many x in double precision (scan only), (K, 4)."""

    def chord(p):
        cx, cy, a, b, th = p
        c, s = math.cos(th), math.sin(th)
        dx = x - cx
        qa = s * s / a**2 + c * c / b**2
        qb = 2 * dx * c * s * (1 / a**2 - 1 / b**2)
        qc = dx * dx * (c * c / a**2 + s * s / b**2) - 1
        disc = qb * qb - 4 * qa * qc
        r = np.sqrt(np.where(disc >= 0, disc, np.nan))
        return cy + (-qb - r) / (2 * qa), cy + (-qb + r) / (2 * qa)

    (lo1, hi1), (lo2, hi2) = chord(p1), chord(p2)
    return np.stack((hi1 - hi2, lo1 - lo2, hi1 - lo2, lo1 - hi2), axis=-1)


def _point(p, t):
    cx, cy, a, b, th = p
    c, s = mp.cos(th), mp.sin(th)
    lx, ly = a * mp.cos(t), b * mp.sin(t)
    return cx + c * lx - s * ly, cy + s * lx + c * ly


def reference_gap(e1, e2, grid: int = 720) -> tuple[float, np.ndarray, np.ndarray]:
    """Boundary-to-boundary distance (m) of two disjoint ellipses and the closest points."""
    q1, q2 = _params(e1), _params(e2)
    t = np.linspace(0, 2 * np.pi, grid, endpoint=False)

    def pts(p):
        cx, cy, a, b, th = p
        lx, ly = a * np.cos(t), b * np.sin(t)
        return cx + np.cos(th) * lx - np.sin(th) * ly, cy + np.sin(th) * lx + np.cos(th) * ly

    x1, y1 = pts(q1)
    x2, y2 = pts(q2)
    d2 = (x1[:, None] - x2[None, :]) ** 2 + (y1[:, None] - y2[None, :]) ** 2
    i, j = np.unravel_index(np.argmin(d2), d2.shape)
    p1 = tuple(mp.mpf(v) for v in q1)
    p2 = tuple(mp.mpf(v) for v in q2)

    def sq(t1, t2):
        a, b = _point(p1, t1), _point(p2, t2)
        return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2

    def grad(t1, t2):
        return [mp.diff(lambda u: sq(u, t2), t1), mp.diff(lambda u: sq(t1, u), t2)]

    t1, t2 = mp.findroot(grad, (mp.mpf(t[i]), mp.mpf(t[j])))
    a, b = _point(p1, t1), _point(p2, t2)
    dist = mp.sqrt(sq(t1, t2))
    return float(dist), np.array([float(a[0]), float(a[1])]), np.array([float(b[0]), float(b[1])])


# --- the paper's sampled algorithm, transcribed loop by loop -----------------


def _samples(p, n):
    cx, cy, a, b, th = p
    out = []
    for k in range(n):
        phi = 2 * math.pi * k / n
        lx, ly = a * math.cos(phi), b * math.sin(phi)
        out.append(
            (cx + math.cos(th) * lx - math.sin(th) * ly, cy + math.sin(th) * lx + math.cos(th) * ly)
        )
    return out


def _inside(p, q):
    cx, cy, a, b, th = p
    dx, dy = q[0] - cx, q[1] - cy
    u = (math.cos(th) * dx + math.sin(th) * dy) / a
    v = (-math.sin(th) * dx + math.cos(th) * dy) / b
    return u * u + v * v <= 1.0


def paper_polygon(e1, e2, n: int) -> list[tuple[float, float]]:
    """The inside samples (ego's inside the opponent, then the opponent's inside
    the ego) sorted by angle around their centroid, as the paper's area uses them."""
    pv, po = _params(e1), _params(e2)
    sv, so = _samples(pv, n), _samples(po, n)
    return _sorted_around_centroid(
        [q for q in sv if _inside(po, q)] + [q for q in so if _inside(pv, q)]
    )


def _sorted_around_centroid(pts):
    if not pts:
        return []
    gx = sum(q[0] for q in pts) / len(pts)
    gy = sum(q[1] for q in pts) / len(pts)
    return sorted(pts, key=lambda q: math.atan2(q[1] - gy, q[0] - gx))


def argsort_polygon(pts: np.ndarray, inside: np.ndarray):
    """The sampled polygon by a full sort: the masked points of each row of pts
    (H, K, 2), inside (H, K), sorted by atan2 around their centroid, and the
    shoelace area. Returns the area (H,), the vertices (H, k, 2) (NaN-padded,
    k the largest count) and the count (H,)."""
    count = inside.sum(axis=1)
    weights = inside / np.maximum(count, 1)[:, None]
    gx = np.sum(weights * pts[..., 0], axis=1, keepdims=True)
    gy = np.sum(weights * pts[..., 1], axis=1, keepdims=True)
    x, y = pts[..., 0] - gx, pts[..., 1] - gy
    order = np.argsort(np.where(inside, np.arctan2(y, x), np.inf), axis=1)[:, : max(count.max(), 1)]
    x, y = np.take_along_axis(x, order, 1), np.take_along_axis(y, order, 1)
    valid = np.arange(x.shape[1])[None, :] < count[:, None]
    last = np.arange(x.shape[1])[None, :] == (count - 1)[:, None]
    x1 = np.where(last, x[:, :1], np.roll(x, -1, axis=1))
    y1 = np.where(last, y[:, :1], np.roll(y, -1, axis=1))
    area = 0.5 * np.sum(np.where(valid, x * y1 - x1 * y, 0.0), axis=1)
    return area, np.where(valid[..., None], np.stack((x + gx, y + gy), -1), np.nan), count


def paper_transcription(e1, e2, n: int, literal: bool) -> tuple[bool, float, float]:
    """(overlap, A, D) of one pair, written as plainly as the equations."""
    pv, po = _params(e1), _params(e2)
    sv, so = _samples(pv, n), _samples(po, n)
    opp_in = [q for q in so if _inside(pv, q)]
    ego_in = [q for q in sv if _inside(po, q)]
    overlap = len(opp_in) > 0
    if not literal:
        overlap = overlap or len(ego_in) > 0 or _inside(po, pv[:2]) or _inside(pv, po[:2])
    if overlap:
        pts = _sorted_around_centroid(ego_in + opp_in)
        if len(pts) < 3:
            return True, 0.0, 0.0
        gx = sum(q[0] for q in pts) / len(pts)
        gy = sum(q[1] for q in pts) / len(pts)
        s = 0.0
        for k in range(len(pts)):
            x0, y0 = pts[k][0] - gx, pts[k][1] - gy
            x1, y1 = pts[(k + 1) % len(pts)][0] - gx, pts[(k + 1) % len(pts)][1] - gy
            s += x0 * y1 - x1 * y0
        return True, 0.5 * s, 0.0
    n_v = _nearest_projection(pv, so)[0]
    n_o = _nearest_projection(po, sv)[0]
    return False, 0.0, math.hypot(n_v[0] - n_o[0], n_v[1] - n_o[1])


def paper_gap_alternatives(e1, e2, n: int, rel: float = 1e-9) -> list[float]:
    """Every D the published equations allow when an argmin is tied up to ``rel``
    (mirror-symmetric pairs): one value per choice of k-bar* and k*."""
    pv, po = _params(e1), _params(e2)
    sv, so = _samples(pv, n), _samples(po, n)
    return [
        math.hypot(a[0] - b[0], a[1] - b[1])
        for a in _nearest_projection(pv, so, rel)
        for b in _nearest_projection(po, sv, rel)
    ]


def _unit_frame(p, q):
    """Delta-tilde: the point q in the frame where ellipse p is the unit circle."""
    cx, cy, a, b, th = p
    dx, dy = q[0] - cx, q[1] - cy
    return (
        (math.cos(th) * dx + math.sin(th) * dy) / a,
        (-math.sin(th) * dx + math.cos(th) * dy) / b,
    )


def _radial_projection(p, q):
    """P_zeta(q): from the centre of ellipse p along the ray through q onto its
    boundary, c + R(theta) diag(a, b) Delta-tilde / |Delta-tilde|; None at the centre."""
    cx, cy, a, b, th = p
    d1, d2 = _unit_frame(p, q)
    norm = math.sqrt(d1 * d1 + d2 * d2)
    if norm == 0.0:
        return None
    w1, w2 = a * d1 / norm, b * d2 / norm
    return cx + math.cos(th) * w1 - math.sin(th) * w2, cy + math.sin(th) * w1 + math.cos(th) * w2


def _nearest_projection(p, samples, rel: float = 0.0):
    """P_zeta(m*) for m* = argmin over the samples m of |P_zeta(m) - m|^2 (the first
    minimum), followed by the projections of every sample within ``rel`` of it."""
    scored = []
    for m in samples:
        proj = _radial_projection(p, m)
        if proj is not None:
            scored.append(((proj[0] - m[0]) ** 2 + (proj[1] - m[1]) ** 2, proj))
    best_cost, best = scored[0]
    for cost, proj in scored:
        if cost < best_cost:
            best_cost, best = cost, proj
    return [best] + [q for c, q in scored if q is not best and c <= best_cost * (1 + rel)]

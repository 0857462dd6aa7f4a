"""trajeval_viz/palette.py: the opponents' colours told apart from each other and from
every fixed colour of the scene by a perceptual colour difference (CIEDE2000, checked
here against Sharma, Wu and Dalal's published pairs), and each explained in the
scene's legend."""

import itertools

import numpy as np
import pytest

from trajeval_viz.palette import (
    CANDIDATE,
    EGO,
    GAP,
    OPPONENTS,
    OPTIMIZED,
    OVERLAP,
    hex_color,
    tint,
)

DISTINCT = 20.0  # CIEDE2000: two colours a glance tells apart on thin lines and small boxes


def lab(rgb) -> np.ndarray:
    """CIE L*a*b* (D65) of sRGB colours (..., 3) 0-255."""
    c = np.asarray(rgb, float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    m = np.array(
        [
            [0.4124564, 0.3575761, 0.1804375],
            [0.2126729, 0.7151522, 0.0721750],
            [0.0193339, 0.1191920, 0.9503041],
        ]
    )
    xyz = lin @ m.T / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    x, y, z = f[..., 0], f[..., 1], f[..., 2]
    return np.stack((116 * y - 16, 500 * (x - y), 200 * (y - z)), -1)


def ciede2000(lab1, lab2) -> float:
    """The CIEDE2000 colour difference of two L*a*b* colours (Sharma et al. 2005)."""
    (l1, a1, b1), (l2, a2, b2) = (np.asarray(v, float) for v in (lab1, lab2))
    c_bar = (np.hypot(a1, b1) + np.hypot(a2, b2)) / 2
    g = 0.5 * (1 - np.sqrt(c_bar**7 / (c_bar**7 + 25.0**7)))
    a1, a2 = (1 + g) * a1, (1 + g) * a2
    c1, c2 = np.hypot(a1, b1), np.hypot(a2, b2)
    h1, h2 = np.degrees(np.arctan2(b1, a1)) % 360, np.degrees(np.arctan2(b2, a2)) % 360
    dh = h2 - h1
    dh = 0.0 if c1 * c2 == 0 else dh - 360 if dh > 180 else dh + 360 if dh < -180 else dh
    d_l, d_c, d_h = l2 - l1, c2 - c1, 2 * np.sqrt(c1 * c2) * np.sin(np.radians(dh / 2))
    l_bar, c_bar = (l1 + l2) / 2, (c1 + c2) / 2
    if c1 * c2 == 0:
        h_bar = h1 + h2
    elif abs(h1 - h2) <= 180:
        h_bar = (h1 + h2) / 2
    else:
        h_bar = (h1 + h2 + 360) / 2 if h1 + h2 < 360 else (h1 + h2 - 360) / 2
    t = (
        1
        - 0.17 * np.cos(np.radians(h_bar - 30))
        + 0.24 * np.cos(np.radians(2 * h_bar))
        + 0.32 * np.cos(np.radians(3 * h_bar + 6))
        - 0.20 * np.cos(np.radians(4 * h_bar - 63))
    )
    s_l = 1 + 0.015 * (l_bar - 50) ** 2 / np.sqrt(20 + (l_bar - 50) ** 2)
    s_c, s_h = 1 + 0.045 * c_bar, 1 + 0.015 * c_bar * t
    r_t = (
        -np.sin(np.radians(60 * np.exp(-(((h_bar - 275) / 25) ** 2))))
        * 2
        * np.sqrt(c_bar**7 / (c_bar**7 + 25.0**7))
    )
    terms = (d_l / s_l) ** 2 + (d_c / s_c) ** 2 + (d_h / s_h) ** 2
    return float(np.sqrt(terms + r_t * (d_c / s_c) * (d_h / s_h)))


@pytest.mark.parametrize(
    "one, two, expected",  # Sharma, Wu, Dalal (2005), table 1: pairs 1, 7, 17, 25, 34
    [
        ((50.0, 2.6772, -79.7751), (50.0, 0.0, -82.7485), 2.0425),
        ((50.0, 0.0, 0.0), (50.0, -1.0, 2.0), 2.3669),
        ((50.0, 2.5, 0.0), (73.0, 25.0, -18.0), 27.1492),
        ((60.2574, -34.0099, 36.2677), (60.4626, -34.1751, 39.4387), 1.2644),
        ((2.0776, 0.0795, -1.1350), (0.9033, -0.0636, -0.5514), 0.9082),
    ],
)
def test_ciede2000_gives_the_published_differences(one, two, expected):
    assert ciede2000(one, two) == pytest.approx(expected, abs=1e-4)
    assert ciede2000(two, one) == pytest.approx(expected, abs=1e-4)


def _fixed() -> dict[str, tuple[int, int, int]]:
    """Every colour of the scene that is not an opponent's, by what it means."""
    from trajeval_viz_app.scene import (
        EXACT_GAP,
        FIRST_OVERLAP,
        GHOST_TINT,
        LEADER,
        PREDICTION_ERROR,
        WORST_RING,
    )

    return {
        "ego": EGO,
        "optimized": OPTIMIZED,
        "overlap": OVERLAP,
        "overlap area": tint(OVERLAP, 0.4),
        "gap": GAP,
        "exact gap": EXACT_GAP,
        "candidate": CANDIDATE,
        "first overlap": FIRST_OVERLAP,
        "worst ring": WORST_RING,
        "leader": LEADER,
        "prediction error": PREDICTION_ERROR,
        "track not shown": tint(EGO, GHOST_TINT),
    }


def test_every_two_opponent_colours_are_told_apart():
    """Orange and gold were 15.2 apart, teal and cyan 18.1: one ScenarioNet legend
    could not be read."""
    close = [
        (hex_color(a), hex_color(b), round(d, 1))
        for a, b in itertools.combinations(OPPONENTS, 2)
        if (d := ciede2000(lab(a), lab(b))) < DISTINCT
    ]
    assert not close


def test_no_opponent_colour_reads_as_a_fixed_one():
    close = [
        (hex_color(o), name, round(d, 1))
        for o in OPPONENTS
        for name, c in _fixed().items()
        if (d := ciede2000(lab(o), lab(c))) < DISTINCT
    ]
    assert not close


def test_the_legend_explains_every_colour_of_the_scene():
    from trajeval_viz_app.panels.scenario import scene_legend

    legend = scene_legend()
    missing = [hex_color(c) for c in OPPONENTS if hex_color(c) not in legend]
    unnamed = ("candidate", "leader")  # grey tracks named in Compare; a label's line to its thing
    missing += [n for n, c in _fixed().items() if hex_color(c) not in legend and n not in unnamed]
    assert not missing

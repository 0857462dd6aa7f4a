"""trajeval_viz/drawing.py: the dashes of a dashed line against their closed form, the
floored log scale, the fan mesh of convex polygons."""

import numpy as np
import pytest

from trajeval_viz.drawing import dashes, log10_floored


def _length(piece: np.ndarray) -> float:
    return float(np.hypot(*np.diff(piece, axis=0).T).sum())


@pytest.mark.parametrize("total", [0.5, 2.0, 7.3, 10.0, 33.33])
def test_dashes_of_a_straight_line_cover_on_of_every_period(total):
    on, off = 2.0, 1.5
    xy = np.array([[0.0, 0.0], [total * 0.6, total * 0.8]])
    pieces = dashes(xy, on, off)
    full, rest = divmod(total, on + off)
    expected = full * on + min(rest, on)
    assert sum(_length(p) for p in pieces) == pytest.approx(expected)
    starts = [float(np.hypot(*p[0])) for p in pieces]
    np.testing.assert_allclose(starts, np.arange(len(pieces)) * (on + off), atol=1e-9)


def test_a_dash_follows_the_bend_of_the_line():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 5.0]])  # 6 m with a right angle at 1 m
    first = dashes(xy, 2.0, 1.0)[0]
    assert _length(first) == pytest.approx(2.0)
    np.testing.assert_allclose(first, [[0, 0], [1, 0], [1, 1]], atol=1e-12)
    assert dashes(xy[:1], 2.0, 1.0) == []


def test_the_fan_mesh_of_convex_polygons_covers_each_once():
    from trajeval_viz.drawing import fan_mesh

    def area(p):  # shoelace
        x, y = p[:, 0], p[:, 1]
        return abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2

    angles = np.sort(np.random.default_rng(3).uniform(0, 2 * np.pi, 11))
    polys = [
        np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]),
        np.stack((5 + 3 * np.cos(angles), -1 + 2 * np.sin(angles)), -1),  # in an ellipse
    ]
    vertices, faces = fan_mesh(polys, 0.25)
    assert vertices.shape == (14, 3) and vertices.dtype == np.float32
    assert faces.shape == (1 + 9, 3) and faces.dtype == np.uint32
    assert np.all(vertices[:, 2] == np.float32(0.25))
    a, b, c = (vertices[faces[:, i], :2].astype(float) for i in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert np.all(cross > 0)  # counter-clockwise: no triangle folds over another
    assert abs(cross[:1]).sum() / 2 == pytest.approx(area(polys[0]))
    assert abs(cross[1:]).sum() / 2 == pytest.approx(area(polys[1]), rel=1e-6)


def test_log10_floored_by_hand():
    got = log10_floored([1e3, 1.0, 0.01, 1e-3, 1e-5, 0.0])
    np.testing.assert_allclose(got, [3.0, 0.0, -2.0, -3.0, -3.0, -3.0], rtol=0, atol=1e-15)


def test_the_zones_of_a_step_are_grouped_and_the_gaps_nearest_first():
    import trajeval_viz as tv
    from trajeval_viz.drawing import ZONE_GROUPS, gap_text, step_zones
    from trajeval_viz.palette import OPPONENTS, opponent_colors

    sc = tv.load_scenario("intersection_yield")
    ev = tv.evaluate(sc)
    colors = opponent_colors(sc, ev.ego)
    worst = ev.worst
    k = int(worst.steps[np.argmax(worst.int)])  # the zones overlap there
    zones = step_zones(ev.pairs, k, colors)
    assert set(zones.outlines) <= set(ZONE_GROUPS)
    assert [p for p, _ in zones.overlapping] == [worst]
    assert len(zones.outlines["overlap"]) == 1 and len(zones.polygons) == 1
    apart = step_zones(ev.pairs, 0, colors)
    assert not apart.overlapping and not apart.polygons
    assert [g.distance for g in apart.gaps] == sorted(g.distance for g in apart.gaps)
    gap = apart.gaps[0]
    key = str(OPPONENTS.index(colors[gap.pair.other]))
    assert len(apart.outlines[key]) >= 1
    assert gap.distance == pytest.approx(np.hypot(*np.diff(gap.segment, axis=0)[0]), rel=1e-6)
    assert gap_text(1.234, "opponent") == "D = 1.23 m (opponent)"


def test_map_lines_are_the_centrelines_then_the_bounds_and_closed_areas():
    from types import SimpleNamespace

    from trajeval_viz.drawing import map_lines

    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    lane = SimpleNamespace(centerline=line, left=line + 2, right=None)
    area = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    centres, bounds = map_lines(SimpleNamespace(lanes=[lane], areas=[area]))
    assert len(centres) == 1 and centres[0] is line
    assert len(bounds) == 2 and bounds[0] is lane.left
    np.testing.assert_array_equal(bounds[1], np.vstack((area, area[:1])))
    assert map_lines(None) == ([], [])

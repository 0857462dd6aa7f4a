"""CommonRoad occupancy sets: read per step as boxes; irregular shapes reported."""

import numpy as np
import pytest
from shared_data import SHARED

import trajeval_viz as tv
from trajeval_viz.evaluation import footprint
from trajeval_viz.scenario.commonroad import BOX_COVER, min_area_box

COMMONROAD = SHARED / "commonroad"
URBAN = COMMONROAD / "ZAM_Urban-7_1_S-2.xml"
needs_urban = pytest.mark.shared_data(URBAN, "CommonRoad reference files")


@needs_urban
def test_zam_urban_obstacle_99_is_read_at_each_of_its_30_steps(capsys):
    sc = tv.load_scenario(URBAN)
    a = sc.agent("99")
    np.testing.assert_allclose(a.t, 0.25 * np.arange(31))
    # the initial state: its own position, shape and velocity
    assert (a.x[0], a.y[0], a.speed[0]) == (54.3, 3.5, 13.89)
    np.testing.assert_allclose(a.sizes[0], [4.5, 2.0])
    assert (a.length, a.width) == (4.5, 2.0)
    # step 1: the hexagon from (52.1, 2.36) to (60, 4.64), its box 7.9 x 2.28 m
    assert a.x[1] == pytest.approx(56.05) and a.y[1] == pytest.approx(3.5)
    np.testing.assert_allclose(a.sizes[1], [7.9, 2.28])
    assert a.heading[1] == pytest.approx(0.0)
    # the last steps: the set spans both lanes (7 m) over 59.8 m
    np.testing.assert_allclose(a.sizes[-1], [59.8, 7.0])
    assert "dynamicObstacle 99: an occupancy set of 30 shapes, read per time step" in sc.description
    assert "too irregular" not in sc.description and capsys.readouterr().err == ""
    # Int(t) at every step of the ego (100, 31 states), with the zones of each step's box
    ev = tv.evaluate(sc)
    pair = ev.pair("99")
    assert pair.t.size == 31
    p = ev.params
    np.testing.assert_allclose(
        pair.other_zone.rx, a.sizes[:, 0] / 2 + p.ttc_th * np.interp(pair.t, a.t, a.speed)
    )
    np.testing.assert_allclose(pair.other_zone.ry, a.sizes[:, 1] / 2 + p.d_safe)
    from trajeval_viz.decision import decision

    assert not decision(ev).sentence().startswith("No crossing path")


@pytest.mark.shared_data(COMMONROAD / "test_reading_obstacles.xml", "CommonRoad reference files")
def test_an_occupancy_at_the_initial_time_keeps_the_initial_state():
    sc = tv.load_scenario(COMMONROAD / "test_reading_obstacles.xml")
    a = sc.agent("1")  # occupancies at steps 0 (dropped), 1 (circle), 2 (unit square), 3
    np.testing.assert_allclose(a.t, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(a.x, [0.0, 0.0, 0.5, 0.0])
    np.testing.assert_allclose(a.sizes, [[4.3, 8.9], [4, 4], [1, 1], [4, 4]])
    assert "(1 at or before the initial state's time: that state kept)" in sc.description


def test_min_area_box_against_every_direction():
    rng = np.random.default_rng(4)
    for _ in range(30):
        pts = rng.normal(size=(rng.integers(3, 40), 2)) * rng.uniform(0.2, 5, 2)
        cx, cy, axis, ln, wd = min_area_box(pts)
        angles = np.linspace(0, np.pi, 20001)
        u = pts[:, :1] * np.cos(angles) + pts[:, 1:] * np.sin(angles)
        v = -pts[:, :1] * np.sin(angles) + pts[:, 1:] * np.cos(angles)
        brute = np.min(np.ptp(u, axis=0) * np.ptp(v, axis=0))
        assert ln * wd <= brute + 1e-9 and ln * wd == pytest.approx(brute, rel=1e-3)
        # it contains every point
        c, s = np.cos(axis), np.sin(axis)
        du = (pts[:, 0] - cx) * c + (pts[:, 1] - cy) * s
        dv = -(pts[:, 0] - cx) * s + (pts[:, 1] - cy) * c
        assert np.all(np.abs(du) <= ln / 2 + 1e-9) and np.all(np.abs(dv) <= wd / 2 + 1e-9)
    # a rotated rectangle's corners: itself
    h = 0.7
    u, v = np.array([np.cos(h), np.sin(h)]), np.array([-np.sin(h), np.cos(h)])
    corners = np.array([3 * a * u + 1 * b * v for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    cx, cy, axis, ln, wd = min_area_box(corners + [10, 20])
    assert (cx, cy) == pytest.approx((10, 20)) and sorted((ln, wd)) == pytest.approx([2, 6])


def _polygon(points):
    pts = "".join(f"<point><x>{x}</x><y>{y}</y></point>" for x, y in points)
    return f"<polygon>{pts}</polygon>"


def _xml(shapes):
    """A 2020a file: ego 1 drives east; obstacle 7 is given by occupancies ``shapes``."""

    def state(tag, k, x):
        return (
            f"<{tag}><position><point><x>{x}</x><y>0</y></point></position>"
            f"<orientation><exact>0</exact></orientation><time><exact>{k}</exact></time>"
            f"<velocity><exact>10</exact></velocity></{tag}>"
        )

    ego = "".join(state("state", k, k) for k in range(1, 6))
    occ = "".join(
        f"<occupancy><shape>{shape}</shape><time><exact>{k + 1}</exact></time></occupancy>"
        for k, shape in enumerate(shapes)
    )
    rect = "<shape><rectangle><length>4</length><width>2</width></rectangle></shape>"
    return (
        '<commonRoad timeStepSize="0.1" commonRoadVersion="2020a" benchmarkID="OCC">'
        f'<dynamicObstacle id="1"><type>car</type>{rect}{state("initialState", 0, 0)}'
        f"<trajectory>{ego}</trajectory></dynamicObstacle>"
        f'<dynamicObstacle id="7"><type>car</type>{rect}'
        "<initialState><position><point><x>20</x><y>0</y></point></position>"
        "<orientation><exact>0</exact></orientation><time><exact>0</exact></time>"
        f"</initialState><occupancySet>{occ}</occupancySet></dynamicObstacle></commonRoad>"
    )


def test_shapes_too_irregular_for_a_box_are_named_in_the_description_and_on_stderr(
    tmp_path, capsys
):
    box = _polygon([(18, -1), (22, -1), (22, 1), (18, 1)])
    ell = _polygon([(19, -1), (27, -1), (27, 1), (21, 1), (21, 7), (19, 7)])  # an L: 28 of 64 m²
    wedge = _polygon([(20, 0), (24, 0), (20, 3)])  # a right triangle: half its 4 x 3 m box
    f = tmp_path / "occ.xml"
    f.write_text(_xml([box, ell, box, wedge]))
    sc = tv.load_scenario(f)
    a = sc.agent("7")
    assert a.t.size == 5 and sc.ego == "1"
    np.testing.assert_allclose(a.sizes[1], [4, 2])
    err = capsys.readouterr().err
    for text in (sc.description, err):
        assert "dynamicObstacle 7" in text
        assert "2 of the shapes are too irregular for a box" in text
        assert f"covering less than {BOX_COVER:.0%} of it" in text
        assert "time steps 2, 4" in text
    assert err.startswith(f"trajeval-viz: warning: {f}: dynamicObstacle 7: ")
    assert "the least covering 44% (occupancy[1])" in sc.description  # the L: 28 / 64
    # a regular set: described, not warned about
    g = tmp_path / "fine.xml"
    g.write_text(_xml([box, box, box]))
    fine = tv.load_scenario(g)
    assert "dynamicObstacle 7: an occupancy set of 3 shapes" in fine.description
    assert "irregular" not in fine.description and capsys.readouterr().err == ""


def test_the_box_axis_is_the_one_nearer_the_previous_heading(tmp_path):
    # boxes wider across (6 m) than along (2 m): the heading stays 0 (east), length 2 m
    wide = _polygon([(19, -3), (21, -3), (21, 3), (19, 3)])
    f = tmp_path / "wide.xml"
    f.write_text(_xml([wide, wide]))
    a = tv.load_scenario(f).agent("7")
    np.testing.assert_allclose(a.heading[1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(a.sizes[1:], [[2, 6], [2, 6]])


def test_footprint_interpolates_the_sizes_and_yields_to_the_parameters(tmp_path):
    f = tmp_path / "grow.xml"
    grow = [
        _polygon([(20 - k, -1 - k / 2), (20 + k, -1 - k / 2), (20 + k, 1), (20 - k, 1)])
        for k in (1, 2, 3)
    ]
    f.write_text(_xml(grow))
    a = tv.load_scenario(f).agent("7")
    length, width = footprint(a, np.array([0.05, 0.2]), tv.Params())
    np.testing.assert_allclose(length, [(4 + 2) / 2, 4])
    np.testing.assert_allclose(width, [(2 + 2.5) / 2, 3])
    length, width = footprint(a, np.array([0.05, 0.2]), tv.Params(length=5.0))
    np.testing.assert_allclose(length, [5, 5])
    np.testing.assert_allclose(width, [(2 + 2.5) / 2, 3])

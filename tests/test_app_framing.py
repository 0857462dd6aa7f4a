"""app/camera.py and the scene's labels as the debugger opens: it frames the action at
the worst moment (the ego's and the worst opponent's boxes, the overlap area or the
gap between their zones), not the whole zones, which stretch TTC_th v ahead; each
label sits near what it names, on no box it does not name and, where there is
room, on no zone's edge."""

from types import SimpleNamespace

import numpy as np
import pytest
from labels import placed
from shared_data import AV2_SCENARIO, SHARED, WAYMO, needs_av2, needs_waymo

from trajeval_viz.drawing import boxes, car_points, edge_points, outlines
from trajeval_viz.evaluation import align

TUTORIAL = SHARED / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"
DEU_GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"
SCENARIONET = SHARED / "scenarionet" / "sd_waymo_v1.2_eb4b91b10ca94ff2.pkl"
CANVASES = {"1400x900": (540 / 882, 882), "1920x1080": (1072 / 1080, 1080)}  # aspect, px


def framed(app, aspect: float, height: int):
    """The ground box (lo, hi) a client of the scene canvas's ``aspect`` and
    ``height`` (px) sees once the app framed the action at the worst moment."""
    from trajeval_viz_app.camera import visible_box

    cam = SimpleNamespace(
        aspect=aspect,
        fov=1.309,
        position=(0.0, 0.0, 1.0),
        look_at=(0.0, 0.0, 0.0),
        up_direction=(0.0, 1.0, 0.0),
        image_height=height,
    )
    client = SimpleNamespace(camera=cam, client_id=-1)
    app.server.get_clients = lambda: {-1: client}
    app.frame_action(client, app.s.evaluation.worst.t_max_int)
    return visible_box(cam)


def action(app) -> tuple[np.ndarray, np.ndarray]:
    """The corners of the ego's and the worst opponent's boxes at the worst moment,
    and the overlap area or the gap segment between their zones there."""
    s = app.s
    worst = s.evaluation.worst
    t = worst.t_max_int
    cars = []
    for agent in (s.shown_scenario().agent(a) for a in (s.ego, worst.other)):
        _, x, y, h, _ = align(agent, np.array([t]))
        cars.append(boxes(x, y, h, agent.length, agent.width)[0])
    i = int(np.argmin(np.abs(s.evaluation.t[worst.steps] - t)))
    r = worst.interaction
    between = r.polygon(i) if worst.overlap[i] else np.stack((r.n_v[i], r.n_o[i]))
    return np.concatenate(cars), np.asarray(between).reshape(-1, 2)


def inside(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    return bool((points >= lo).all() and (points <= hi).all())


@pytest.mark.parametrize("canvas", CANVASES)
@pytest.mark.parametrize(
    "path",
    [
        pytest.param(TUTORIAL, marks=pytest.mark.shared_data(TUTORIAL, "CommonRoad sample")),
        pytest.param(DEU_GAR, marks=pytest.mark.shared_data(DEU_GAR, "CommonRoad sample")),
    ],
)
def test_the_cars_fill_the_canvas_not_their_long_zones(open_app, path, canvas):
    """ZAM_Tutorial and DEU_Gar: zones stretched by TTC_th v (60 m on DEU_Gar) were
    framed whole, and the two cars spanned a fifth (DEU_Gar) or a quarter
    (ZAM_Tutorial) of the canvas; now at least 40% of it, all inside."""
    app = open_app(path)
    lo, hi = framed(app, *CANVASES[canvas])
    cars, between = action(app)
    assert inside(cars, lo, hi) and inside(between, lo, hi)
    span = (cars.max(axis=0) - cars.min(axis=0)) / (hi - lo)
    assert span.max() >= 0.4, f"the cars span {span.max():.0%} of the canvas"


@pytest.mark.parametrize("canvas", CANVASES)
@pytest.mark.parametrize("path", [None, pytest.param(AV2_SCENARIO, marks=needs_av2)])
def test_close_cars_are_framed_with_their_surroundings(open_app, path, canvas):
    """The default and AV2, whose cars are metres apart: both boxes and the gap
    inside, with the surroundings of a 30 m square at least (the closest frame)."""
    from trajeval_viz_app.camera import MIN_EXTENT

    app = open_app(path)
    lo, hi = framed(app, *CANVASES[canvas])
    cars, between = action(app)
    assert inside(cars, lo, hi) and inside(between, lo, hi)
    assert (hi - lo).min() >= MIN_EXTENT
    centre = (cars.min(axis=0) + cars.max(axis=0)) / 2  # the cars near the middle
    assert np.all(np.abs(centre - (lo + hi) / 2) <= (hi - lo) / 4)


def commonroad(path, roomy: bool):
    return pytest.param(path, roomy, marks=pytest.mark.shared_data(path, "CommonRoad sample"))


def labels(app, mpp: float):
    """(text, px from its home, the agents whose boxes it covers but does not name,
    how many zones' edges it covers, whether it covers the ego's track) of every
    label shown."""
    scene, s = app.scene, app.s
    ev, k = s.evaluation, s.time_index
    ids = list(scene.positions)
    size = np.array(
        [(s.shown_scenario().agent(a).length, s.shown_scenario().agent(a).width) for a in ids]
    )
    cars = dict(
        zip(ids, car_points(np.array([scene.positions[a] for a in ids]), size), strict=True)
    )
    zones = list(outlines(ev.ego_zone[k : k + 1]))
    for p in ev.pairs:
        hit = np.flatnonzero(p.steps == k)
        zones += list(outlines(p.other_zone[hit[:1]])) if hit.size else []
    edges = [edge_points([z], 0.05) for z in zones]
    ego = s.shown_scenario().agent(s.ego)
    track = edge_points([np.stack((ego.x, ego.y), -1)], 0.05)
    names = {"labels/ego": s.ego, "labels/worst": ev.worst.other}

    def covers(box, pts):
        x, y = pts[:, 0], pts[:, 1]
        return bool(np.any((x > box[0]) & (x < box[2]) & (y > box[1]) & (y < box[3])))

    out = []
    for name, label, home, box in placed(scene, mpp):
        px = float(np.hypot(*(np.clip(home, box[:2], box[2:]) - home))) / mpp
        on = [a for a, pts in cars.items() if a != names.get(name) and covers(box, pts)]
        out.append((label.text, px, on, sum(covers(box, e) for e in edges), covers(box, track)))
    return out


@pytest.mark.parametrize(
    "path, roomy",  # roomy: room enough around the action for labels clear of every edge
    [
        (None, True),
        pytest.param(AV2_SCENARIO, False, marks=needs_av2),
        commonroad(TUTORIAL, True),
        commonroad(DEU_GAR, True),
        pytest.param(WAYMO, True, marks=needs_waymo),
        pytest.param(SCENARIONET, False, marks=pytest.mark.shared_data(SCENARIONET, "ScenarioNet")),
    ],
)
def test_labels_sit_near_what_they_name_on_nothing_else(open_app, path, roomy):
    """At both sizes, as the app opens: each label within 110 px of what it names
    (DEU_Gar's 'exact gap' and ZAM_Tutorial's 'first overlap' were 157 px away), on
    no box it does not name (AV2's 139417 under 'worst: 139509', DEU_Gar's 201
    under 'paper D = 1.74 m (201)', Waymo's 1641 under 'worst: 1584'), and where
    there is room on no zone's edge (the default's 'worst: opponent', DEU_Gar's
    'worst: 202', ZAM_Tutorial's 'ego: 42' sat on one), else on the edges of two
    zones at most (ScenarioNet's 'exact gap 0.07 m (0)' lay across six), nor on
    the ego's track (ZAM_Tutorial's 'ego: 42' and 'worst: 44', DEU_Gar's 'ego: 200')."""
    app = open_app(path)
    app.readout.go_to(app.s.evaluation.worst.t_max_int)
    for canvas, (aspect, height) in CANVASES.items():
        lo, hi = framed(app, aspect, height)
        shown = labels(app, (hi - lo)[1] / height)
        assert len(shown) >= 2, (canvas, shown)
        for text, px, on, edges, track in shown:
            assert px <= 110 and not on, (canvas, text, px, on)
            assert edges <= (0 if roomy else 2), (canvas, text, f"on {edges} zones' edges")
            assert not (roomy and track), (canvas, text, "on the ego's track")


@pytest.mark.parametrize("canvas", CANVASES)
@pytest.mark.parametrize("path, roomy", [commonroad(TUTORIAL, True), commonroad(DEU_GAR, True)])
def test_the_ground_grid_fills_the_framed_canvas(open_app, path, roomy, canvas):
    """ZAM_Tutorial's straight road: the grid reached 15 m beside the tracks, and
    its edge ran across the canvas framed on the cars."""
    app = open_app(path)
    lo, hi = framed(app, *CANVASES[canvas])
    grid = app.scene.handles["grid"]
    centre, half = np.asarray(grid.position)[:2], np.array([grid.width, grid.height]) / 2
    assert inside(np.stack((lo, hi)), centre - half, centre + half)


def test_a_label_keeps_its_side_unless_a_much_better_place_is_free():
    """While it plays, a label stays where it was (its side and step) rather than
    flip to a side 2 px cheaper, but not when a place 20 px nearer is free."""
    from trajeval_viz_app.scene import Around, SceneView

    label = SimpleNamespace(text="D = 0.41 m (1)", position=(0.0, 0.0, 0.5), anchor="center-left")
    around = Around(0.1, [], (-100.0, -100.0, 100.0, 100.0), [], [], [], [], np.zeros((0, 3)))
    home, right, up = np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0])
    _, (side, px) = SceneView._place(label, home, right, around)
    assert np.allclose(side, right) and px == 6.0  # the preferred side, nearest
    _, (side, px) = SceneView._place(label, home, right, around, (up, 6.0))
    assert np.allclose(side, up) and px == 6.0 and label.anchor == "bottom-center"
    _, (side, px) = SceneView._place(label, home, right, around, (up, 42.0))
    assert np.allclose(side, right) and px == 6.0  # 36 px nearer: it moves


def test_no_leader_runs_through_another_label(open_app):
    """The default with its optimized plan (as it opens, auto re-optimizing), at
    1400x900: the exact gap's leader ran down through 'paper D = 0.33 m
    (opponent)'."""
    from test_app_review import optimized_session
    from trajeval_viz_app.scene import LABEL_PRIORITY, _text_box

    app = open_app(optimized_session())
    app.readout.go_to(app.s.evaluation.worst.t_max_int)
    for canvas, (aspect, height) in CANVASES.items():
        lo, hi = framed(app, aspect, height)
        mpp = (hi - lo)[1] / height
        scene = app.scene
        texts = [
            _text_box(scene.handles[n], mpp) for n in LABEL_PRIORITY if scene.handles[n].visible
        ]
        leaders = scene.handles["labels/leaders"]
        segments = np.asarray(leaders.points)[:, :, :2] if leaders.visible else []
        for home, end in segments:
            points = home + np.linspace(0.0, 0.95, 40)[:, None] * (end - home)
            for box in texts:
                if np.allclose(np.clip(end, box[:2], box[2:]), end):
                    continue  # its own label, which it ends on
                inside = (points[:, 0] > box[0]) & (points[:, 0] < box[2])
                inside &= (points[:, 1] > box[1]) & (points[:, 1] < box[3])
                assert not inside.any(), (canvas, box)

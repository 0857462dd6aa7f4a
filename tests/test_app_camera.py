"""app/camera.py: the debugger frames the action at the worst moment (the ego's and
the worst opponent's boxes, the overlap area or the gap between their zones), not
the whole zones, which stretch TTC_th v ahead."""

from types import SimpleNamespace

import numpy as np
import pytest
from shared_data import AV2_SCENARIO, SHARED, needs_av2

from trajeval_viz.drawing import boxes
from trajeval_viz.evaluation import align

TUTORIAL = SHARED / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"
DEU_GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"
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

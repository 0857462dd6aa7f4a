"""Named moments and the jerk-noise warning, against facts derived by hand."""

from dataclasses import replace

import numpy as np
import trajeval_viz.data
from shared_data import AV2_SCENARIO, needs_av2

import trajeval_viz as tv
from trajeval_viz.moments import jerk_noise_warning, named_moments
from trajeval_viz.palette import OPPONENTS, opponent_colors


def test_moments_of_the_bundled_scenario():
    ev = tv.evaluate(tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO))
    m = {x.key: x for x in named_moments(ev)}
    pair = ev.pair("opponent")
    assert m["first_overlap"].t == pair.t[np.flatnonzero(pair.overlap)[0]]
    assert m["worst_int"].t == ev.worst.t_max_int and m["worst_int"].other == "opponent"
    sep = ~pair.overlap
    assert m["closest_gap"].t == pair.t[sep][np.argmin(-pair.int[sep])]
    assert m["peak_j_lat"].t == ev.t[np.argmax(np.abs(ev.j_lat))]
    times = [x.t for x in named_moments(ev)]
    assert times == sorted(times)


def test_a_smooth_planned_track_gets_no_noise_warning():
    ev = tv.evaluate(tv.load_scenario(trajeval_viz.data.DEFAULT_SCENARIO))
    assert jerk_noise_warning(ev) is None


def test_a_noisy_speed_is_called_noise_and_smoothing_is_quantified():
    sc = tv.load_scenario(trajeval_viz.data.DATA_DIR / "straight_road.json")
    ego = sc.agent(sc.ego)
    rng = np.random.default_rng(0)
    noisy = replace(ego, speed=ego.speed + rng.normal(0, 0.05, ego.speed.size))
    ev = tv.evaluate(sc.with_ego_track(noisy))
    text = jerk_noise_warning(ev)
    assert text is not None and "j_long: " in text and "sign changes/s" in text and "savgol" in text
    # the quantified change: the raw peak first, the smoothed one after the arrow
    assert f"{np.abs(ev.j_long).max():.3g} →" in text


def test_opponent_colours_follow_closeness_not_parameters():
    sc = tv.load_scenario(trajeval_viz.data.DATA_DIR / "straight_road.json")
    colors = opponent_colors(sc, sc.ego)
    assert set(colors) == set(sc.ids) - {sc.ego}
    assert len(set(colors.values())) == min(len(colors), len(OPPONENTS))


@needs_av2
def test_the_argoverse_drive_is_flagged_noisy():
    ev = tv.evaluate(tv.load_scenario(AV2_SCENARIO))
    text = jerk_noise_warning(ev)
    assert text is not None and text.startswith("j_long: ")
    colors = opponent_colors(ev.scenario, ev.ego)
    assert len(set(list(colors.values())[:8])) == 8  # the nearest eight never share

"""The decision sentence: following vs crossing, a standing ego, short ids."""

import numpy as np
import pytest
from shared_data import SHARED, WAYMO

import trajeval_viz as tv
from trajeval_viz.decision import FOLLOW_ANGLE, Decision, Following, decision
from trajeval_viz.ids import ID_CHARS, short_id
from trajeval_viz.optimization.sweep import Sweep
from trajeval_viz.scenario.model import Agent

GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"
CROSSING_WORDS = ("Yields", "Goes before", "yields", "goes before")


def _agent(agent_id, t, x, y, heading, length=4.0, width=2.0):
    x, y = np.asarray(x, float), np.asarray(y, float)
    speed = np.hypot(np.gradient(x, t), np.gradient(y, t))
    heading = np.broadcast_to(np.asarray(heading, float), t.shape).copy()
    return Agent(agent_id, "car", length, width, t, x, y, heading, speed)


T = np.round(np.arange(0, 6.0001, 0.1), 10)


def _lane_scenario(ego_x, other_x, other_y=0.0, other_heading=0.0, ids=("ego", "o")):
    """The ego drives east along y = 0; the other at (other_x, other_y), heading other_heading."""
    ego = _agent(ids[0], T, ego_x, 0 * T, 0.0)
    other = _agent(ids[1], T, other_x, other_y + 0 * T, other_heading)
    return tv.Scenario("lane", ids[0], (ego, other), source="hand")


def _lane(*args, **kwargs):
    """The decision of :func:`_lane_scenario`."""
    return decision(tv.evaluate(_lane_scenario(*args, **kwargs)))


@pytest.mark.shared_data(GAR, "CommonRoad reference files")
def test_deu_gar_ego_follows_202_with_the_published_headway():
    """Ego 200 drives behind 202 in one lane: following, never yielding."""
    sc = tv.load_scenario(GAR)
    d = decision(tv.evaluate(sc))
    assert d.other == "202" and d.relation == "follows" and d.first == "202"
    f = d.following
    assert f is not None and f.leader == "202" and f.t == pytest.approx(2.0)
    s = d.sentence()
    assert not any(w in s for w in CROSSING_WORDS), s
    assert s.startswith(
        f"Follows 202 (time gap {f.time_gap_s:.2f} s, headway {f.headway_m:.2f} m at t = 2.00 s)"
    )
    # the time gap is the headway over the follower's (the ego's) speed at that time
    ego = sc.agent("200")
    assert f.time_gap_s == pytest.approx(f.headway_m / np.interp(2.0, ego.t, ego.speed))
    # CommonRoad-CriMe's published headway 200 -> 202 at step 0: 22.16 m along the lanelet
    from trajeval_viz.decision import _following

    at0 = _following(ego, sc.agent("202"), 0.0)
    assert at0.leader == "202" and at0.headway_m == pytest.approx(22.16, abs=0.2)


@pytest.mark.shared_data(WAYMO, "Waymo Open Motion sample")
def test_a_vehicle_that_never_moves_never_arrives():
    sc = tv.load_scenario(WAYMO)
    assert sc.ego == "2406"
    d = decision(tv.evaluate(sc))
    assert d.stands and d.stop_s == pytest.approx(d.arrival_s)
    s = d.sentence()
    assert "arrives" not in s
    # a recording has no goal to miss (issue 22's review)
    assert f"stands the whole {d.arrival_s:.2f} s of its record" in s
    assert "goal" not in s
    assert "and does not reach its goal" in decision(tv.evaluate(sc), arrives=False).sentence()


def test_a_plan_that_reaches_its_goal_arrives_and_a_record_simply_ends():
    """Issue 22: 'arrives' only for a track that reaches its goal (a plan, or a
    log at its path's end); a recorded track that simply ends does not arrive."""
    d = _lane(5 * T, 5 * T + 20)
    assert not d.stands and d.arrives is None
    assert "arrives" not in d.sentence()
    assert f", its record ends at t = {T[-1]:.2f} s" in d.sentence()
    ev = tv.evaluate(
        tv.Scenario(
            "lane",
            "ego",
            (_agent("ego", T, 5 * T, 0 * T, 0.0), _agent("o", T, 5 * T + 20, 0 * T, 0.0)),
        )
    )
    assert f", arrives after {ev.t_global:.2f} s" in decision(ev, arrives=True).sentence()
    short = decision(ev, arrives=False).sentence()
    assert "arrives" not in short
    assert f", does not reach its goal within {ev.t_global:.2f} s" in short


@pytest.mark.shared_data(GAR, "CommonRoad reference files")
def test_deu_gar_recorded_ego_does_not_arrive_where_its_record_ends():
    d = decision(tv.evaluate(tv.load_scenario(GAR)))
    assert "arrives" not in d.sentence() and "its record ends at t = 2.00 s" in d.sentence()


def test_follow_and_lead_on_one_lane_with_headway_and_time_gap():
    # the other 20 m ahead at 5 m/s, the ego 8 m/s: the worst step is the last (t = 6 s)
    d = _lane(8 * T, 20 + 5 * T)
    f = d.following
    assert d.relation == "follows" and f.leader == "o" and f.t == pytest.approx(6.0)
    # centres 2 m apart at t = 6 s, less half the lengths summed: the bumpers overlap,
    # and the headway is floored at 0 as the pair's headway measure is
    assert f.headway_m == 0.0 and f.time_gap_s == 0.0
    # a floored headway is no following headway: the sentence says the boxes overlap
    assert d.sentence().startswith(
        "Boxes overlap with o at t = 6.00 s (the ego behind o on one path, so no following "
        "headway): "
    )
    assert "headway 0.00" not in d.sentence() and "time gap" not in d.sentence()
    # at t = 2 s the centres are 14 m apart: 10 m bumper to bumper, 1.25 s at 8 m/s
    from trajeval_viz.decision import _following

    sc = _lane_scenario(8 * T, 20 + 5 * T)
    at2 = _following(sc.agent("ego"), sc.agent("o"), 2.0)
    assert at2.headway_m == pytest.approx(10.0) and at2.time_gap_s == pytest.approx(10.0 / 8)
    # the sentence's headway is the pair's headway measure at that step
    pr = tv.evaluate(sc).pair("o")
    k = int(np.argmin(np.abs(pr.t - 6.0)))
    assert f.headway_m == pr.headway[k] and f.time_gap_s == pr.time_headway[k]
    assert not any(w in d.sentence() for w in CROSSING_WORDS)
    # the ego ahead, the other catching up from behind
    lead = _lane(20 + 5 * T, 8 * T)
    assert lead.relation == "leads" and lead.first == "ego" and lead.following.leader == "ego"
    assert lead.following.time_gap_s == pytest.approx(lead.following.headway_m / 8)
    assert lead.sentence().startswith("Boxes overlap with o at t = 6.00 s (o behind the ego")
    apart = Following("ego", 2.0, 10.0, 1.25)  # 10 m ahead of its follower at t = 2 s
    assert (
        Decision(0, 0, 6, "o", "ego", None, None, following=apart)
        .sentence()
        .startswith("Leads o (o follows: time gap 1.25 s, headway 10.00 m at t = 2.00 s)")
    )


def test_a_standing_follower_has_a_headway_and_no_time_gap():
    d = _lane(0 * T + 10, 20 + 0 * T)  # both stand 10 m apart
    assert d.following.time_gap_s is None and d.following.headway_m == pytest.approx(6.0)
    assert "(standing, headway 6.00 m at t = " in d.sentence()


def test_follow_on_a_curve_measures_the_headway_along_the_path():
    """Both on a circle of radius 50 m, the other 0.5 rad ahead: the headway is the
    arc (25 m) minus half the lengths, not the 24.7 m chord."""
    r, w = 50.0, 0.1  # rad/s: 5 m/s along the arc
    a = w * T
    ego = _agent("ego", T, r * np.sin(a), r - r * np.cos(a), a)
    b = a + 0.5
    other = _agent("o", T, r * np.sin(b), r - r * np.cos(b), b)
    d = decision(tv.evaluate(tv.Scenario("arc", "ego", (ego, other), source="hand")))
    assert d.relation == "follows"
    # the other is beyond the ego's track at the end: the path's straight extension
    # then measures a little less than the arc; at t = 0 the ego's track covers it
    from trajeval_viz.decision import _following

    assert _following(ego, other, 0.0).headway_m == pytest.approx(25.0 - 4.0, abs=0.05)


def test_neighbouring_lanes_opposite_lanes_and_crossings_are_not_following():
    # side by side in the next lane (3.5 m over): no common path, no crossing
    beside = _lane(5 * T, 5 * T + 3, other_y=3.5)
    assert beside.following is None and beside.relation is None
    # one lane, opposite directions: not following (the paths are one: they "cross")
    head_on = _lane(5 * T, 60 - 5 * T, other_heading=np.pi)
    assert head_on.following is None and head_on.relation in ("yields", "goes before")
    # heading 40° off the lane while on it: beyond FOLLOW_ANGLE
    assert np.radians(40) > FOLLOW_ANGLE
    c, s = np.cos(np.radians(40)), np.sin(np.radians(40))
    # the other drives at 40° through the ego's lane, 10 m ahead of it at t = 3 s
    slanted = _lane(5 * T, 25 + 5 * c * (T - 3), 5 * s * (T - 3), np.radians(40))
    assert slanted.following is None and slanted.relation in ("yields", "goes before")


def test_a_crossing_path_still_yields_or_goes_before():
    t = np.round(np.arange(0, 12.0001, 0.1), 10)
    ego_x = np.where(t < 2, -20 + 5 * t, np.maximum(-10, -10 + 5 * (t - 5)))  # waits 3 s
    ego = _agent("ego", t, ego_x, 0 * t, 0)
    other = _agent("o", t, 0 * t, -20 + 5 * t, np.pi / 2)
    d = decision(tv.evaluate(tv.Scenario("x", "ego", (ego, other), source="hand")))
    assert d.following is None and d.relation == "yields" and d.key == "yields o"
    assert d.sentence().startswith("Yields to o: ")


def test_long_ids_are_shortened_in_the_sentence_as_in_the_app():
    token = "4d87aaf2d82549969f1550607ef46a63"  # a nuScenes instance token
    assert len(short_id(token)) == ID_CHARS - 1 and short_id(token) == "4d87aa…f46a63"
    assert short_id("202") == "202" and short_id("x" * ID_CHARS) == "x" * ID_CHARS
    d = _lane(8 * T, 20 + 5 * T, ids=("ego", token))
    assert d.other == token  # the full id is kept
    assert token not in d.sentence() and d.sentence().count(short_id(token)) == 2
    assert d.sentence(name=str).startswith(f"Boxes overlap with {token} at ")
    lead = Decision(0, 0, 5, token, "ego", None, None, 1.0, Following("ego", 1, 3, 1))
    assert lead.sentence().count(short_id(token)) == 2 and token not in lead.sentence()


def test_the_sweep_names_follow_and_lead_flips():
    follows = Decision(0, 0, 5, "o", "o", None, None, -1.0, Following("o", 1, 10, 1))
    leads = Decision(0, 0, 5, "o", "ego", None, None, -1.0, Following("ego", 1, 10, 1))
    yields = Decision(0, 0, 5, "o", "o", 4.0, 2.0, -1.0)
    sw = Sweep("w1", np.array([1.0, 2.0, 3.0]), (), (follows, leads, yields))
    assert sw.flips == [1, 2]
    assert sw.flip_text() == (
        "flips between w1 1 and 2 (follows → leads); between w1 2 and 3 (leads → yields)"
    )


def _lane_evaluation(t):
    return tv.evaluate(
        tv.Scenario(
            "lane",
            "ego",
            (_agent("ego", t, 5 * T, 0 * T, 0.0), _agent("o", t, 5 * T + 20, 0 * T, 0.0)),
        )
    )


def test_a_plan_that_starts_later_states_its_arrival_on_the_scenario_clock():
    """A closed-loop tick's plan starts at the tick: its duration T_global must not
    read as the arrival time the replay's 'plan arrives' column gives."""
    late = T + 0.5
    ev = _lane_evaluation(late)
    arrived = decision(ev, arrives=True).sentence()
    assert f", arrives after {ev.t_global:.2f} s, at t = {late[-1]:.2f} s" in arrived
    short = decision(ev, arrives=False).sentence()
    assert f"does not reach its goal within {ev.t_global:.2f} s, by t = {late[-1]:.2f} s" in short
    assert ", at t =" not in decision(_lane_evaluation(T), arrives=True).sentence()


URBAN = SHARED / "commonroad" / "ZAM_Urban-7_1_S-2.xml"


@pytest.mark.shared_data(URBAN, "CommonRoad reference files")
def test_zam_urban_states_the_overlapping_boxes_not_a_headway_of_zero():
    """Obstacle 99's occupancy box reaches over the ego's at the worst step: the
    sentence says so beside the 104 m² overlap, never 'headway 0.00 m'."""
    d = decision(tv.evaluate(tv.load_scenario(URBAN)))
    assert d.following is not None and d.following.headway_m == 0.0
    text = d.sentence()
    assert text.startswith("Boxes overlap with 99 at t = 4.25 s (99 behind the ego on one path")
    assert "headway 0.00" not in text and "Leads" not in text
    assert text.endswith("; the zones overlap by 104 m².")


def test_a_plan_that_starts_later_has_no_crossing_ahead():
    """A tick's plan starts after the opponent may have crossed: 'No crossing path
    ahead'; from t = 0, and for a record (arrives None), the plain sentence."""

    def apart(t, arrives=True):  # the opponent on a parallel road 30 m away
        agents = (_agent("ego", t, 5 * T, 0 * T, 0.0), _agent("o", t, 5 * T, 0 * T + 30, 0.0))
        return decision(tv.evaluate(tv.Scenario("apart", "ego", agents)), arrives).sentence()

    assert apart(T + 0.5).startswith("No crossing path ahead with o")
    assert apart(T).startswith("No crossing path with o")
    # a record that starts late is no plan (INTERACTION's at t = 0.10 s said 'ahead')
    assert apart(T + 0.5, arrives=None).startswith("No crossing path with o")


def test_a_neighbour_in_the_next_lane_is_said_to_run_side_by_side():
    """A gap of the zones to a car in the next lane is no crossing: the sentence says
    the paths run side by side and how far apart (AV2's 139509 beside a 0.41 m gap
    read 'No crossing path' alone); a road 30 m away, or a crossing, says nothing."""
    beside = _lane(5 * T, 5 * T + 3, other_y=3.5)
    assert beside.beside_m == pytest.approx(3.5) and not beside.opposite
    assert "(side by side, centres 3.50 m apart at t = " in beside.sentence()
    oncoming = _lane(5 * T, 60 - 5 * T, other_y=-3.5, other_heading=np.pi)
    assert oncoming.relation is None and oncoming.opposite
    assert "(side by side, opposite ways, centres 3.50 m apart at t = " in oncoming.sentence()
    far = _lane(5 * T, 5 * T, other_y=30.0)
    assert far.relation is None and far.beside_m is None and "side by side" not in far.sentence()

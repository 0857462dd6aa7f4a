"""The debugger driven from Python (no browser): what it shows never contradicts
what it has (a cancelled run, the strip's range, the switch's one rule, labels)."""

from types import SimpleNamespace

import numpy as np
import pytest
import trajeval_viz.data
from shared_data import AV2_SCENARIO, SHARED, needs_av2
from trajeval_viz_app import fmt
from viser import UploadedFile

from trajeval_viz.palette import hex_color

DATA = trajeval_viz.data.DATA_DIR


def run(app, particles, iterations, cancel=False):
    panel = app.optimize
    panel.particles.value, panel.iterations.value = particles, iterations
    panel.on_run(None)
    if cancel:
        panel.on_cancel(None)
    panel.run.wait(120)
    return panel


def test_a_cancelled_run_does_not_replace_a_better_shown_plan(app):
    run(app, 20, 30)
    good = app.s.optimization
    panel = run(app, 4, 400, cancel=True)  # stopped at once: a worse plan
    assert panel.state == "cancelled"
    assert app.s.optimization is good and app.s.shown == "optimized"
    assert app.s.evaluation.q == pytest.approx(good.after.q)
    assert "worse than the shown plan's Q" in panel.status.content
    assert "which stays shown" in panel.status.content
    assert not panel.iter_slider.visible


@needs_av2
def test_an_upload_and_the_command_line_follow_one_rule_for_auto(open_app):
    """A recorded drive opens with its recorded track and auto off, however it is
    opened; a planning scenario (a reference path) with auto on."""
    cli = open_app(AV2_SCENARIO, auto=None)
    assert not cli.live.auto.value and cli.s.optimization is None
    a = open_app(DATA / "intersection_yield.json", auto=None)
    assert a.live.auto.value  # the bundled scenario has a reference path
    a.live.wait(120)
    upload = UploadedFile(AV2_SCENARIO.name, AV2_SCENARIO.read_bytes())
    a.scenario.on_upload(SimpleNamespace(target=SimpleNamespace(value=upload), client=None))
    assert a.s.scenario.ego == cli.s.scenario.ego
    assert not a.live.auto.value and "off" in a.live.status.content
    a.live.wait(60)
    assert a.s.optimization is None and a.s.shown == "original"  # the recorded track
    a.scenario.scenario_dd.value = "intersection_yield"
    assert a.live.auto.value


@pytest.mark.parametrize(
    ("name", "current"), [("w2", 0.0), ("w2", 1000.0), ("w1", 0.01), ("ttc_th", 4.5)]
)
def test_the_sweep_takes_in_the_value_in_use_and_the_cursor_sits_on_it(name, current):
    import numpy as np
    from trajeval_viz_app import plots

    from trajeval_viz.optimization.sweep import sweep_values

    v = sweep_values(name, current)
    assert len(v) == 12 and v.min() <= current <= v.max()
    assert v.min() == current or v.max() == current or name == "ttc_th"
    sw = SimpleNamespace(
        name=name,
        values=v,
        flips=[],
        t_global=np.linspace(9, 10, 12),
        stop_s=np.zeros(12),
        max_int=np.full(12, -1.0),
    )
    spec = plots.sweep_plot(sw, current)
    x, cursor = np.asarray(spec["data"][0], float), np.asarray(spec["data"][-1], float)
    at = x[np.isfinite(cursor)][0]
    axis = spec["axes"][0]
    if "splits" in axis:  # a log axis: the cursor at the tick of the value in use
        ticks = dict(zip(axis["values"], axis["splits"], strict=True))
        want = ticks["0"] if current == 0 else np.log10(current)
    else:
        want = current
    assert at == pytest.approx(want)
    assert np.all(np.diff(x) >= 0)  # the cursor inserted in order


def test_a_garbage_upload_does_not_show_the_servers_private_path(app, seen):
    upload = UploadedFile("garbage.parquet", b"not a parquet file" * 10)
    event = SimpleNamespace(target=SimpleNamespace(value=upload), client=None)
    app.guarded(app.scenario.on_upload)(event)
    assert seen and seen[0][1].startswith("garbage.parquet: ")
    assert app.tmp.name not in seen[0][1] and "/tmp" not in seen[0][1]


def test_frame_all_and_focus_worst_stop_following(app):
    from trajeval_viz_app.panels.readout import FOCUS, FOLLOW_OFF, FOLLOW_ON, FRAME_ALL

    def click(label):
        with app.muted():
            app.readout.camera.value = label
        app.readout._on_camera(None)

    for other in (FRAME_ALL, FOCUS):
        click(FOLLOW_OFF)  # "Follow ego"
        assert app.readout.following and FOLLOW_ON in app.readout.camera.options
        click(other)
        assert not app.readout.following and FOLLOW_ON not in app.readout.camera.options


def test_the_changed_parameters_are_said_in_words(app):
    app.params.continuous.value = True
    app.params.length.value = "4.5"
    state = app.readout.state.content
    assert "check between samples on" in state and "Length 4.5" in state
    assert "continuous True" not in state


def test_the_time_slider_ends_are_round_and_a_time_beyond_them_is_refused(app, seen):
    t = app.s.t
    slider = app.readout.slider
    assert slider.min == round(float(t[0]), 2) and slider.max == round(float(t[-1]), 2)
    before = app.s.time
    slider.value = 16.0 if t[-1] < 15 else 1e6  # "1e6" typed in its box arrives as 16
    assert app.s.time == before and slider.value == pytest.approx(before)
    assert seen and seen[0][1].startswith("Time: ") and "outside the shown track" in seen[0][1]


def test_the_plots_give_up_height_to_more_text_above_them(app):
    r = app.readout
    from trajeval_viz_app.panels.readout import MIN_HEIGHTS

    plots_ = (r.int_plot, r.ttc_plot, r.jerk_plot)
    r.fit_height(900)
    heights = [p.height for p in plots_]
    app.params.w1.value = "3"  # a changed-parameters line
    app.params.continuous.value = True
    r.fit_height(900)
    shorter = [p.height for p in plots_]
    assert sum(shorter) < sum(heights)
    assert all(h >= m for h, m in zip(shorter, MIN_HEIGHTS, strict=True))


def test_the_default_opens_at_the_worst_moment_of_the_plan_the_auto_run_settles_on(open_app):
    a = open_app(DATA / "intersection_yield.json", auto=None)
    assert a.live.auto.value
    assert a.live.wait(180) and a.s.optimization is not None
    worst = a.s.evaluation.worst
    assert a.s.time == pytest.approx(worst.t_max_int)  # after every better plan
    assert a.readout.slider.value == pytest.approx(worst.t_max_int)


def _tick_gaps_px(axis: dict, scale: dict, plot_px: float) -> list[float]:
    """The distances (px) between a value axis's neighbouring tick labels."""
    import numpy as np

    lo, hi = scale["range"]
    pos = np.arcsinh if scale.get("distr") == 4 else (lambda v: np.asarray(v, float))  # asinh 1
    ys = np.sort(pos(np.array(axis["splits"], float)))
    return list(np.diff(ys) * plot_px / float(pos(hi) - pos(lo)))


DEU_GAR = SHARED / "commonroad" / "DEU_Gar-1_1_T-1.xml"


@pytest.mark.parametrize(
    "path",
    [
        None,
        pytest.param(AV2_SCENARIO, marks=needs_av2),
        pytest.param(DEU_GAR, marks=pytest.mark.shared_data(DEU_GAR, "CommonRoad")),
    ],
)
@pytest.mark.parametrize("window", [900, 1080])
def test_the_plots_value_labels_never_overlap_at_the_height_they_get(open_app, path, window):
    """Int(t) at 1400x900 had '1 m², −2 m, −20 m' on top of each other: the labels
    are chosen from the plot's pixel height (TICK_PX apart at least), and lie on
    the axis (DEU_Gar's jerk tick −3 sat below it, on the time axis's labels)."""
    from trajeval_viz_app import plots

    app = open_app(path)
    r = app.readout
    r.fit_height(window)
    app.params.w1.value = "3"  # a changed-parameters line: the plots give up height
    bare, ticks, labelled = plots.X_BARE, plots.X_TICKS, plots.X_TICKS + plots.X_LABEL
    for plot, x_axis in ((r.int_plot, bare), (r.ttc_plot, ticks), (r.jerk_plot, labelled)):
        plot_px = plot.height - plots.PADDING[0] - x_axis
        axis = plot.axes[1]
        assert len(axis["splits"]) >= 2 and len(axis["values"]) == len(axis["splits"])
        scale = plot.scales[axis.get("scale", "y")]
        lo, hi = scale["range"]
        assert all(lo <= v <= hi for v in axis["splits"]), (axis["values"], lo, hi)
        gaps = _tick_gaps_px(axis, scale, plot_px)
        assert min(gaps) >= plots.TICK_PX - 1e-9, (axis["values"], plot.height)
        label = axis["label"]
        assert plots.fits(label, plot_px)  # the rotated label is not cut at the top
        if plot is r.int_plot and plot.height <= 80:  # 'Int (m², −m)' was cut at 79 px
            assert label == "Int"


URBAN = SHARED / "commonroad" / "ZAM_Urban-7_1_S-2.xml"


@pytest.mark.shared_data(URBAN, "CommonRoad")
def test_times_on_a_quarter_second_grid_are_written_as_the_state_line_writes_them(open_app):
    """ZAM_Urban (0.25 s steps) at its worst moment: the state line said t = 4.25 s,
    the time box 4.3 and the Jump button 'worst Int 4.2 s'."""
    from trajeval_viz_app.fmt import short_seconds

    app = open_app(URBAN)
    r = app.readout
    assert app.s.time == pytest.approx(4.25)
    assert r.slider.precision == 2 and f"{r.slider.value:.{r.slider.precision}f}" == "4.25"
    assert "worst Int 4.25 s" in r.jump.options and "1st overlap 0.75 s" in r.jump.options
    # a measure in seconds: the button's time is not read as the value the legend gives
    pet = app.s.evaluation.pair("99").t_pet
    assert (
        f"min PET at {short_seconds(pet)}" in r.jump.options
        and "min TTC at 3.25 s" in r.jump.options
    )
    assert all(" 4.2 s" not in o and " 0.8 s" not in o for o in r.jump.options)


def test_the_stale_warning_replaces_a_changed_line_that_says_the_same(app):
    """An optimized track shown after w1 changed: 'changed: w1 3' and '⚠ optimized
    for other parameters (w1 1 → 3)' said one thing twice, a line the plots need."""
    run(app, 8, 5)
    app.params.w1.value = "3"
    state = app.readout.state.content
    assert "optimized for other parameters (w1 1 → 3)" in state
    assert "changed: " not in state
    app.s.shown = "original"  # no warning there: the changed line says it
    app.recompute()
    assert "changed: w1 3" in app.readout.state.content


def test_the_other_methods_max_int_is_given_with_its_own_moment(open_app):
    """intersection_braking's paper max Int is -36.15 m at 7.10 s; the exact
    method's worst is -34.55 m at 5.20 s. Beside ours it is said with its time
    (without one it read as the exact value of the paper's moment)."""
    app = open_app(DATA / "intersection_braking.json")
    app.readout._compute_alternative()
    ev, alt = app.s.evaluation, app.readout._other_worst
    assert ev.params.method == "paper" and alt is not None
    assert abs(alt.t_max_int - ev.worst.t_max_int) > 1.0
    text = app.readout.metrics.content
    assert f"(exact: {fmt.interaction(alt.max_int)} at {fmt.seconds(alt.t_max_int)})" in text


def test_the_ego_box_in_the_optimized_colour_is_explained(app):
    """Showing the optimized track paints the ego's box purple: the legend's purple
    names the box too (it said 'optimized track' only)."""
    from trajeval_viz_app.panels.scenario import scene_legend
    from trajeval_viz_app.plots import swatch
    from trajeval_viz_app.scene import track_color

    from trajeval_viz.palette import OPTIMIZED

    assert track_color("optimized") == OPTIMIZED
    entry = next(e for e in scene_legend().split("<div>") if hex_color(OPTIMIZED) in e)
    assert entry.startswith(swatch(OPTIMIZED, "").rsplit("</span>", 1)[0]) and "box" in entry


@pytest.mark.parametrize(
    ("values", "sign", "text"),
    [
        ([1.129e-4, 3e-5], False, "0.0001129, 0.0000300 m/s³"),  # ZAM_Urban's pair, one precision
        ([0.8794, 0.8765], False, "0.8794, 0.8765 m/s³"),
        ([-0.9, 1.953], True, "−0.900, +1.953 m/s³"),
        ([12.5, 0.003], False, "12.50, 0.00 m/s³"),
        ([2e6, 1.0], False, "2.000e+06, 1.000 m/s³"),  # scientific: each on its own
        ([1.129e-4, 0.0], False, "0.0001129, 0 m/s³"),  # an exact zero: 0
    ],
)
def test_values_in_one_cell_share_one_precision(values, sign, text):
    assert fmt.nums(values, "m/s³", sign=sign) == text
    # each value is the number itself to the shown decimals
    for shown, v in zip(text.removesuffix(" m/s³").split(", "), values, strict=True):
        assert float(shown.replace("−", "-")) == pytest.approx(v, rel=5e-4, abs=5e-3)


def test_the_jerk_cells_write_both_values_to_one_precision(app):
    ev = app.s.evaluation
    peaks = [float(abs(ev.j_long).max()), float(abs(ev.j_lat).max())]
    assert fmt.nums(peaks, "m/s³") in app.readout.metrics.content
    assert fmt.nums([ev.c_longi, ev.c_lat], "m/s³", sign=True) in app.readout.metrics.content


@pytest.mark.shared_data(SHARED / "commonroad" / "ZAM_Tjunction-1_97_T-1.xml", "CommonRoad")
def test_an_optimize_run_on_an_unavoidable_overlap_is_not_green(open_app):
    """ZAM_Tjunction's ego overlaps 7 by 28.20 m² at its first sample: no plan can
    change that. The finished run says so first, in the orange of an unsafe plan,
    not in the green of success (it read 'Done: stopped after 25 of 60 iterations'
    in green)."""
    from trajeval_viz_app.worker import STATES

    app = open_app(SHARED / "commonroad" / "ZAM_Tjunction-1_97_T-1.xml", auto=None)
    panel = run(app, 10, 5)
    worst = app.s.optimization.after.worst
    assert worst.max_int > 0 and worst.t_max_int == app.s.optimization.after.t[0]
    assert panel.state == "unsafe" and panel.progress.visible
    status = panel.status.content
    assert f"background:{STATES['unsafe'][0]}" in status and STATES["done"][0] not in status
    assert "<b>Done</b>: No plan found keeps the zones apart: best overlap 28." in status
    assert f"(with 7 at {fmt.seconds(0.0)}, the first sample, which no plan can change); " in status


def test_a_plan_short_of_its_goal_is_never_scored_as_an_arrival(open_app):
    """straight_road's optimized plan stops short of its goal at the 12 s horizon:
    the run is not green and says so first; the Readout's and Compare's T_global
    say it is no arrival; the convergence legend gives the swarm's own scoring
    (T_global = horizon + remaining / v_max) as the reason its Q differs from
    the Readout's, not the grid alone."""
    from trajeval_viz_app.worker import STATES

    app = open_app(DATA / "straight_road.json", auto=None)
    panel = run(app, 10, 5)
    opt = app.s.optimization
    assert not opt.reached_goal and app.s.shown == "optimized"
    status = panel.status.content
    assert panel.state == "unsafe" and f"background:{STATES['unsafe'][0]}" in status
    assert f"The plan stops {opt.shortfall:.1f} m short of its goal at the 12 s horizon" in status
    assert f"(no arrival: {opt.shortfall:.1f} m short of its goal)" in app.readout.metrics.content
    app.compare.update()
    assert f"{fmt.seconds(opt.after.t_global)}*</td>" in app.compare.table.content
    assert "* no arrival: the optimized plan stops" in app.compare.legend.content
    legend = panel.conv_legend.content
    assert "T_global = horizon + remaining / v_max" in legend and "scenario's grid" not in legend
    assert f"the Readout's Q {fmt.num(opt.after.q)}" in legend


def test_a_plan_whose_box_collides_says_so_first():
    """Two cars on one lane, the other's box 3 m ahead of the ego's centre (4.5 m
    long boxes): they collide from the first sample (TTC 0). The unsafe words say
    the collision first, then the zones; a plan clear of every box says nothing
    of a collision."""
    import trajeval_viz as tv
    from trajeval_viz.scenario.model import Agent

    t = np.arange(0.0, 5.01, 0.1)

    def car(name: str, x0: float) -> Agent:  # at 10 m/s along the x axis from x0
        return Agent(name, "car", 4.5, 1.8, t, x0 + 10.0 * t, 0 * t, 0 * t, 10 + 0 * t)

    ev = tv.evaluate(tv.Scenario("lane", "ego", (car("ego", 0.0), car("b", 3.0))))
    assert float(ev.pair("b").series["ttc"][0]) == 0.0  # the boxes overlap now
    words = fmt.unsafe_words(ev)
    assert words.startswith(
        f"The boxes collide with b at {fmt.seconds(0.0)} (TTC 0); no plan found"
    )
    far = tv.evaluate(tv.Scenario("lane", "ego", (car("ego", 0.0), car("b", 40.0))))
    assert "collide" not in fmt.unsafe_words(far)


def test_an_optimize_run_goes_to_its_plans_own_worst_moment(open_app):
    """After a run the time is the optimized plan's worst moment, not the one the
    original track left (INTERACTION's plan stayed at 6.60 s, its own worst
    being 5.90 s; found by the fresh-eye review)."""
    app = open_app(DATA / "intersection_yield.json", auto=False)  # the original shown
    before = app.s.time
    assert app.s.shown == "original" and before == app.s.evaluation.worst.t_max_int
    run(app, 10, 5)
    worst = app.s.evaluation.worst
    assert app.s.shown == "optimized"
    assert app.s.time == pytest.approx(worst.t_max_int, abs=1e-9) and worst.t_max_int != before

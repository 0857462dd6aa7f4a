"""Save an evaluation (and optionally an optimization run) as a rerun ``.rrd``.

The scene is logged in 3D at z ~ 0 and shown by a view looking straight down
(x east, y north), since rerun's 2D views put y downwards.

One :class:`rerun.RecordingStream` per recording, no global state. Timelines:
``time`` (scenario seconds) and, for optimization runs, ``pso_iteration``.
Bulk series go through ``send_columns``. Entities:

    world/map/lanes, world/map/areas                      static outlines
    world/agents/<id>/trajectory                          static polyline
    world/agents/<id>/box                                 footprint per step
    world/zones/<id>                                      safety-zone outline per step,
                                                          red while overlapping the ego
    world/pairs/<id>/polygon                              intersection polygon (overlap steps)
    world/pairs/<id>/gap, world/pairs/<id>/gap_points     N_v - N_o segment (separated steps)
    int/<id>, int/zero                                    Int(t)
    jerk/j_long, jerk/j_lat, jerk/tau_plus, jerk/tau_minus  m/s^3
    summary                                               C_safe, T_global, Q and its terms, params
    int/<id>/missed, world/contacts/<id>                  contacts between samples that the
                                                          samples missed (continuous=True)
    pso/best_q, pso/spread, world/pso/best_track,         on pso_iteration
    world/pso/best_zones, pso/terms/<term>                (the best particle's terms of Q)
"""

from __future__ import annotations

import json
import re
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .drawing import boxes, log10_floored, outlines
from .evaluation import Evaluation, PairResult, zones_at
from .measures import MEASURES, worst_first
from .objective import TERMS
from .palette import (
    BEST_Q,
    EGO,
    J_LAT,
    J_LONG,
    MAP,
    OPTIMIZED,
    OVERLAP,
    RGB,
    TERM_COLORS,
    THRESHOLD,
    opponent_colors,
    tint,
)
from .safety.zone import Array, safety_zone
from .scenario.model import Agent

GAP_ON_DARK = (210, 210, 210)  # gap segments: rerun's viewer is dark (the app's GAP is not)


def entity(name: str) -> str:
    """A safe entity-path part for an agent id."""
    return re.sub(r"[^A-Za-z0-9_\-]", "_", name) or "_"


def _range(values: Array, pad: float = 0.1) -> list[float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    span = max(hi - lo, 1e-3)
    return [lo - pad * span, hi + pad * span]


def blueprint(
    ev: Evaluation | None = None, optimizer: bool = False, closed_loop: bool = False
) -> rrb.Blueprint:
    """A top view of the scene (x east, y north) beside Int(t), jerks and the summary.

    The scene is a 3D view looking straight down, so that y points up as on a map
    (rerun's 2D views put y down). With ``ev`` the camera frames the scene and the
    plots' value ranges fit the data; ``optimizer`` adds the PSO progress plot
    (timeline ``pso_iteration``), ``closed_loop`` a replay's decisions and
    planned arrival per tick (timelines ``tick`` and ``time``).
    """
    eye, int_axis, jerk_axis = None, None, None
    if ev is not None:
        xy = np.concatenate([np.stack((a.x, a.y), -1) for a in ev.scenario.agents])
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        centre, extent = (lo + hi) / 2, float(max(np.max(hi - lo), 20.0))
        eye = rrb.EyeControls3D(
            position=[centre[0], centre[1], 1.1 * extent],
            look_target=[centre[0], centre[1], 0.0],
            eye_up=[0.0, 1.0, 0.0],
        )
        ints = [p.int for p in ev.pairs if p.t.size]
        if ints:
            int_axis = rrb.ScalarAxis(range=_range(np.concatenate(ints + [np.zeros(1)])))
        tau = ev.params.tau_long
        jerk_axis = rrb.ScalarAxis(range=_range(np.r_[ev.j_long, ev.j_lat, tau, -tau]))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="Scene (top view)", origin="/world", eye_controls=eye, line_grid=False
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="Int(t)", origin="/int", axis_y=int_axis),
                *(
                    [
                        rrb.TimeSeriesView(
                            name="TTC (s), finite values",
                            origin="/ssm",
                            contents=[f"/ssm/{entity(p.other)}/ttc" for p in ev.pairs],
                        )
                    ]
                    if ev is not None and ev.params.measures
                    else []
                ),
                rrb.TimeSeriesView(name="Jerk", origin="/jerk", axis_y=jerk_axis),
                *(
                    [
                        rrb.TimeSeriesView(
                            name="Optimizer: log10 Q and terms (floor -3), pso_iteration timeline",
                            origin="/pso",
                        )
                    ]
                    if optimizer
                    else []
                ),
                *(
                    [
                        rrb.TimeSeriesView(
                            name="Closed loop: planned arrival (s), predicted max Int per tick",
                            origin="/closed_loop/series",
                        ),
                        rrb.TextLogView(
                            name="Closed loop: decision per tick", origin="/closed_loop/decision"
                        ),
                    ]
                    if closed_loop
                    else []
                ),
                rrb.TextDocumentView(name="Summary", origin="/summary"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _time(t: Array) -> list[rr.TimeColumn]:
    return [rr.TimeColumn("time", duration=np.asarray(t, dtype=np.float64))]


def lift(points: Array, z: float = 0.0) -> Array:
    """(..., 2) -> (..., 3) at height z (m): the scene is drawn in 3D, looked at from above."""
    pts = np.asarray(points, dtype=np.float64)
    return np.concatenate((pts, np.full(pts.shape[:-1] + (1,), z)), axis=-1)


def _strips(
    rec, path: str, t: Array, strips: Array, colors, z: float = 0.05, radius: float = 0.08
) -> None:
    """One strip per time step; colors (3,) or (T, 3)."""
    colors = np.broadcast_to(np.asarray(colors, np.uint8), (len(t), 3))
    rr.send_columns(
        path,
        indexes=_time(t),
        columns=rr.LineStrips3D.columns(
            strips=list(lift(strips, z)), colors=colors, radii=np.full(len(t), radius)
        ),
        recording=rec,
    )


def _log_map(rec, ev: Evaluation) -> None:
    m = ev.scenario.map
    if m is None:
        return
    lines = [lift(lane.centerline) for lane in m.lanes]
    bounds = [lift(b) for lane in m.lanes for b in (lane.left, lane.right) if b is not None]
    if lines:
        rec.log(
            "world/map/lanes", rr.LineStrips3D(lines, colors=(70, 70, 70), radii=0.04), static=True
        )
    if bounds:
        rec.log(
            "world/map/boundaries", rr.LineStrips3D(bounds, colors=MAP, radii=0.06), static=True
        )
    if m.areas:
        closed = [lift(np.concatenate((a, a[:1]))) for a in m.areas]
        rec.log(
            "world/map/areas",
            rr.LineStrips3D(closed, colors=(110, 110, 110), radii=0.08),
            static=True,
        )


def _log_agents_and_pairs(rec, ev: Evaluation) -> None:
    """Every agent's trajectory, the ego's box and zone, and each pair (:func:`_log_pair`)."""
    sc = ev.scenario
    ego = sc.agent(ev.ego)
    any_overlap = np.zeros(ev.t.size, dtype=bool)
    for pair in ev.pairs:
        any_overlap[pair.steps] |= pair.overlap
    colors = opponent_colors(sc, ego.id)
    for agent in sc.agents:
        color = EGO if agent.id == ego.id else colors[agent.id]
        rec.log(
            f"world/agents/{entity(agent.id)}/trajectory",
            rr.LineStrips3D(
                [lift(np.stack((agent.x, agent.y), -1), 0.02)], colors=color, radii=0.05
            ),
            static=True,
        )
    _strips(
        rec,
        f"world/agents/{entity(ego.id)}/box",
        ev.t,
        boxes(ego.x, ego.y, ego.heading, ego.length, ego.width),
        EGO,
    )
    _strips(
        rec,
        f"world/zones/{entity(ego.id)}",
        ev.t,
        outlines(ev.ego_zone),
        np.where(any_overlap[:, None], OVERLAP, EGO),
    )
    for pair in ev.pairs:
        if pair.t.size:
            _log_pair(rec, pair, sc.agent(pair.other), colors[pair.other])


def _log_pair(rec, pair: PairResult, other: Agent, color: RGB) -> None:
    """One pair over its steps: the other's box and zone (red while they overlap),
    the intersection polygons, the gap segments and the Int(t) series."""
    name = entity(pair.other)
    z = pair.other_zone
    heading = np.asarray(z.theta)
    _strips(
        rec,
        f"world/agents/{name}/box",
        pair.t,
        boxes(np.asarray(z.cx), np.asarray(z.cy), heading, other.length, other.width),
        color,
    )
    _strips(
        rec,
        f"world/zones/{name}",
        pair.t,
        outlines(z),
        np.where(pair.overlap[:, None], OVERLAP, color),
    )
    r = pair.interaction
    shapes = {int(i): r.polygon(int(i)) for i in np.flatnonzero(pair.overlap)}
    shapes = {i: np.concatenate((p, p[:1])) for i, p in shapes.items() if len(p) >= 3}
    polys = list(shapes.values())
    has_poly = np.isin(np.arange(pair.t.size), list(shapes)).astype(int)
    if polys:
        rr.send_columns(
            f"world/pairs/{name}/polygon",
            indexes=_time(pair.t),
            columns=rr.LineStrips3D.columns(
                strips=[lift(q, 0.1) for q in polys],
                colors=[OVERLAP] * len(polys),
                radii=[0.15] * len(polys),
            ).partition(has_poly),
            recording=rec,
        )
    gap = ~pair.overlap
    segments = np.stack((r.n_v, r.n_o), axis=1)[gap]
    counts = gap.astype(int)
    if segments.size:
        rr.send_columns(
            f"world/pairs/{name}/gap",
            indexes=_time(pair.t),
            columns=rr.LineStrips3D.columns(
                strips=list(lift(segments, 0.1)),
                colors=[GAP_ON_DARK] * len(segments),
                radii=[0.06] * len(segments),
            ).partition(counts),
            recording=rec,
        )
        rr.send_columns(
            f"world/pairs/{name}/gap_points",
            indexes=_time(pair.t),
            columns=rr.Points3D.columns(
                positions=lift(segments.reshape(-1, 2), 0.1),
                radii=np.full(2 * len(segments), 0.25),
            ).partition(2 * counts),
            recording=rec,
        )
    rr.send_columns(
        f"int/{name}",
        indexes=_time(pair.t),
        columns=rr.Scalars.columns(scalars=pair.int),
        recording=rec,
    )
    rec.log(
        f"int/{name}",
        rr.SeriesLines(names=f"Int vs {pair.other}", colors=[color]),
        static=True,
    )


def _log_series(rec, ev: Evaluation) -> None:
    p = ev.params
    rr.send_columns(
        "int/zero",
        indexes=_time(ev.t),
        columns=rr.Scalars.columns(scalars=np.zeros(ev.t.size)),
        recording=rec,
    )
    rec.log("int/zero", rr.SeriesLines(colors=(128, 128, 128), names="0"), static=True)
    series = {
        "j_long": (ev.j_long, J_LONG),
        "j_lat": (ev.j_lat, J_LAT),
        "tau_plus": (np.full(ev.t.size, p.tau_long), THRESHOLD),
        "tau_minus": (np.full(ev.t.size, -p.tau_long), THRESHOLD),
    }
    labels = {"tau_plus": "+tau", "tau_minus": "-tau"}
    for name, (values, color) in series.items():
        rr.send_columns(
            f"jerk/{name}",
            indexes=_time(ev.t),
            columns=rr.Scalars.columns(scalars=values),
            recording=rec,
        )
        rec.log(
            f"jerk/{name}", rr.SeriesLines(colors=color, names=labels.get(name, name)), static=True
        )


def _log_measures(rec, ev: Evaluation) -> None:
    """The per-step series of the measures' table as ``ssm/<id>/<series>`` scalars
    (finite values only: inf, never touching, is no point on a plot)."""
    colors = opponent_colors(ev.scenario, ev.ego)
    for pair in ev.pairs:
        name = entity(pair.other)
        for series, values in pair.series.items():
            keep = np.isfinite(values)
            if not keep.any():
                continue
            rr.send_columns(
                f"ssm/{name}/{series}",
                indexes=_time(pair.t[keep]),
                columns=rr.Scalars.columns(scalars=values[keep]),
                recording=rec,
            )
            rec.log(
                f"ssm/{name}/{series}",
                rr.SeriesLines(names=f"{series} vs {pair.other}", colors=[colors[pair.other]]),
                static=True,
            )


MISSED = (236, 72, 153)  # pink: a contact between the samples that the samples missed


def _log_missed_contacts(rec, ev: Evaluation) -> None:
    """With ``continuous=True``: each contact the sampled Int missed, as a point on
    Int(t) at its time and both zones at that moment (the model between samples)."""
    p, sc = ev.params, ev.scenario
    ego = sc.agent(ev.ego)
    for pair in ev.pairs:
        if not pair.missed_contact:
            continue
        t, name = float(pair.first_contact_t), entity(pair.other)
        rec.set_time("time", duration=t)
        rec.log(f"int/{name}/missed", rr.Scalars(0.0))
        rec.log(
            f"int/{name}/missed",
            rr.SeriesPoints(colors=[MISSED], names=f"missed contact {pair.other}", marker_sizes=6),
            static=True,
        )
        zones = [
            lift(outline, 0.15)
            for agent in (ego, sc.agent(pair.other))
            for outline in outlines(zones_at(agent, [t], p))
        ]
        rec.log(f"world/contacts/{name}", rr.LineStrips3D(zones, colors=MISSED, radii=0.1))


def summary_markdown(ev: Evaluation, extra: str = "") -> str:
    o, worst = ev.objective, ev.worst
    rows = [
        ("C_safe", f"{ev.c_safe:.6g}"),
        (
            "max Int",
            f"{worst.max_int:.4g} (vs {worst.other} at t = {worst.t_max_int:.2f} s)"
            if worst
            else "-",
        ),
        *_measure_rows(ev),
        ("T_global", f"{ev.t_global:.3f} s"),
        ("C_longi / C_lat", f"{ev.c_longi:+.4f} / {ev.c_lat:+.4f} m/s³"),
        ("Q", f"{ev.q:.6g}"),
        (
            "Q terms",
            ", ".join(o.term_texts(lambda v: f"{v:.4g}")),
        ),
    ]
    table = "\n".join(f"| {k} | {v} |" for k, v in rows)
    return (
        f"# {ev.scenario.name}: ego {ev.ego}\n\n| criterion | value |\n|---|---|\n{table}\n\n"
        f"{extra}## Parameters\n\n```json\n{json.dumps(ev.params.to_dict(), indent=1)}\n```\n"
    )


def _measure_rows(ev: Evaluation) -> list[tuple[str, str]]:
    """The summary's rows of the measures' table: each one's worst pair."""
    rows = []
    for m in MEASURES:
        pairs = [p for p in ev.pairs if p.summary.get(m.key) is not None]
        if not pairs:
            continue
        p = min(pairs, key=lambda p: worst_first(m.key)(p.summary[m.key]))
        at = p.summary.get(m.at) if m.at else None
        where = f" (vs {p.other} at t = {at:.2f} s)" if at is not None else ""
        rows.append((m.label, f"{p.summary[m.key]:.4g} {m.unit}{where}"))
    return rows


def _log_optimization(rec, opt) -> None:
    hist = opt.history
    it = np.array([h.index for h in hist])
    index = [rr.TimeColumn("pso_iteration", sequence=it)]
    best = np.array([h.best_value for h in hist])
    spread = np.array([float(np.mean(np.std(h.positions, axis=0))) for h in hist])
    o = opt.best_terms.terms  # the best particle's terms of Q, floored for the log scale

    terms = [
        (f"pso/terms/{t.key}", f"log10 {t.symbol}", log10_floored(t.of(o)), TERM_COLORS[t.key])
        for t in TERMS
    ]
    for path, label, column, color in (
        ("pso/best_q", "log10 best Q", log10_floored(best), BEST_Q),
        ("pso/spread", "swarm spread (m/s)", spread, THRESHOLD),
        *terms,
    ):
        rr.send_columns(
            path, indexes=index, columns=rr.Scalars.columns(scalars=column), recording=rec
        )
        rec.log(path, rr.SeriesLines(names=label, colors=[color]), static=True)
    tracks = [opt.best_track(k) for k in range(len(hist))]
    rr.send_columns(
        "world/pso/best_track",
        indexes=index,
        columns=rr.LineStrips3D.columns(
            strips=[lift(np.stack((a.x, a.y), -1), 0.03) for a in tracks],
            colors=[OPTIMIZED] * len(tracks),
            radii=[0.08] * len(tracks),
        ),
        recording=rec,
    )
    p = opt.problem.params
    zones, counts = [], []
    for a in tracks:
        k = np.arange(0, a.t.size, 10)
        z = safety_zone(
            a.x[k], a.y[k], a.heading[k], a.speed[k], *p.footprint(a), p.ttc_th, p.d_safe
        )
        zones.extend(lift(outlines(z, 32), 0.03))
        counts.append(k.size)
    rr.send_columns(
        "world/pso/best_zones",
        indexes=index,
        columns=rr.LineStrips3D.columns(
            strips=zones, colors=[OPTIMIZED] * len(zones), radii=[0.04] * len(zones)
        ).partition(counts),
        recording=rec,
    )
    before = opt.before.scenario.agent(opt.before.ego)
    rec.log(
        "world/agents/original_ego/trajectory",
        rr.LineStrips3D(
            [lift(np.stack((before.x, before.y), -1), 0.02)], colors=(150, 150, 255), radii=0.04
        ),
        static=True,
    )


def _log_replay(rec, replay) -> None:
    """A closed-loop replay (closed_loop/loop.py): per tick, on the timelines
    ``tick`` (its index) and ``time`` (its time, so the plan in force shows at
    every moment), the plan, each opponent's prediction, the decision (a change
    of mind named first, at level WARN), the planned arrival and the predicted
    max Int."""
    from .closed_loop.loop import stances

    colors = opponent_colors(replay.scenario, replay.scenario.ego)
    oracle = " (the logged futures: an oracle prediction)" if replay.prediction == "log" else ""
    changes = {st.index: st for st in stances(replay.ticks)[1:]}
    for tk in replay.ticks:
        rec.set_time("tick", sequence=tk.index)
        rec.set_time("time", duration=tk.t)
        rec.log(
            "world/closed_loop/plan",
            rr.LineStrips3D(
                [lift(np.stack((tk.plan.x, tk.plan.y), -1), 0.06)],
                colors=tint(EGO, 0.45),
                radii=0.1,
            ),
        )
        for other in colors:
            pred = tk.predictions.get(other)
            strips = [lift(np.stack((pred.x, pred.y), -1), 0.06)] if pred is not None else []
            rec.log(
                f"world/closed_loop/predictions/{entity(other)}",
                rr.LineStrips3D(strips, colors=tint(colors[other], 0.45), radii=0.1),
            )
        flip = changes.get(tk.index)
        rec.log(
            "closed_loop/decision",
            rr.TextLog(
                f"t = {tk.t:.1f} s, predicting {replay.prediction}{oracle}: "
                + (f"changed its mind ({flip.change()}). " if flip else "")
                + tk.decision.sentence(),
                level="WARN" if flip else "INFO",
            ),
        )
        if tk.arrival is not None:
            rec.log("closed_loop/series/arrival", rr.Scalars(tk.arrival))
        if tk.decision.max_int is not None:
            rec.log("closed_loop/series/max_int", rr.Scalars(tk.decision.max_int))
    rec.reset_time()
    for path, label, color in (
        ("closed_loop/series/arrival", "planned arrival (s)", EGO),
        ("closed_loop/series/max_int", "predicted max Int", OVERLAP),
    ):
        rec.log(path, rr.SeriesLines(names=label, colors=[color]), static=True)


def replay_markdown(replay) -> str:
    """The summary's closed-loop section: what the loop did and the comparison."""
    from .closed_loop.loop import ASSUMES, BASELINE_IS, COMPARED

    def num(v: float | None, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    rows = "\n".join(
        f"| {name} | {num(r['arrival'], '.2f')} | {num(r['max_int'], '.4g')} | "
        f"{num(r['q'], '.4g')} | {'yes' if r['contact'] else 'no'} | {r['decision']} |"
        for name, r in ((COMPARED[k], r) for k, r in replay.comparison().items())
    )
    return (
        f"## Closed loop\n\n{replay.describe()}\n\n| track | arrival (s) | max Int | "
        f"Q | contact | decision |\n|---|---|---|---|---|---|\n{rows}\n\nAgainst the logged "
        f"opponents; open-loop optimum: {BASELINE_IS}. The loop {ASSUMES} "
        "(docs/closed-loop.md).\n\n"
    )


def record(
    ev: Evaluation,
    path: str | Path,
    *,
    optimization=None,
    replay=None,
    overwrite: bool = False,
) -> Path:
    """Write ``ev`` (the optimized run's evaluation if ``optimization`` is given,
    the executed track's if ``replay``, a closed-loop :class:`Replay`) to ``path``.

    Refuses to replace an existing file unless ``overwrite`` (FileExistsError).
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; refusing to overwrite it")
    rec = rr.RecordingStream("trajeval-viz", recording_id=str(uuid.uuid4()))
    tmp = path.with_name(path.name + ".part")
    rec.save(
        tmp,
        default_blueprint=blueprint(
            ev, optimizer=optimization is not None, closed_loop=replay is not None
        ),
    )
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _log_map(rec, ev)
    _log_agents_and_pairs(rec, ev)
    _log_series(rec, ev)
    _log_measures(rec, ev)
    _log_missed_contacts(rec, ev)
    extra = ""
    if optimization is not None:
        _log_optimization(rec, optimization)
        d = optimization.to_dict()
        extra = (
            f"## Optimization\n\n{optimization.describe()}\n\n"
            "| | before | after |\n|---|---|---|\n"
            + "\n".join(
                f"| {k} | {d['before'][k]:.6g} | {d['after'][k]:.6g} |"
                for k in d["after"]
                if d["before"][k] is not None and d["after"][k] is not None
            )
            + f"\n\nstop {d['stop_duration']:.1f} s, {d['evaluations']} evaluations, "
            f"{d['wall_time_s']:.2f} s, seed {d['seed']}\n\n"
        )
    if replay is not None:
        _log_replay(rec, replay)
        extra += replay_markdown(replay)
    rec.log(
        "summary",
        rr.TextDocument(summary_markdown(ev, extra), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    rec.flush()
    rec.disconnect()
    tmp.replace(path)
    return path

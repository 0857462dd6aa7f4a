"""Named moments of an evaluation (first overlap, worst Int, closest gap, comfort
peaks) and a warning when the jerks of a recorded track are noise-dominated.

The debugger marks these moments on its plots and jumps to them; they are
facts of the :class:`~trajeval_viz.evaluation.Evaluation`, computed here once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .comfort import jerks
from .evaluation import Evaluation, smoothed_motion
from .measures import MEASURES, worst_first

NOISE_RATE = 2.0  # sign changes per second of a jerk beyond which it is called noise


@dataclass(frozen=True)
class Moment:
    """A time worth jumping to. key: stable name; label: short words; t: s;
    other: the opponent involved (None for comfort peaks); text: what happens."""

    key: str
    label: str
    t: float
    other: str | None
    text: str


def named_moments(ev: Evaluation) -> list[Moment]:
    """The evaluation's moments in time order: the first overlap of any pair, the
    worst Int, the first contact between the samples (``continuous=True``), the
    closest gap (smallest D over separated steps), the worst value over the
    pairs of each measure of the table that names a moment (min TTC, min PET) and
    the peaks of |j_long| and |j_lat|."""
    out = []
    first = [(p.t[np.argmax(p.overlap)], p) for p in ev.pairs if p.overlap.any()]
    if first:
        t, p = min(first, key=lambda v: v[0])
        i = int(np.argmax(p.overlap))
        out.append(Moment("first_overlap", "1st overlap", float(t), p.other, f"{p.int[i]:.3g} m²"))
    worst = ev.worst
    if worst is not None:
        unit = "m²" if worst.max_int > 0 else "m"
        out.append(
            Moment(
                "worst_int",
                "worst Int",
                worst.t_max_int,
                worst.other,
                f"{worst.max_int:.3g} {unit}",
            )
        )
    contacts = [(p.first_contact_t, p) for p in ev.pairs if p.first_contact_t is not None]
    if contacts:  # continuous=True: the first touch between the samples
        t, p = min(contacts, key=lambda v: v[0])
        what = "missed by the samples" if p.missed_contact else "seen by the samples"
        out.append(Moment("first_contact", "1st contact", float(t), p.other, what))
    gaps = [(float(-p.int[i]), i, p) for p in ev.pairs for i in _closest_separated(p)]
    if gaps:
        d, i, p = min(gaps, key=lambda v: v[0])
        out.append(Moment("closest_gap", "closest gap", float(p.t[i]), p.other, f"{d:.3g} m"))
    for m in MEASURES:
        if m.moment is None:
            continue
        reached = [p for p in ev.pairs if p.summary.get(m.at) is not None]
        if reached:
            p = min(reached, key=lambda p: worst_first(m.key)(p.summary[m.key]))
            value = p.summary[m.key]
            out.append(Moment(m.key, m.moment, p.summary[m.at], p.other, f"{value:.3g} {m.unit}"))
    for key, name, j in (("peak_j_long", "j_long", ev.j_long), ("peak_j_lat", "j_lat", ev.j_lat)):
        k = int(np.argmax(np.abs(j)))
        if abs(j[k]) < 1e-6:  # no jerk at all: nothing to point at
            continue
        out.append(Moment(key, name, float(ev.t[k]), None, f"{j[k]:+.3g} m/s³"))
    return sorted(out, key=lambda m: m.t)


def _closest_separated(p) -> list[int]:
    """The step of a pair's smallest gap D over its separated steps (none if always overlapping)."""
    sep = np.flatnonzero(~p.overlap)
    return [int(sep[np.argmax(p.int[sep])])] if sep.size else []


def jerk_noise_warning(ev: Evaluation) -> str | None:
    """A sentence when the ego's jerks look like differentiated noise, else None.

    A jerk is called noise-dominated when it changes sign more than
    :data:`NOISE_RATE` times per second (positions differentiated three times
    oscillate; a planned profile changes sign a few times per manoeuvre) and its
    peak exceeds its threshold. The sentence says what smoothing would change:
    the recorded speed and course Savitzky-Golay filtered with the evaluation's
    window (or twice it plus one, when already smoothed) and order. Needs a
    uniform time grid; None otherwise.
    """
    p = ev.params
    steps = np.diff(ev.t)
    if steps.size < 2 or steps.max() > 1.01 * steps.min():
        return None
    rate = {
        name: np.count_nonzero(np.diff(np.sign(j)) != 0) / max(ev.t_global, 1e-9)
        for name, j in (("j_long", ev.j_long), ("j_lat", ev.j_lat))
    }
    tau = {"j_long": p.tau_long, "j_lat": p.tau_lat}
    peak = {"j_long": float(np.abs(ev.j_long).max()), "j_lat": float(np.abs(ev.j_lat).max())}
    noisy = [n for n in rate if rate[n] > NOISE_RATE and peak[n] > tau[n]]
    if not noisy:
        return None
    window = p.savgol_window if p.smoothing == "none" else 2 * p.savgol_window + 1
    window = min(window, ev.t.size if ev.t.size % 2 else ev.t.size - 1)
    lines = [f"{n}: {rate[n]:.1f} sign changes/s, noise of differentiated positions" for n in noisy]
    if window > p.savgol_order:  # the evaluation's own smoothing, with that window
        agent = ev.scenario.agent(ev.ego)
        smoothed = replace(p, smoothing="savgol", savgol_window=window)
        speed, course = smoothed_motion(agent, smoothed, ev.scenario.source)
        j = dict(zip(("j_long", "j_lat"), jerks(agent.t, speed, course), strict=True))
        c_now = {"j_long": ev.c_longi, "j_lat": ev.c_lat}
        changes = [
            f"max |{n}| {peak[n]:.3g} → {np.abs(j[n]).max():.3g} m/s³ "
            f"(margin {c_now[n]:+.3g} → {np.abs(j[n]).max() - tau[n]:+.3g})"
            for n in noisy
        ]
        lines.append(f"savgol ({window}, {p.savgol_order}) would give " + ", ".join(changes))
    return "; ".join(lines) + "."


def missed_contact_warning(ev: Evaluation) -> str | None:
    """A sentence when the continuous check found contacts the sampled Int missed
    (``continuous=True``), else None."""
    missed = [p for p in ev.pairs if p.missed_contact]
    if not missed:
        return None
    first = min(missed, key=lambda p: p.first_contact_t)
    return (
        f"the zones touch between the samples, where the sampled Int is negative on both "
        f"sides: {len(missed)} opponent(s), first {first.other} at t = "
        f"{first.first_contact_t:.3f} s (sup Int {first.sup_int:.4g})"
    )

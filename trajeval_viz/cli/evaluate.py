"""``trajeval-viz evaluate``: the table, JSON or CSV of one evaluation."""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys

from ..measures import MEASURES
from . import common

HELP = "evaluate the ego against every other agent"
DESCRIPTION = (
    "Int(t) of the ego against each other agent, the ego's jerk comfort, T_global, C_safe and Q."
)


def run(args: argparse.Namespace) -> int:
    sc = common.load_with_overrides(args)
    common.check_against(sc, args.against)
    ev = common.evaluate_noting(sc, args.against)
    noise = common.warn_noise(ev)
    if args.format == "json":
        json.dump(ev.to_dict() | {"jerk_noise_warning": noise}, sys.stdout, indent=1)
        print()
    elif args.format == "csv":
        write_csv_rows(ev, sys.stdout)
    else:
        print(format_table(ev))
    return 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz evaluate``."""
    common.scenario_options(p)
    common.against_option(p)
    p.add_argument(
        "--format",
        choices=["table", "json", "csv"],
        default="table",
        help="table for reading, json (documented keys) or csv (the batch columns); default table",
    )


def write_csv_rows(ev, stream) -> None:
    """``evaluate --format csv``: the batch columns, one row per pair (one row with
    ``other`` empty when the ego has no opponent, as in a batch)."""
    from ..batch import COLUMNS, nothing_row, pair_rows

    writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")
    writer.writeheader()
    name = ev.scenario.name
    writer.writerows(pair_rows(ev, name) or [nothing_row(ev, name)])


def format_table(ev) -> str:
    """The human-readable report: one row per pair, then the ego's criteria."""
    p = ev.params
    lines = [
        f"scenario {ev.scenario.label}  ego {ev.ego}  method {p.method} (N={p.samples})  "
        f"ttc_th {p.ttc_th} s  d_safe {p.d_safe} m",
        "",
    ]
    kind = max([4] + [len(pr.other_type) for pr in ev.pairs])  # the type column's width
    header = (
        f"{'other':>16} {'type':<{kind}} {'max Int':>11} {'at t (s)':>9} {'min gap (m)':>12} "
        f"{'overlap (s)':>12} {'C_safe':>11}"
    )
    cont = p.continuous  # continuous=true: the exact Int between samples, and missed contacts
    if cont:
        header += f" {'sup Int':>11} {'contact (s)':>11} {'missed':>6}"
    shown = [m for m in MEASURES if p.measures]  # the surrogate safety measures' columns
    heads = [f"{m.label} ({m.unit})" for m in shown]
    header += "".join(f" {h:>{max(len(h), 9)}}" for h in heads)
    lines += [header, "-" * len(header)]
    for pr in sorted(ev.pairs, key=lambda r: -1e300 if r.max_int is None else -r.max_int):
        row = (
            f"{pr.other:>16} {pr.other_type:<{kind}} {common.num(pr.max_int):>11} "
            f"{common.num(pr.t_max_int, 1):>9} "
            f"{common.num(pr.min_gap):>12} {pr.overlap_s:>12.1f} {common.num(pr.c_safe):>11}"
        )
        if cont:
            missed = "MISSED" if pr.missed_contact else "-"
            row += f" {common.num(pr.sup_int):>11} {common.num(pr.first_contact_t):>11} {missed:>6}"
        row += "".join(
            f" {common.num(pr.summary.get(m.key)):>{max(len(h), 9)}}"
            for m, h in zip(shown, heads, strict=True)
        )
        lines.append(row)
    if not ev.pairs:
        lines.append(f"{'(no opponents)':>16}")
    jl, jt = abs(ev.j_long).max(), abs(ev.j_lat).max()
    o = ev.objective
    lines += [
        "",
        f"ego comfort   max|j_long| {jl:.3f} m/s^3  C_longi {ev.c_longi:+.3f}   "
        f"max|j_lat| {jt:.3f} m/s^3  C_lat {ev.c_lat:+.3f}   (tau {p.tau_long}/{p.tau_lat})",
        f"efficiency    T_global {ev.t_global:.2f} s",
        f"safety        C_safe {common.num(ev.c_safe)}"
        + (f"  (worst: {ev.worst.other} at t = {ev.worst.t_max_int:.1f} s)" if ev.worst else ""),
        f"objective     Q {common.num(ev.q)} = " + " + ".join(o.term_texts(common.num, plain=True)),
        "",
        *legend(ev),
        "",
        f"why: {ev.explain()}",
    ]
    return "\n".join(lines)


def legend(ev) -> list[str]:
    """The key to the table: Int's sign and units, min gap, and why C_safe can be huge."""
    from ..limits import MAX_EXPONENT
    from ..safety.shaping import beta

    b = ev.params.beta
    pad = " " * 14

    def shaped(area: float) -> str:
        return common.num(float(beta(area, b.M, b.p, b.alpha)), 0)

    lines = [
        "key           Int: the zones' overlap in m^2 when > 0, minus their gap in m when < 0",
        f"{pad}min gap: the gap at the closest, 0 once the zones overlap",
        f"{pad}C_safe = beta(max Int): M exp(p Int / M) for an overlap (M {b.M:g}, p {b.p:g}), "
        "exponential by design:",
        f"{pad}1 m^2 gives {shaped(1.0)}, 10 m^2 {shaped(10.0)}, saturating at "
        f"{b.M * math.exp(MAX_EXPONENT):.1e}; below M for a gap",
    ]
    worst = ev.worst
    if worst is not None and worst.max_int > 0:
        a = worst.max_int
        how = (
            f"{b.M:g} exp({b.p:g} x {a:.4g} / {b.M:g})"
            if b.p * a / b.M <= MAX_EXPONENT
            else "saturated"
        )
        lines.append(
            f"{pad}here {common.num(worst.c_safe)} = {how}: {worst.other}'s overlap of {a:.4g} m^2"
        )
    return lines

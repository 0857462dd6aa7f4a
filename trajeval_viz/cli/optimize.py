"""``trajeval-viz optimize``: the swarm on Q, its summary and the optimized scenario."""

from __future__ import annotations

import argparse
import json
import sys

from ..limits import MAX_EVALUATIONS, MAX_ITERATIONS, MAX_PARTICLES, PATIENCE
from . import common

HELP = "optimize the ego's speed profile (PSO on Q)"
DESCRIPTION = (
    "Minimize Q = w1*T_global + w2*C_safe + psi(C_longi) + "
    "psi(C_lat) over the ego's speed profile along its path."
)


def run(args: argparse.Namespace) -> int:
    from ..scenario import save_native

    common.check_swarm(args.particles, args.iterations)
    common.check_seed(args.seed)
    if args.out:
        common.check_output(args.out, "--out", args.force)
    sc = common.load_with_overrides(args)
    common.check_swarm(args.particles, args.iterations, sc.params.planning_steps)
    res = common.run_swarm(sc, particles=args.particles, iterations=args.iterations, seed=args.seed)
    noise = common.warn_noise(res.before)  # the recorded track's jerks, not the plan's
    if args.out:
        save_native(res.scenario, args.out, overwrite=args.force)
    if args.format == "json":
        json.dump(res.to_dict() | {"jerk_noise_warning": noise}, sys.stdout, indent=1)
        print()
    else:
        d = res.to_dict()
        rows = [
            ("max Int", "max_int"),
            ("C_safe", "c_safe"),
            ("T_global (s)", "t_global"),
            ("C_longi (m/s^3)", "c_longi"),
            ("C_lat (m/s^3)", "c_lat"),
            ("Q", "q"),
            ("v_min (m/s)", "v_min"),
        ]
        print(
            f"scenario {sc.label}  ego {sc.ego}  seed {args.seed}  {args.particles} particles x "
            f"{res.iterations_run} iterations\nswarm {res.stopped()}"
        )
        print(f"\n{'':>16} {'before':>12} {'after':>12}")
        for label, key in rows:
            print(
                f"{label:>16} {common.num(d['before'][key]):>12} {common.num(d['after'][key]):>12}"
            )
        print(
            f"\nstop {d['stop_duration']:.1f} s   {d['evaluations']} evaluations in "
            f"{d['wall_time_s']:.2f} s" + (f"   wrote {args.out}" if args.out else "")
        )
        print(f"\n{res.describe()}")
    if res.certificate and res.certificate.status == "failed":  # looks safe, is not: say so
        print(f"trajeval-viz: warning: {res.certificate.sentence()}", file=sys.stderr)
    common.warn_goal(res)
    return 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz optimize``."""
    common.scenario_options(p)
    common.seed_option(p)
    p.add_argument(
        "--particles",
        type=int,
        default=40,
        help=f"swarm size, 2..{MAX_PARTICLES} (default 40)",
    )
    p.add_argument(
        "--iterations",
        type=int,
        default=60,
        help=f"iteration budget, 1..{MAX_ITERATIONS}; the swarm stops earlier after "
        f"{PATIENCE} iterations without improvement, and says so (default 60; at most "
        f"{MAX_EVALUATIONS:,} particles x (iterations + 1))",
    )
    p.add_argument(
        "--format",
        choices=["table", "json"],
        default="table",
        help="the summary on stdout: table, or json (before/after figures, not the "
        "scenario: that goes to --out); default table",
    )
    p.add_argument(
        "--out",
        metavar="FILE.json",
        help="also write the scenario with the optimized ego track (native JSON) to this "
        "file (default: none)",
    )
    p.add_argument(
        "--force", action="store_true", help="overwrite --out if it exists (default: refuse)"
    )

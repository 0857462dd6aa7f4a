"""``trajeval-viz export``: an MP4, GIF or HTML replay of a playback."""

from __future__ import annotations

import argparse

from . import common

HELP = "write a playback: MP4 video, GIF, or a self-contained HTML replay"
DESCRIPTION = (
    "The scene as the debugger draws it, the Int(t) strip and the decision, "
    "one frame every 1/FPS s of playback (docs/export.md)."
)


def run(args: argparse.Namespace) -> int:
    from .. import export as ex

    try:  # every check before the scenario is read
        suffix = ex.check_format(args.out)
        ex.check_fps(args.fps, suffix)
        size = ex.parse_size(args.size) if args.size else None
        ex.check_output(args.out, args.force)
        common.check_seed(args.seed)
        if args.track not in ex.TRACKS:
            raise ex.ExportError(f"--track {args.track}: not one of {', '.join(ex.TRACKS)}")
        own: list = []
        sc = common.load_with_overrides(args, keep=own)
        common.check_against(sc, args.against)
        if args.track == "original":  # the others' tracks are known only once computed
            ex.clip_times(sc.agent(sc.ego).t, args.t_from, args.t_to, args.fps)
        swarm = lambda s: common.run_swarm(s, seed=args.seed)  # noqa: E731
        clip = ex.track_clip(sc, args.track, args.against, swarm, base_params=own[0])
        with common.still_working(f"writing {args.out}"):
            out = ex.write(
                clip,
                args.out,
                t_from=args.t_from,
                t_to=args.t_to,
                fps=args.fps,
                size=size,
                overwrite=args.force,
            )
    except ex.ExportError as err:
        raise common.CliError(str(err)) from None
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz export``."""
    common.scenario_options(p)
    p.add_argument(
        "--out", required=True, metavar="FILE", help="FILE.mp4, FILE.gif or FILE.html (required)"
    )
    common.against_option(p)
    p.add_argument(
        "--from", dest="t_from", type=float, metavar="T", help="start (s; default: the track's)"
    )
    p.add_argument(
        "--to", dest="t_to", type=float, metavar="T", help="end (s; default: the track's)"
    )
    p.add_argument(
        "--fps",
        type=float,
        default=10.0,
        help="frames per second of playback, up to 60 (default 10)",
    )
    p.add_argument(
        "--size", metavar="WxH", help="frame size, even numbers (default 1280x720; a GIF 800x450)"
    )
    p.add_argument(
        "--track",
        default="original",
        metavar="original|optimized|closed-loop",
        help="the ego track shown: as recorded, the swarm's best (--seed), or closed-loop "
        "(default original)",
    )
    common.seed_option(p, "optimizer seed")
    p.add_argument("--force", action="store_true", help="overwrite --out (default: refuse)")

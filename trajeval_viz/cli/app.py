"""``trajeval-viz app``: the debugger's server, after every check of its options."""

from __future__ import annotations

import argparse
import math

from . import common

HELP = "start the interactive debugger (a local web app)"
DESCRIPTION = "Serve the viser debugger and print its URL."


def run(args: argparse.Namespace) -> int:
    from ..scenario import load_scenario
    from ..scenario.load import bundled

    if not 0 <= args.port <= 65535:
        raise common.CliError(f"--port must be in 0..65535 (0: any free port), got {args.port}")
    path = args.scenario or common.default_scenario()
    options = {} if args.choice is None else {"scenario": args.choice}
    sc = load_scenario(path, **options)  # a bad file: one line, before any server starts
    if args.ego is not None:
        sc.agent(args.ego, "--ego")
    common.check_against(sc, args.against)
    if args.time is not None:
        _check_time(args.time, sc.agent(args.ego or sc.ego).t)
    check_listen(args.host, args.port)
    try:
        from trajeval_viz_app import run as serve
    except ImportError as err:
        raise common.CliError(
            f"the debugger UI is not installed ({err}); reinstall trajeval-viz"
        ) from None
    path = bundled(path) or path
    try:
        serve(
            path,
            host=args.host,
            port=args.port,
            ego=args.ego,
            against=args.against,
            at=args.time,
            options=options,
        )
    except OSError as err:  # the port taken between the check and the start
        raise common.CliError(f"--port: {err}") from None
    return 0


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``trajeval-viz app``."""
    common.scenario_argument(
        p, "scenario file (any format evaluate reads); default: the bundled intersection_yield.json"
    )
    p.add_argument(
        "--host", default="127.0.0.1", help="address or name to listen on (default 127.0.0.1)"
    )
    p.add_argument(
        "--port",
        type=int,
        default=8080,
        help="port, 0 for any free one; a port in use is refused (default 8080)",
    )
    p.add_argument("--ego", help="ego agent id (default: the scenario's)")
    common.against_option(p, "show only these opponents (default: all)")
    p.add_argument(
        "--time",
        type=float,
        help="open at this time (s, within the ego's track; default: the worst interaction)",
    )
    common.choice_option(p)


def _check_time(at: float, t) -> None:
    """--time must be a finite time within the ego's track ``t`` (s)."""
    t0, t1 = float(t[0]), float(t[-1])
    if not math.isfinite(at):
        raise common.CliError(f"--time {at:g}: not a finite time")
    if not t0 <= at <= t1:
        raise common.CliError(f"--time {at:g}: outside the ego's track, {t0:g}..{t1:g} s")


def check_listen(host: str, port: int) -> None:
    """Resolve ``host`` and bind ``port`` on it once, so a bad address or a port in
    use is a one-line error before the server starts (a busy port is refused, not
    moved). Numeric addresses are never looked up by name."""
    import errno
    import ipaddress
    import socket

    if host.replace(".", "").isdigit():
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            raise common.CliError(f"--host {host}: not a valid IPv4 address") from None
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except (socket.gaierror, UnicodeError) as err:
        raise common.CliError(f"--host {host}: cannot resolve it ({err})") from None
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server does
        try:
            probe.bind(address)
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                raise common.CliError(
                    f"--port {port}: already in use on {host}; choose another (0: any free port)"
                ) from None
            raise common.CliError(f"--host {host}: cannot listen on it ({err.strerror})") from None

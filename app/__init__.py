"""The trajeval-viz debugger: a viser web app (UI only; every number comes from
``trajeval_viz``). Installed as the package ``trajeval_viz_app`` (this folder is
``app/`` in the repository), started by ``trajeval-viz app``."""

from __future__ import annotations

import time
from pathlib import Path

from .gui import DebuggerApp
from .session import Session


def start(
    scenario: str | Path,
    host: str = "127.0.0.1",
    port: int = 8080,
    *,
    ego: str | None = None,
    against: str | list[str] | None = None,
    at: float | None = None,
    options: dict | None = None,
) -> DebuggerApp:
    """Open ``scenario`` (optionally with an ego, opponents and a start time ``at`` in
    s) and serve the debugger (returns once the server is up); ``options`` go to
    ``load_scenario`` (e.g. ``scenario=`` of a Waymo file). A port that is taken is
    an OSError: viser would silently move to the next one."""
    app = DebuggerApp(
        Session.open(scenario, ego=ego, against=against, time=at, **(options or {})),
        host=host,
        port=port,
    )
    if port and app.server.get_port() != port:
        app.close()
        raise OSError(f"port {port} is in use")
    return app


def run(scenario: str | Path, host: str = "127.0.0.1", port: int = 8080, **options) -> None:
    """Serve until interrupted."""
    app = start(scenario, host, port, **options)
    print(f"trajeval-viz debugger on {app.url}  (Ctrl+C to stop)", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        app.close()


__all__ = ["DebuggerApp", "Session", "run", "start"]

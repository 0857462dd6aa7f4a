"""The debugger's panels, one module each: what it shows and what its controls do.

A panel never calls nor imports another: what several read is in ``app.shared``
and what one asks of another is an event on ``app.events`` (``events.py``);
tests/test_layout.py checks it."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..gui import DebuggerApp
    from ..session import Session
    from ..worker import Run


class Panel:
    """A part of the GUI built inside the current container. Hooks, all optional:
    ``sync`` sets controls from the session (callbacks muted), ``refresh`` shows a
    new evaluation, ``start``/``stop`` run and end its background work."""

    def __init__(self, app: DebuggerApp):
        self.app = app
        self.gui = app.server.gui

    @property
    def s(self) -> Session:
        return self.app.s

    def sync(self) -> None:
        pass

    def refresh(self) -> None:
        pass

    def start(self) -> None:
        pass

    def stop(self) -> None:
        pass


class RunHooks:
    """The hooks of a panel whose background work is one :class:`~..worker.Run`,
    ``self.run`` (made by the panel): its state, served and stopped with the app.
    Listed before ``Panel`` among the panel's bases."""

    run: Run

    @property
    def state(self) -> str:
        """idle, running, done, cancelled or failed."""
        return self.run.state

    def start(self) -> None:
        self.run.serve()

    def stop(self) -> None:
        self.run.stop()

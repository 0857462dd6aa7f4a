"""Background work where only the latest request matters (the Compare tab, the
other method's max Int, the live re-optimization's rounds): requests made while
it runs collapse into one rerun; and a tab's run in the background with its
start, cancel and stated progress (the Optimize and Closed loop tabs)."""

from __future__ import annotations

import html
import sys
import threading
import traceback
from collections.abc import Callable


class LatestWins:
    """Runs ``fn()`` in a daemon thread after each :meth:`request`; ``on_error`` gets
    any exception (the thread keeps serving)."""

    def __init__(self, fn: Callable[[], None], on_error: Callable[[Exception], None]):
        self.fn, self.on_error = fn, on_error
        self.due = threading.Event()
        self.idle = threading.Event()
        self.idle.set()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self.due.set()
        if self._thread.is_alive():
            self._thread.join(timeout=30)

    def request(self) -> None:
        with self._lock:
            self.idle.clear()
            self.due.set()

    def wait(self, timeout: float = 30.0) -> bool:
        """Until every request so far has been served (for tests and pictures)."""
        return self.idle.wait(timeout)

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.due.wait()
            if self._stop.is_set():
                return
            self.due.clear()
            try:
                self.fn()
            except Exception as err:  # noqa: BLE001 - report, keep serving
                traceback.print_exc(file=sys.stderr)
                self.on_error(err)
            with self._lock:
                if not self.due.is_set():
                    self.idle.set()


STATES = {  # a background run's state: (background, text colour, progress bar colour)
    "idle": ("#f3f4f6", "#374151", "gray"),
    "running": ("#dbeafe", "#1e3a8a", "blue"),
    "done": ("#dcfce7", "#14532d", "green"),
    "unsafe": ("#ffedd5", "#7c2d12", "orange"),  # done, on a plan that is not safe
    "cancelled": ("#fef3c7", "#78350f", "yellow"),
    "failed": ("#fee2e2", "#7f1d1d", "red"),
}

STATE_TITLES = {"unsafe": "Done"}  # the status line's first word where it is not the state's


class Run:
    """A tab's run in the background (the swarm, a closed-loop replay) and its
    state as the tab shows it. ``fn(generation)`` runs on a :class:`LatestWins`
    worker after each :meth:`start`; a newer start or :meth:`cancel` supersedes
    the run in flight, which its progress callback learns from
    :meth:`superseded`; an exception it raises is shown as failed. :meth:`show`
    states the state (idle, running, done, unsafe: done on a plan that is not
    safe, cancelled, failed) in the status line
    in its colours, the progress bar (animated while running, visible in the
    states ``bar_in``), Run disabled and Cancel shown while it runs."""

    def __init__(
        self,
        fn: Callable[[int], None],
        handles: tuple,
        bar_in: tuple[str, ...],
    ):
        self.status, self.progress, self.run_btn, self.cancel_btn = handles
        self.bar_in = bar_in
        self.state = "idle"
        self.generation = 0  # the current run's
        self.cancelled = -1  # the generation cancel() stopped
        self.stopped = threading.Event()  # the app closes
        self.requested = 0  # the generation of the latest start
        self.worker = LatestWins(lambda: fn(self.requested), self.failed)

    def serve(self) -> None:
        """Start the worker thread (the panel's start hook)."""
        self.worker.start()

    def start(self) -> None:
        """A new run (the one in flight, if any, is superseded)."""
        self.generation += 1
        self.requested = self.generation
        self.worker.request()

    def cancel(self) -> None:
        self.cancelled = self.generation
        self.generation += 1

    def superseded(self, generation: int) -> bool:
        """Whether the run ``generation`` should stop: a newer start, a cancel, the
        app closing."""
        return generation != self.generation or self.stopped.is_set()

    def was_cancelled(self, generation: int) -> bool:
        """Whether the run ``generation`` was stopped by Cancel (not by a newer
        start nor by the app closing)."""
        return generation == self.cancelled and not self.stopped.is_set()

    @property
    def busy(self) -> bool:
        return not self.worker.idle.is_set()

    def wait(self, timeout: float = 30.0) -> bool:
        """Until the runs requested so far are over (for tests and pictures)."""
        return self.worker.wait(timeout)

    def stop(self) -> None:
        self.stopped.set()
        self.generation += 1
        self.worker.stop()

    def failed(self, err: Exception) -> None:
        """State a run's exception: its type and message."""
        self.show("failed", html.escape(f"{type(err).__name__}: {err}"))

    def show(self, state: str, text: str) -> None:
        """Put the tab in ``state``: its colours, the progress bar, the buttons."""
        self.state = state
        bg, fg, bar = STATES[state]
        self.status.content = (
            f'<div class="tv-status" style="background:{bg};color:{fg}">'
            f"<b>{STATE_TITLES.get(state, state.capitalize())}</b>: {text}</div>"
        )
        self.progress.animated = state == "running"
        self.progress.color = bar
        self.progress.visible = state in self.bar_in
        self.run_btn.disabled = state == "running"
        self.cancel_btn.visible = state == "running"

"""Background work where only the latest request matters (the Compare tab, the
other method's max Int, the live re-optimization's rounds): requests made while
it runs collapse into one rerun."""

from __future__ import annotations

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

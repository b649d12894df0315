"""A panel's background job (Learn, Encounter replay): its worker thread, its cancel event, and
the progress bar and status line it reports to. One piece for every such panel."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any


class BackgroundJob:
    """Mixin: call :meth:`_init_job` in ``__init__`` and give the panel ``progress`` (a viser progress
    bar) and ``status`` (a markdown handle). :attr:`PROGRESS_INTERVAL_S` throttles the progress
    updates sent to the browser (the final one, fraction 1, always goes out)."""

    PROGRESS_INTERVAL_S = 0.0
    progress: Any
    status: Any

    def _init_job(self) -> None:
        self.cancel_event = threading.Event()
        self.thread: threading.Thread | None = None
        self.last_error: str | None = None
        #: Wall time of the last finished job (s).
        self.last_seconds: float | None = None
        self._last_push = 0.0
        self._start_lock = threading.Lock()  # two tabs may click at once (viser's callback thread pool)

    @property
    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    def _launch(self, status: str, target: Callable[..., None], args: tuple, name: str) -> None:
        """Start ``target(*args)`` in a daemon worker, with the progress bar at 0 and ``status`` shown."""
        self.cancel_event.clear()
        self.last_error = None
        self.progress.value = 0.0
        self.progress.visible = True
        self.status.content = status
        self.thread = threading.Thread(target=target, args=args, name=name, daemon=True)
        self.thread.start()

    def cancel(self) -> None:
        self.cancel_event.set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the running job ends (tests, shutdown); True when it has."""
        t = self.thread
        if t is not None:
            t.join(timeout)
        return t is None or not t.is_alive()

    def _progress(self, fraction: float, message: str) -> None:
        now = time.perf_counter()
        if now - self._last_push < self.PROGRESS_INTERVAL_S and fraction < 1.0:
            return
        self._last_push = now
        self.progress.value = float(min(max(fraction, 0.0), 1.0) * 100.0)
        self.status.content = f"{message} ({fraction * 100:.0f} %)"

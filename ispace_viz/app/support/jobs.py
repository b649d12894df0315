"""The app's one toolkit for work off viser's callback threads: every worker thread starts here.

- :class:`Job` — one background task at a time (Learn, Encounter replay, the outcome map, the
  walkers' observation phase): its daemon thread, cancel event, throttled progress and wait.
- the loops, in :mod:`ispace_viz.app.support.loops`: :class:`~ispace_viz.app.support.loops.Loop`
  (a thread calling a tick function), :class:`~ispace_viz.app.support.loops.SharedLoop` (its
  ticks on one thread for every session's live loop).
- :class:`NewestOnly` — one worker that runs only the newest of the requests made while it was
  busy (the live view's slow field layers: a drag never queues stale work).
- :class:`Coalescer` — the same idea without a thread: in the caller's thread (a gizmo's drags).
- :class:`RealTimeClock` — wall-clock time × a time scale as whole steps of dt (no thread).

Nothing here imports viser: tests drive each piece with plain callables.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Any

log = logging.getLogger(__name__)


def join_worker(thread: threading.Thread | None, timeout: float | None) -> None:
    """Join a worker, unless it is the caller (a job that stops itself must not wait for itself)."""
    if thread is not None and thread is not threading.current_thread():
        thread.join(timeout)


class Job:
    """One background task at a time: a daemon thread, its cancel event, throttled progress, wait.

    Args:
        name: the worker thread's name.
        progress_interval_s: :meth:`progress_due` is True at most this often (the final update,
            fraction 1, always is): a browser needs no more than a few progress updates a second.

    Attributes:
        cancel_event: set by :meth:`cancel`; the task polls it (the learner and the engine take it
            as their ``cancel``).
        last_error: one line about the last failed start or run, for the panel that owns the job.
        last_seconds: wall time of the last finished run, s (the task sets it).
    """

    def __init__(self, name: str, progress_interval_s: float = 0.0) -> None:
        self.name = name
        self.progress_interval_s = float(progress_interval_s)
        self.cancel_event = threading.Event()
        self.thread: threading.Thread | None = None
        self.last_error: str | None = None
        self.last_seconds: float | None = None
        self._last_progress = 0.0
        self._start_lock = threading.Lock()  # two tabs may click at once (viser's callback thread pool)

    @property
    def running(self) -> bool:
        t = self.thread
        return t is not None and t.is_alive()

    @property
    def cancelled(self) -> bool:
        return self.cancel_event.is_set()

    def start(self, task: Callable[..., None], prepare: Callable[[], tuple | None] = tuple) -> bool:
        """Run ``task(*prepare())`` in a new worker; False while one runs or when ``prepare``
        refuses (returns None). ``prepare`` runs first, in the caller's thread, while no other
        start can interleave (it reads the GUI, sets the panel's buttons and status)."""
        with self._start_lock:
            if self.running:
                return False
            args = prepare()
            if args is None:
                return False
            self.cancel_event.clear()
            self.last_error = None
            self._last_progress = 0.0
            self.thread = threading.Thread(target=task, args=args, name=self.name, daemon=True)
            self.thread.start()
            return True

    def cancel(self) -> None:
        self.cancel_event.set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the running task ends (tests, shutdown); True when it has."""
        t = self.thread
        join_worker(t, timeout)
        return t is None or not t.is_alive()

    def stop(self, timeout: float | None = 10.0) -> bool:
        """Cancel and wait (a session's shutdown)."""
        self.cancel()
        return self.wait(timeout)

    def progress_due(self, fraction: float) -> bool:
        """Whether a progress update at ``fraction`` should go out now (see ``progress_interval_s``)."""
        now = time.perf_counter()
        if now - self._last_progress < self.progress_interval_s and fraction < 1.0:
            return False
        self._last_progress = now
        return True


class NewestOnly:
    """One worker thread running ``work(*args)`` for the newest request only: a request older than
    the newest one made is dropped, and a running job can ask :meth:`outdated` to give up early.

    Args:
        name: the thread's name.
        work: what to run for a request (an exception is logged; the worker carries on).
    """

    def __init__(self, name: str, work: Callable[..., None]) -> None:
        self.work = work
        self.cv = threading.Condition()
        self.pending: tuple[int, tuple[Any, ...]] | None = None
        self.latest = -1
        self.busy = False
        self.stopped = False
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.thread.start()

    def request(self, version: int, *args: Any) -> None:
        """Ask for ``work(*args, version)``; ignored if a newer version was already asked for."""
        with self.cv:
            if version >= self.latest:
                self.latest = version
                self.pending = (version, args)
                self.cv.notify_all()

    def outdated(self, version: int) -> bool:
        with self.cv:
            return version < self.latest or self.stopped

    def wait_idle(self, timeout: float) -> bool:
        """Block until nothing is pending or running (tests, screenshots)."""
        with self.cv:
            return self.cv.wait_for(lambda: self.pending is None and not self.busy, timeout)

    def stop(self, timeout: float = 5.0) -> None:
        with self.cv:
            self.stopped = True
            self.cv.notify_all()
        join_worker(self.thread, timeout)

    def _run(self) -> None:
        while True:
            with self.cv:
                self.cv.wait_for(lambda: self.pending is not None or self.stopped)
                if self.stopped:
                    return
                (version, args), self.pending = self.pending, None
                self.busy = True
            try:
                self.work(*args, version)
            except Exception:  # one failed request must not kill the worker
                log.exception("%s failed", self.thread.name)
            finally:
                with self.cv:
                    self.busy = False
                    self.cv.notify_all()


class Coalescer:
    """Run the newest submitted job in the submitting thread; jobs submitted while one runs
    replace each other (the one running is finished first)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._pending: Callable[[], None] | None = None
        self._running = False

    def submit(self, job: Callable[[], None]) -> None:
        with self._lock:
            self._pending = job
            if self._running:
                return
            self._running = True
        while True:
            with self._lock:
                job, self._pending = self._pending, None
                if job is None:
                    self._running = False
                    return
            try:
                job()
            except BaseException:
                with self._lock:
                    self._running = False
                    self._pending = None
                raise


class RealTimeClock:
    """Simulated time against wall time: how many steps of dt a loop owes after a tick.

    Sim time advances by ``elapsed wall time × time_scale``; at most ``max_catch_up_s`` of wall
    time is caught up per tick and the backlog never exceeds one such window (a slow machine runs
    slower than real time instead of freezing). :attr:`speed_ratio` is the achieved rate over
    the last ``window_s`` of wall time as a fraction of the requested one.
    """

    def __init__(self, max_catch_up_s: float = 0.1, window_s: float = 1.0) -> None:
        self.max_catch_up_s = float(max_catch_up_s)
        self.window_s = float(window_s)
        self.speed_ratio = 1.0
        self._acc = 0.0  # sim seconds owed
        self._window_sim = 0.0
        self._window_wall = 0.0

    def owed(self, elapsed_s: float, dt: float, time_scale: float) -> int:
        """Add ``elapsed_s`` wall seconds; the whole steps of ``dt`` now owed.

        Raises:
            ValueError: dt or time_scale is not a positive finite number.
        """
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive (got {dt!r})")
        if not (math.isfinite(time_scale) and time_scale > 0):
            raise ValueError(f"time scale must be positive (got {time_scale!r})")
        self._acc += min(max(elapsed_s, 0.0), self.max_catch_up_s) * time_scale
        return int(self._acc / dt)

    def stepped(self, owed: int, taken: int, dt: float, time_scale: float, step_wall_s: float) -> None:
        """Account for a tick: ``owed`` steps were asked for, ``taken`` run, in ``step_wall_s``."""
        self._acc -= owed * dt
        self._window_sim += taken * dt
        self._acc = min(self._acc, self.max_catch_up_s * time_scale)
        if step_wall_s > 0.5 * self.max_catch_up_s:  # stepping itself is too slow: drop the backlog
            self._acc = 0.0

    def ticked(self, elapsed_s: float, time_scale: float) -> None:
        """Close the tick: update :attr:`speed_ratio` once a window of wall time has passed."""
        self._window_wall += elapsed_s
        if self._window_wall >= self.window_s:
            self.speed_ratio = self._window_sim / (self._window_wall * time_scale)
            self._window_sim, self._window_wall = 0.0, 0.0

    def idle(self) -> None:
        """Not playing: nothing is owed and the rate is the requested one."""
        self._acc, self._window_sim, self._window_wall = 0.0, 0.0, 0.0
        self.speed_ratio = 1.0

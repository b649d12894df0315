"""The app's one toolkit for work off viser's callback threads: every worker thread starts here.

- :class:`Job` — one background task at a time (Learn, Encounter replay, the outcome map, the
  walkers' observation phase): its daemon thread, cancel event, throttled progress and wait.
- :class:`Loop` — a thread that calls a tick function until stopped (the compare's lockstep, the
  replay's playback); the tick says how long to wait before the next call.
- :class:`SharedLoop` — the same, its ticks run by a :class:`Ticker`: one thread for every
  session's live loop (a classroom's 40 loops wake one thread, not 40).
- :class:`NewestOnly` — one worker that runs only the newest of the requests made while it was
  busy (the live view's slow field layers: a drag never queues stale work).
- :class:`Coalescer` — the same idea without a thread: in the caller's thread (a gizmo's drags).
- :class:`RealTimeClock` — wall-clock time × a time scale as whole steps of dt (no thread).

Nothing here imports viser: tests drive each piece with plain callables.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Any

log = logging.getLogger(__name__)


def _join(thread: threading.Thread | None, timeout: float | None) -> None:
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
        _join(t, timeout)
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


class Loop:
    """A daemon thread calling ``tick()`` until :meth:`stop`; ``tick`` returns the seconds to wait
    before its next call, or None to end the loop. An exception out of ``tick`` is logged and ends
    the loop (a tick that must survive its faults catches them itself, as the live loop does).

    Args:
        name: the thread's name.
        tick: the loop's body.
    """

    def __init__(self, name: str, tick: Callable[[], float | None]) -> None:
        self.name = name
        self.tick = tick
        self.thread: threading.Thread | None = None
        self._stop = threading.Event()

    @property
    def running(self) -> bool:
        """Started, not told to stop, and its tick has not ended it."""
        t = self.thread
        return t is not None and t.is_alive() and not self._stop.is_set()

    @property
    def stopping(self) -> bool:
        """:meth:`stop` was called (a tick may check it between its steps)."""
        return self._stop.is_set()

    def start(self, first_wait_s: float = 0.0) -> bool:
        """Start the thread (False if it is running); the first tick comes after ``first_wait_s``."""
        if self.thread is not None and self.thread.is_alive() and not self._stop.is_set():
            return False
        _join(self.thread, 5.0)  # one told to stop finishes its tick first
        self._stop.clear()
        self.thread = threading.Thread(target=self._run, args=(first_wait_s,), name=self.name, daemon=True)
        self.thread.start()
        return True

    def stop(self, timeout: float | None = 5.0) -> None:
        """Tell the loop to stop and join it (unless called from its own tick)."""
        self._stop.set()
        _join(self.thread, timeout)

    def _run(self, first_wait_s: float) -> None:
        if first_wait_s > 0 and self._stop.wait(first_wait_s):
            return
        while not self._stop.is_set():
            try:
                wait = self.tick()
            except Exception:
                log.exception("%s: the loop's tick failed; the loop ends", self.name)
                return
            if wait is None or self._stop.wait(wait):
                return


class Ticker:
    """One daemon thread that runs many loops' ticks in the order they fall due (:class:`SharedLoop`).

    Forty playing sessions at 30 ticks a second on 40 threads cost 1,200 thread wake-ups a second
    and a GIL handed between 40 threads; here one thread wakes when the earliest tick is due and
    runs every tick that is (issue 23). A tick runs to its end before the next starts, so a loop's
    tick must not wait long (the live tick steps its owed steps and pushes; its locks are held by
    the session's own GUI work for milliseconds). The thread starts with the first loop.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._cv = threading.Condition()
        self._due: list[tuple[float, int, SharedLoop, int]] = []  # (when, order, loop, its run)
        self._order = itertools.count()
        self.thread: threading.Thread | None = None

    def schedule(self, loop: SharedLoop, run: int, when: float) -> None:
        """Run ``loop``'s tick at ``when`` (perf_counter seconds) if ``run`` is still its current run."""
        with self._cv:
            heapq.heappush(self._due, (when, next(self._order), loop, run))
            if self.thread is None or not self.thread.is_alive():
                self.thread = threading.Thread(target=self._run, name=self.name, daemon=True)
                self.thread.start()
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while True:
                    now = time.perf_counter()
                    if self._due and self._due[0][0] <= now:
                        _, _, loop, run = heapq.heappop(self._due)
                        break
                    self._cv.wait(self._due[0][0] - now if self._due else None)
            wait = loop._tick_once(run)
            if wait is not None:
                self.schedule(loop, run, time.perf_counter() + wait)
            del loop  # a loop that ended is not kept alive by this frame (its session is freed)


#: The live loops' ticker (every session of a server).
LIVE_TICKER = Ticker("ispace-viz-loops")


class SharedLoop:
    """:class:`Loop`'s interface on a shared :class:`Ticker`'s thread (the live sandbox's loop).

    ``tick`` returns the seconds until its next call, or None to end the loop; an exception out of
    it is logged and ends the loop. :meth:`stop` waits for a tick that is running (unless called
    from a tick); a tick due after it does not run.
    """

    def __init__(self, name: str, tick: Callable[[], float | None], ticker: Ticker = LIVE_TICKER) -> None:
        self.name = name
        self.tick = tick
        self.ticker = ticker
        self._run_id = 0  # which start() the scheduled ticks belong to
        self._live = False  # started, and neither stopped nor ended by its tick
        self._stop = threading.Event()
        self._busy = threading.Lock()  # held while a tick runs

    @property
    def running(self) -> bool:
        return self._live and not self._stop.is_set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def start(self, first_wait_s: float = 0.0) -> bool:
        """Schedule the first tick after ``first_wait_s`` (False if the loop is running)."""
        if self.running:
            return False
        self._wait_tick(5.0)  # one told to stop finishes its tick first
        self._stop.clear()
        self._run_id += 1
        self._live = True
        self.ticker.schedule(self, self._run_id, time.perf_counter() + max(first_wait_s, 0.0))
        return True

    def stop(self, timeout: float | None = 5.0) -> None:
        """End the loop; wait for its running tick (not when called from a tick)."""
        self._stop.set()
        self._wait_tick(timeout)

    def _wait_tick(self, timeout: float | None) -> None:
        if threading.current_thread() is self.ticker.thread:
            return
        if self._busy.acquire(timeout=-1 if timeout is None else timeout):
            self._busy.release()

    def _tick_once(self, run: int) -> float | None:
        """One tick (the ticker's thread): the wait until the next, or None when this run is over."""
        with self._busy:
            if run != self._run_id or self._stop.is_set():
                return None
            try:
                wait = self.tick()
            except Exception:
                log.exception("%s: the loop's tick failed; the loop ends", self.name)
                wait = None
            if wait is None or self._stop.is_set():
                if run == self._run_id:
                    self._live = False
                return None
            return wait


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
        _join(self.thread, timeout)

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

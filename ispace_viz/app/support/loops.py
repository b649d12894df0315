"""The app's loops: a tick function called until stopped, on a thread of its own or on one thread
shared by every session (the worker threads' other kinds are in :mod:`ispace_viz.app.support.jobs`).

- :class:`Loop` — a thread that calls a tick function until stopped (the compare's lockstep, the
  replay's playback); the tick says how long to wait before the next call.
- :class:`SharedLoop` — the same, its ticks run by a :class:`Ticker`: one thread for every
  session's live loop (a classroom's 40 loops wake one thread, not 40); :data:`LIVE_TICKER`.

Nothing here imports viser: tests drive each piece with plain callables.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import threading
import time
from collections.abc import Callable

from ispace_viz.app.support.jobs import join_worker

log = logging.getLogger(__name__)


def _tick_or_end(name: str, tick: Callable[[], float | None]) -> float | None:
    """One call of a loop's tick: its wait, or None when it ends the loop or raised (logged)."""
    try:
        return tick()
    except Exception:
        log.exception("%s: the loop's tick failed; the loop ends", name)
        return None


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
        join_worker(self.thread, 5.0)  # one told to stop finishes its tick first
        self._stop.clear()
        self.thread = threading.Thread(target=self._run, args=(first_wait_s,), name=self.name, daemon=True)
        self.thread.start()
        return True

    def stop(self, timeout: float | None = 5.0) -> None:
        """Tell the loop to stop and join it (unless called from its own tick)."""
        self._stop.set()
        join_worker(self.thread, timeout)

    def _run(self, first_wait_s: float) -> None:
        if first_wait_s > 0 and self._stop.wait(first_wait_s):
            return
        while not self._stop.is_set():
            wait = _tick_or_end(self.name, self.tick)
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
            wait = _tick_or_end(self.name, self.tick)
            if wait is None or self._stop.is_set():
                if run == self._run_id:
                    self._live = False
                return None
            return wait

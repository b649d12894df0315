"""The jobs toolkit (pure: plain callables, no viser): one job at a time, loops, newest-only work."""

from __future__ import annotations

import threading
import time

from ispace_viz.app.support.jobs import Job, NewestOnly
from ispace_viz.app.support.loops import Loop, SharedLoop, Ticker
from tests.conftest import poll_until


def test_a_job_runs_one_task_at_a_time_and_cancels():
    job = Job("test-job")
    started, release = threading.Event(), threading.Event()

    def task(n: int) -> None:
        started.set()
        while not job.cancelled and not release.is_set():
            time.sleep(0.005)

    assert job.start(task, lambda: (3,))
    assert started.wait(5) and job.running
    assert not job.start(task, lambda: (4,))  # one at a time
    job.cancel()
    assert job.wait(5) and not job.running
    assert not job.start(task, lambda: None)  # prepare refused: nothing starts
    assert job.start(task, lambda: (5,)) and not job.cancelled  # a new start clears the cancel
    release.set()
    assert job.wait(5)


def test_progress_is_throttled_but_the_final_update_goes_out():
    job = Job("test-progress", progress_interval_s=10.0)
    assert job.progress_due(0.1)
    assert not job.progress_due(0.5)
    assert job.progress_due(1.0)


def test_a_loop_ticks_until_its_tick_ends_it_or_it_is_stopped():
    ticks = []
    loop = Loop("test-loop", lambda: ticks.append(1) or (None if len(ticks) >= 3 else 0.001))
    assert loop.start()
    assert poll_until(lambda: not loop.running, 5) and len(ticks) == 3
    endless = Loop("test-endless", lambda: 0.001)
    assert endless.start() and not endless.start()  # already running
    endless.stop()
    assert not endless.running and not endless.thread.is_alive()


def test_shared_loops_tick_on_one_thread_each_at_its_own_rate():
    ticker = Ticker("test-ticker")
    seen: dict[str, list[tuple[float, str]]] = {"fast": [], "slow": []}

    def tick(name: str, wait: float):
        def f() -> float:
            seen[name].append((time.perf_counter(), threading.current_thread().name))
            return wait
        return f

    fast, slow = SharedLoop("fast", tick("fast", 0.01), ticker), SharedLoop("slow", tick("slow", 0.05), ticker)
    assert fast.start() and slow.start() and not fast.start()  # already running
    time.sleep(0.5)
    fast.stop()
    slow.stop()
    n_fast, n_slow = len(seen["fast"]), len(seen["slow"])
    assert {t for _, t in seen["fast"] + seen["slow"]} == {"test-ticker"}  # one thread runs them all
    assert 20 <= n_fast <= 60 and 5 <= n_slow <= 12 and n_fast > 3 * n_slow
    time.sleep(0.1)  # stopped: no tick runs after stop()
    assert (len(seen["fast"]), len(seen["slow"])) == (n_fast, n_slow)
    assert not fast.running and fast.stopping
    assert fast.start()  # and a stopped loop starts again
    assert poll_until(lambda: len(seen["fast"]) > n_fast + 3, 5)
    fast.stop()


def test_a_shared_loop_ends_by_its_tick_or_its_fault_and_the_others_go_on():
    ticker = Ticker("test-ticker-2")
    ticks: list[int] = []

    def failing() -> float:
        raise RuntimeError("a bug in one session's tick")

    def stops_itself() -> float:
        loop3.stop()  # from within its own tick: no wait for itself
        return 0.001

    loop1 = SharedLoop("ends", lambda: ticks.append(1) or (None if len(ticks) >= 3 else 0.001), ticker)
    loop2 = SharedLoop("fails", failing, ticker)
    loop3 = SharedLoop("stops", stops_itself, ticker)
    count: list[int] = []
    other = SharedLoop("other", lambda: count.append(1) or 0.001, ticker)
    for lp in (loop1, loop2, loop3, other):
        assert lp.start()
    assert poll_until(lambda: not (loop1.running or loop2.running or loop3.running), 5)
    assert len(ticks) == 3
    before = len(count)
    assert poll_until(lambda: len(count) > before + 10, 5) and other.running  # the thread lives on
    other.stop()


def test_stop_waits_for_a_running_tick():
    ticker = Ticker("test-ticker-3")
    inside, release, order = threading.Event(), threading.Event(), []

    def slow_tick() -> float:
        inside.set()
        release.wait(5)
        order.append("tick ended")
        return 0.001

    loop = SharedLoop("slow", slow_tick, ticker)
    loop.start()
    assert inside.wait(5)
    threading.Timer(0.2, release.set).start()  # the tick is still running when stop() is called
    loop.stop()
    order.append("stop returned")
    assert order == ["tick ended", "stop returned"]  # stop() returned only after the tick ended
    time.sleep(0.05)
    assert order == ["tick ended", "stop returned"]  # and no tick ran after it


def test_newest_only_drops_what_a_newer_request_replaced():
    done, gate = [], threading.Event()

    def work(label: str, version: int) -> None:
        gate.wait(5)
        done.append((label, version))

    w = NewestOnly("test-newest", work)
    try:
        w.request(1, "first")
        assert poll_until(lambda: w.busy, 5)
        for v in (2, 3, 4):  # queued while the first runs: only the newest stays
            w.request(v, f"v{v}")
        w.request(0, "stale")  # older than the newest: ignored
        assert w.outdated(1) and not w.outdated(4)
        gate.set()
        assert w.wait_idle(5)
        assert done == [("first", 1), ("v4", 4)]
    finally:
        w.stop()

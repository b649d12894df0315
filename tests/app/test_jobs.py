"""The jobs toolkit (pure: plain callables, no viser): one job at a time, loops, newest-only work."""

from __future__ import annotations

import threading
import time

from ispace_viz.app.support.jobs import Job, Loop, NewestOnly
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

"""Rows are aggregated in a fixed order, and a worker lost mid-study costs nothing but time."""

from __future__ import annotations

import os
import random
import signal

import pytest

from ispace_viz.study.runner import aggregate, run_study
from ispace_viz.study.spec import loads_study
from ispace_viz.study.tasks import run_task, study_tasks
from tests.study.cluster import external_cluster
from tests.study.tiny import tiny_study

#: The slow tier (tests/conftest.py): real Dask clusters (scheduler and worker processes).
pytestmark = pytest.mark.slow

TINY = tiny_study("tiny", count=3, seed=11, duration_s=8.0)


def test_rows_do_not_depend_on_the_order_results_arrive():
    built = study_tasks(loads_study(TINY, "tiny.toml"))
    results = [run_task(t) for t in built.tasks]
    rows = aggregate(built.params, results)
    for seed in range(3):
        shuffled = results[:]
        random.Random(seed).shuffle(shuffled)
        assert aggregate(built.params, shuffled) == rows
    assert [r["params"] for r in rows] == [{"field.boundary_layer": 0.0}, {"field.boundary_layer": 0.3}]
    for r in rows:
        assert set(r) == {"params", "scenes", "starts", "reached_share", "entered_share", "left_room_share",
                          "timeout_share", "time_to_goal_median", "detour_median", "detour_max", "min_clearance"}
        assert r["detour_median"] >= 1.0 and r["detour_max"] >= r["detour_median"]  # ≥ the straight line
        assert r["scenes"] == 3 and r["starts"] == sum(x.starts for x in results if x.param_index == 0)
        assert abs(r["reached_share"] + r["left_room_share"] + r["timeout_share"] - 1.0) < 1e-12


def test_killing_a_worker_mid_study_still_gives_the_full_identical_rows():
    study = loads_study(TINY, "tiny.toml")
    local = run_study(study, "local")
    with external_cluster(2) as cluster:
        from distributed import Client

        with Client(cluster.address) as watcher:
            pids = watcher.run(os.getpid)  # worker address → process id
            killed: dict = {}

            def kill_a_busy_worker(done: int, total: int, _result) -> None:
                if killed or done >= total:
                    return
                busy = {w: keys for w, keys in watcher.processing().items() if keys}
                if busy:
                    w = sorted(busy)[0]
                    os.kill(pids[w], signal.SIGKILL)
                    killed.update(worker=w, keys=list(busy[w]), done=done, total=total)

            res = run_study(study, cluster.address, on_result=kill_a_busy_worker)
            alive = set(watcher.nthreads())
        dead = [p for p in cluster.workers if p.poll() is not None]
        assert killed, "no worker was busy when the first results came in"
        assert killed["done"] < killed["total"] and killed["keys"]  # it died holding unfinished tasks
        assert len(dead) == 1 and dead[0].returncode == -signal.SIGKILL and killed["worker"] not in alive
    assert res.tasks == local.tasks == 6
    assert res.rows == local.rows  # every task re-run elsewhere: the full, identical result
    assert res.robot_steps == local.robot_steps


def test_embedded_cluster_workers_run_their_kernels_on_one_thread_each():
    """N single-threaded workers use the N cores: each worker's compiled kernels take one thread
    (ISPACE_VIZ_THREADS=1 in the workers), not N each; this process keeps its own setting."""
    from ispace_viz.core.backend import parallel
    from ispace_viz.study.runner import dask_client

    before = parallel.workers()
    with dask_client(None, 2) as (client, engine, n):
        threads = client.run(parallel.workers)
    assert engine == "dask LocalCluster" and n == 2
    assert sorted(threads.values()) == [1, 1]
    assert parallel.workers() == before


def _plugin_names(dask_worker):
    return sorted(dask_worker.plugins)


def test_embedded_cluster_workers_freeze_the_collector_when_they_close():
    """Our workers carry the plugin that freezes the garbage collector at their close (their exit's
    last collections over numba's objects took ~0.5 s of a study's close); the plugin does freeze it."""
    import gc

    from ispace_viz.study._worker_exit import FreezeAtClose
    from ispace_viz.study.runner import dask_client

    with dask_client(None, 2) as (client, _, _):
        names = client.run(_plugin_names)
    assert len(names) == 2 and all(FreezeAtClose.name in v for v in names.values())
    assert gc.get_freeze_count() == 0
    try:
        FreezeAtClose().teardown(None)
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()

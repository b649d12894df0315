"""Run a study's tasks in process or on Dask, and aggregate the results into rows.

Three schedulers, the same tasks and the same rows:

- ``"local"``: every task in this process, one after the other (no Dask).
- None (the default): an embedded ``distributed.LocalCluster`` of N single-threaded worker
  processes (N = the cores this process may use), each running its compiled kernels on one thread
  (``ISPACE_VIZ_THREADS=1`` in the workers: N workers × 1 thread use the N cores, as one process
  uses them with its kernels' N threads; N workers of N threads each would oversubscribe them).
- ``"tcp://host:port"``: an existing Dask cluster (``dask scheduler`` + ``dask worker`` on other
  hosts, or a dask-jobqueue cluster); its workers need ispace_viz installed.

Results are gathered as they finish (``distributed.as_completed``); a worker lost mid-study has
its tasks re-run by the scheduler. Rows are aggregated in a fixed order (parameter set, then
scene), so they are identical whichever scheduler ran them. Dask is imported only here, and only
when a Dask scheduler is used.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from ispace_viz.core.backend import parallel
from ispace_viz.scene import SceneError
from ispace_viz.study.spec import Study
from ispace_viz.study.tasks import StudyTasks, TaskResult, run_task, study_tasks

#: Called after each finished task with (tasks done, tasks in all, the task's result).
OnResult = Callable[[int, int, TaskResult], None]
#: Seconds to wait for a scheduler to answer, and for its first worker(s).
CONNECT_TIMEOUT_S = 10.0
WORKER_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class StudyResult:
    """A finished study (``as_json`` is the ``ispace-viz study --json`` object).

    Attributes:
        study: what ran.
        engine: "in-process", "dask LocalCluster" or "dask <scheduler address>".
        workers: worker processes (1 in process; for an existing cluster, those connected at start).
        scenes: distinct scenes (before scene values were varied).
        tasks: (scene, parameter set) sweeps run.
        seconds: wall-clock time from starting (or connecting to) the cluster until it is closed (or
            disconnected from) after the last result, s: what the command waits for.
        rows: one per parameter set, in ``[vary]`` product order (see :func:`aggregate`).
        robot_steps: robot-steps simulated over all tasks.
        warnings: distinct scene-loader warnings with the number of tasks each occurred in.
    """

    study: Study
    engine: str
    workers: int
    scenes: int
    tasks: int
    seconds: float
    rows: list[dict[str, Any]]
    robot_steps: int
    warnings: list[tuple[str, int]]

    def as_json(self) -> dict[str, Any]:
        return {"study": self.study.name, "engine": self.engine, "workers": self.workers, "scenes": self.scenes,
                "tasks": self.tasks, "seconds": self.seconds, "rows": self.rows}


def default_workers() -> int:
    """The cores this process may run on (the embedded cluster's default size)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _share(count: int, total: int) -> float | None:
    return count / total if total else None


def aggregate(params: list[dict[str, Any]], results: list[TaskResult]) -> list[dict[str, Any]]:
    """One row per parameter set over all its scenes' starts, independent of arrival order.

    Row keys: ``params``, ``scenes``, ``starts``, ``reached_share``, ``entered_share``,
    ``left_room_share``, ``timeout_share`` (shares of the starts; null without starts),
    ``time_to_goal_median`` (s, over the starts that reached the goal; null if none),
    ``detour_median`` and ``detour_max`` (path length / straight line, same starts; null if none) and
    ``min_clearance`` (m, smallest over every start; null without zones).
    """
    by_param: list[list[TaskResult]] = [[] for _ in params]
    for r in sorted(results, key=lambda r: (r.param_index, r.scene_index)):
        by_param[r.param_index].append(r)
    rows = []
    for ps, rs in zip(params, by_param, strict=True):
        n = sum(r.starts for r in rs)
        times = np.concatenate([r.goal_times for r in rs]) if rs else np.zeros(0)
        clear = min((r.min_clearance for r in rs), default=float("inf"))
        det = np.concatenate([r.goal_detours for r in rs]) if rs else np.zeros(0)
        det = det[np.isfinite(det)]
        rows.append({
            "params": dict(ps), "scenes": len(rs), "starts": n,
            "reached_share": _share(sum(r.reached for r in rs), n),
            "entered_share": _share(sum(r.entered for r in rs), n),
            "left_room_share": _share(sum(r.left_room for r in rs), n),
            "timeout_share": _share(sum(r.timeout for r in rs), n),
            "time_to_goal_median": float(np.median(times)) if times.size else None,
            # rounded to 1e-9: a path length sums every step, and the numpy and compiled kernels (one
            # worker may load numba, another not) round its last bits differently
            "detour_median": round(float(np.median(det)), 9) if det.size else None,
            "detour_max": round(float(det.max()), 9) if det.size else None,
            "min_clearance": clear if np.isfinite(clear) else None,
        })
    return rows


def check_scheduler(scheduler: str | None, workers: int | None) -> None:
    """Raise a one-line error for a scheduler / worker count that cannot work."""
    if workers is not None and not 1 <= workers <= 1024:
        raise SceneError("--workers", str(workers), "must be an integer in 1..1024")
    if scheduler is not None and scheduler != "local" and ":" not in scheduler:
        raise SceneError("--scheduler", scheduler, "must be 'local' or a scheduler address like tcp://host:8786")
    if scheduler == "local" and workers not in (None, 1):
        raise SceneError("--workers", str(workers), "needs a Dask scheduler (not --scheduler local)")


@contextmanager
def dask_client(scheduler: str | None, workers: int | None) -> Iterator[tuple[Any, str, int]]:
    """(client, engine name, workers) of the embedded cluster (scheduler None) or of an existing
    one at ``scheduler``; with an existing cluster, ``workers`` is how many to wait for."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        n = workers or default_workers()
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=logging.ERROR, env={parallel.THREADS_ENV: "1"}) as cluster, \
                Client(cluster) as client:
            from ispace_viz.study._worker_exit import FreezeAtClose

            client.register_plugin(FreezeAtClose())  # our workers exit in ~0.1 s, not ~0.6 s
            yield client, "dask LocalCluster", n
        return
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as e:
        raise SceneError("--scheduler", scheduler, f"cannot connect to a Dask scheduler ({e})") from None
    with client:
        want = workers or 1
        try:
            client.wait_for_workers(want, timeout=WORKER_TIMEOUT_S)
        except TimeoutError:
            raise SceneError("--scheduler", scheduler,
                             f"fewer than {want} worker(s) connected within {WORKER_TIMEOUT_S:g} s") from None
        yield client, f"dask {scheduler}", len(client.nthreads())


def run_study(study: Study, scheduler: str | None = None, workers: int | None = None,
              on_result: OnResult | None = None, built: StudyTasks | None = None) -> StudyResult:
    """Run every task of the study and aggregate the rows.

    Args:
        study: the parsed study file.
        scheduler: "local" (in process), None (embedded LocalCluster) or a scheduler address.
        workers: worker processes of the embedded cluster (default: the cores); with an address,
            the number of workers to wait for before starting.
        on_result: progress callback, see :data:`OnResult`.
        built: the study's tasks if already built (:func:`~ispace_viz.study.tasks.study_tasks`).
    """
    built = built if built is not None else study_tasks(study)
    tasks, total = built.tasks, len(built.tasks)
    results: list[TaskResult] = []

    def got(r: TaskResult) -> None:
        results.append(r)
        if on_result is not None:
            on_result(len(results), total, r)

    check_scheduler(scheduler, workers)
    t0 = time.perf_counter()
    if scheduler == "local":
        engine, n_workers = "in-process", 1
        for task in tasks:
            got(run_task(task))
    else:
        from distributed import as_completed

        with dask_client(scheduler, workers) as (client, engine, n_workers):
            futures = client.map(run_task, tasks, pure=False)
            for _, r in as_completed(futures, with_results=True):
                got(r)
            del futures
    seconds = time.perf_counter() - t0
    return StudyResult(study=study, engine=engine, workers=n_workers, scenes=built.scenes, tasks=total,
                       seconds=seconds, rows=aggregate(built.params, results),
                       robot_steps=sum(r.robot_steps for r in results), warnings=built.warnings)

"""Both cores for large array work: a fixed split into chunks, run on a small thread pool.

The split depends only on the size of the work (:func:`chunk_bounds`), never on the number of
threads, and each chunk is computed on its own, so a result is the same whether it runs on one
thread or many (tests/core/test_parallel.py). Threads help only where the work releases the GIL:
the compiled kernels (:mod:`ispace_viz.core.backend.kernels`, ``nogil``) and numpy's loops over large
arrays; the numpy glue between them runs one thread at a time (measured in docs/bench.md).

``ISPACE_VIZ_THREADS=1`` runs everything on the calling thread.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")

#: The environment variable that sets the threads of chunked work (``1``: the calling thread only).
THREADS_ENV = "ISPACE_VIZ_THREADS"

_lock = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_local = threading.local()
_override: list[int] = []


def workers() -> int:
    """Threads used for chunked work: :func:`threads` override, ``ISPACE_VIZ_THREADS``, or the cores."""
    if _override:
        return _override[-1]
    env = os.environ.get(THREADS_ENV, "")
    if env.strip():
        try:
            return max(1, int(env))
        except ValueError:
            pass
    return _cpus()


@functools.cache
def _cpus() -> int:
    """The machine's cores (os.cpu_count reads /sys on every call: ~10 µs, more than a small kernel)."""
    return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def threads(n: int) -> Iterator[None]:
    """Use n threads for chunked work inside the block (benchmarks and tests)."""
    _override.append(max(1, int(n)))
    try:
        yield
    finally:
        _override.pop()


def chunk_bounds(n: int, block: int) -> list[tuple[int, int]]:
    """[start, stop) of ⌈n/block⌉ chunks of near-equal size (≤ block), covering range(n) in order."""
    if n <= 0:
        return []
    k = max(1, math.ceil(n / max(1, block)))
    edges = [(i * n) // k for i in range(k + 1)]
    return [(edges[i], edges[i + 1]) for i in range(k)]


def _executor(n: int) -> ThreadPoolExecutor:
    global _pool
    with _lock:
        if _pool is None or _pool._max_workers < n:  # noqa: SLF001 - grow once if the env asks for more
            _pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="ispace-chunks")
        return _pool


def map_chunks(fn: Callable[[int, int], T], bounds: list[tuple[int, int]], threads: int | None = None) -> list[T]:
    """[fn(start, stop) for each chunk], in order, on up to ``threads`` threads (default :func:`workers`).

    Runs serially for a single chunk, for one thread, and inside a chunk already running on the
    pool (no nested waits on the same pool).
    """
    n = workers() if threads is None else max(1, int(threads))
    if len(bounds) <= 1 or n <= 1 or getattr(_local, "inside", False):
        return [fn(a, b) for a, b in bounds]

    def run(ab: tuple[int, int]) -> T:
        _local.inside = True
        try:
            return fn(*ab)
        finally:
            _local.inside = False

    return list(_executor(n).map(run, bounds))

"""A Dask worker plugin for the embedded cluster's workers (imported only when Dask is used).

A worker process that has loaded numba's kernels spends ~0.5 s of its exit in the interpreter's last
garbage collections over numba's objects, and the cluster's close waits for every worker to exit
(0.5–0.8 s of a study's wall time, measured; docs/bench.md "Exits"). At the worker's close the
plugin freezes the collector (:func:`gc.freeze`): what is alive then is freed by the exit anyway,
and the close takes ~0.1 s.
"""

from __future__ import annotations

import gc

from distributed import WorkerPlugin


class FreezeAtClose(WorkerPlugin):
    """:func:`gc.freeze` when the worker closes (its process exits right after)."""

    name = "ispace-viz-freeze-at-close"

    def teardown(self, worker) -> None:
        gc.freeze()

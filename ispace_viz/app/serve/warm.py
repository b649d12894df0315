"""Load the compiled kernels in the background once the sandbox serves, not on anyone's click.

The first large piece of work in a process (the Map's sweep, Compare, Learn) imports numba and
loads every compiled kernel it calls from numba's disk cache (compiling it on a checkout's first
run): measured here ~2.5 s on top of a 12×12×4 map the first time (issue 23). ``ispace-viz serve``
starts :func:`start_warmup` after its URL is printed: a background thread that waits a moment (the
first page load goes first), then runs a tiny outcome map of the scene, which takes the same
kernels the lab's sweeps take, and one compiled range scan (until then the live robot's scan lines
are numpy's, ``learn.scan._compiled``). (Not at a lower OS priority: on a busy machine a nice-19 thread
was starved for many seconds, and the GIL, not the core, is what it shares with the live loop.)
A press meanwhile waits for the kernels' load lock and goes on from there; a machine without
numba warms nothing.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ispace_viz.app.support.jobs import Job
from ispace_viz.core.world import Scene

log = logging.getLogger(__name__)

#: Wait before warming, s: the first browser's page load and session build come first.
WARM_DELAY_S = 1.0


def warm(scene: Scene) -> bool:
    """Import the compiled kernels and run every one the Map uses once on a 4×4×1 sweep of a
    1 s run of ``scene``, then the compiled range scan once (the live robot's scan switches to it);
    False when numba is not available (nothing to warm)."""
    from ispace_viz.core.backend import kernels

    if not kernels.enabled():
        return False
    from ispace_viz.app.lab.outcome_map import map_outcomes
    from ispace_viz.learn.scan import warm_compiled

    # the field first: once numba is loaded every evaluation (the sandbox's arrows too) takes the
    # compiled field sample, so it is the first kernel to have in memory
    scene.build_field().evaluate(np.array([scene.goal], dtype=float) + 0.5)
    map_outcomes(replace(scene, sim=replace(scene.sim, duration=min(scene.sim.duration, 1.0))), 4, 1)
    warm_compiled(scene)  # the live robot's scan lines are compiled from here on
    return True


def start_warmup(scene: Scene, delay_s: float = WARM_DELAY_S) -> Job:
    """Run :func:`warm` in a background job after ``delay_s``; its ``last_seconds`` is the warm-up's
    wall time and ``last_error`` one line if it failed (the sandbox runs on either way)."""
    job = Job("ispace-viz-warm")

    def task() -> None:
        if job.cancel_event.wait(delay_s):
            return
        t0 = time.perf_counter()
        try:
            warm(scene)
        except Exception as e:  # noqa: BLE001 - a failed warm-up only means the first click pays the load
            job.last_error = f"{type(e).__name__}: {e}"
            log.warning("warming the compiled kernels failed: %s", job.last_error)
        job.last_seconds = time.perf_counter() - t0

    job.start(task)
    return job

"""The background warm-up of the compiled kernels: it loads them, and a stop before it begins cancels it."""

from __future__ import annotations

import math

import pytest

from ispace_viz.app.serve.warm import start_warmup
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.fixture(scope="module")
def scene():
    return load_scene(scene_path("two_ellipses_passage")).scene


@pytest.mark.slow
def test_the_warm_up_loads_the_kernels_every_size_then_takes(scene):
    from ispace_viz.core.backend import kernels

    job = start_warmup(scene, delay_s=0.0)
    assert job.wait(300.0)
    assert job.last_error is None
    assert job.last_seconds is not None and math.isfinite(job.last_seconds) and job.last_seconds > 0
    assert kernels.enabled() and kernels.use_for(1)  # loaded: the next sweep does not wait for numba
    from ispace_viz.learn import scan

    assert scan._compiled(16) is not None  # and the live robot's scan lines are the compiled scan's


def test_stopping_before_the_delay_cancels_the_warm_up(scene):
    job = start_warmup(scene, delay_s=60.0)
    assert job.stop(timeout=5.0)
    assert job.last_seconds is None and job.last_error is None

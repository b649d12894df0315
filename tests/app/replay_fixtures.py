"""Real recorded runs for the replay tests.

:func:`learned` is a real learner result (teacher, PBG and VFB replays). :func:`three_runs` are
three sliding-mode runs of the default scene from its start with a manual q / a faster robot with
a smaller steering amplitude: real trajectories that differ by a few centimetres, like a teacher and two
reproductions.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from ispace_viz.app.replay.data import ReplayRuns
from ispace_viz.core.run.sim import run
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@lru_cache(maxsize=1)
def three_runs() -> ReplayRuns:
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, dt=0.02))
    teacher = run(sc)
    pbg = run(dataclasses.replace(sc, field=dataclasses.replace(sc.field, q=0.3)))
    vfb = run(dataclasses.replace(sc, robot=dataclasses.replace(sc.robot, speed=0.8),
                                  controller=dataclasses.replace(sc.controller, amplitude=np.deg2rad(30))))
    return ReplayRuns.from_runs(sc, teacher, pbg, vfb, source="core runs")


#: Teacher starts of the shared learned result (small: these tests are about the view, not the fit).
LEARN_STARTS = 2


@lru_cache(maxsize=1)
def learned():
    """A real ``learn_scene`` result on the default scene (computed once per test process)."""
    from ispace_viz.learn.pipeline import LearnConfig, learn_scene

    sc = load_scene(scene_path("two_ellipses_passage")).scene
    return learn_scene(sc, LearnConfig(starts=LEARN_STARTS))


def learned_runs() -> ReplayRuns:
    return ReplayRuns.of(learned(), source="learn_scene")

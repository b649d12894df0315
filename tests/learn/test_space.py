"""The robot among walkers on the engine: K worlds in one episode equal K single runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.learn.encounter import EncounterConfig, make_trials
from ispace_viz.learn.space import WalkerController, run_with_walkers, run_worlds
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.mark.parametrize("mode", ["none", "default"])
def test_worlds_in_one_episode_equal_single_runs(mode):
    scene = load_scene(scene_path("fig4_two_walkers")).scene
    scene = replace(scene, sim=replace(scene.sim, duration=6.0))
    tr = make_trials(scene, EncounterConfig(trials=2, seed=3))
    many = run_worlds(scene, WalkerController(scene, mode, walkers=tr.walkers, world=tr.world, worlds=2), tr.starts,
                      record="trajectory")
    for k in range(2):
        one_scene = replace(scene, walkers=(tr.walkers[k],), robot=replace(scene.robot, start=tuple(tr.starts[k, :2])))
        one = run_with_walkers(one_scene, mode)
        assert np.allclose(one.walkers["pos"], many[k].walkers["pos"], atol=1e-12)
        assert np.allclose(one.trajectory.x, many[k].trajectory.x, atol=1e-12)
        assert one.min_distance == pytest.approx(many[k].min_distance, abs=1e-12)


def test_walker_zone_moves_with_the_walker():
    scene = load_scene(scene_path("fig4_two_walkers")).scene
    scene = replace(scene, sim=replace(scene.sim, duration=2.0))
    ctrl = WalkerController(scene, "none")
    r = run_worlds(scene, ctrl, np.array([[*scene.robot.start, 0.0]]))[0]
    z = ctrl.record.zones[0]
    assert z.center == pytest.approx(tuple(r.walkers["pos"][-1, 0]))
    assert abs(np.cos(z.angle - r.walkers["heading"][-1, 0])) == pytest.approx(1.0)

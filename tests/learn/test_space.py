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
@pytest.mark.slow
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


def test_delta_along_a_crowded_walker_run_is_the_all_pairs_clamp():
    """The robot's field is rebuilt every step from the walkers' predicted zones; its δ, min_gap and
    overlap list at every step are those of sampling every pair of zones (core.gaps reference)."""
    from ispace_viz.core.control.robot import tricycle_step
    from ispace_viz.core.field.walls import ellipse_line_gaps
    from ispace_viz.core.geometry.gaps import pair_gap, zone_gaps_all_pairs
    from ispace_viz.core.world import HABITS, WalkerConfig

    base = load_scene(scene_path("fig4_two_walkers")).scene
    W, D = base.room
    rng = np.random.default_rng(4)
    walkers = tuple(WalkerConfig((2.5 + 7.0 * (i + 0.5) / 8, float(rng.uniform(0.6, D - 0.6))),
                                 (0.8, 1.8) if i % 2 == 0 else (W - 0.8, 1.8), 0.6, HABITS[i % len(HABITS)],
                                 radius=0.2, axes=(0.45, 0.3)) for i in range(8))
    scene = replace(base, walkers=walkers, space=replace(base.space, predict="default"))
    ctrl = WalkerController(scene)
    r, dt = scene.robot, scene.sim.dt
    x, y, phi, beta = np.array([r.start[0]]), np.array([r.start[1]]), np.array([r.heading]), np.zeros(1)
    clamped = overlaps = 0
    for step in range(1, 61):
        c = ctrl(step * dt, x, y, phi, beta)
        f = ctrl.field
        assert f.walls is not None and scene.walls.enabled
        if step % 4 == 0:
            pair_gap.cache_clear()
            gap, over = zone_gaps_all_pairs(f.ellipses)
            if f.walls is not None:  # the room's margin lines bound the field among walkers too
                lines = ellipse_line_gaps(f.ellipses, f.walls)
                gap = min(gap, W - 2 * f.walls.margin, D - 2 * f.walls.margin, float(lines[lines > 0].min()))
            assert (f.min_gap, f.overlapping) == (gap, over)
            assert f.boundary_layer == min(scene.field.boundary_layer, 0.95 * gap)
            clamped += f.clamped
            overlaps += len(over) > 0
        beta = c.beta
        x, y, phi = tricycle_step(x, y, phi, c.v, c.theta, r.wheelbase, dt)
    assert clamped > 0 and overlaps > 0

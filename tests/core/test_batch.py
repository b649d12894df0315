"""Batch rollouts follow the same maths, and end by the same rules, as the single-robot run."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.run.batch import END_REASONS, rollout, start_grid
from ispace_viz.core.run.sim import run, summarize
from ispace_viz.core.world import WallConfig
from ispace_viz.scene import load_scene
from tests.conftest import PATH_ATOL, scene_path


@pytest.mark.parametrize("name", ["two_ellipses_passage", "reverse_start", "cluttered_room"])
def test_batch_path_equals_single_path(name):
    scene = load_scene(scene_path(name)).scene
    starts = np.array([[*scene.robot.start, scene.robot.heading], [2.0, 1.5, 2.5], [1.2, scene.room[1] - 1.0, -1.0]])
    field = scene.build_field()
    res = rollout(scene, starts, field, record_paths=True)
    for i, (x, y, h) in enumerate(starts):
        sc = scene.with_start(x, y, h)
        traj = run(sc, field)
        s = summarize(traj, sc, field)
        path = res.paths[: len(traj), i]
        assert res.steps[i] == len(traj) - 1
        np.testing.assert_allclose(path[:, 0], traj.x, rtol=0, atol=PATH_ATOL)
        np.testing.assert_allclose(path[:, 1], traj.y, rtol=0, atol=PATH_ATOL)
        np.testing.assert_allclose(path[:, 2], traj.phi, rtol=0, atol=PATH_ATOL)
        assert res.end_reason[i] == traj.end_reason
        assert bool(res.reached[i]) == s["reached_goal"]
        assert bool(res.entered_zone[i]) == s["entered_zone"]
        assert res.min_clearance[i] == pytest.approx(s["min_clearance"], abs=1e-9)
        assert res.time[i] == pytest.approx(traj.t[-1], abs=1e-12)
        # After its end a robot's recorded pose stays put.
        assert np.all(res.paths[len(traj) - 1 :, i] == res.final[i])


def test_each_robot_ends_by_its_own_rule():
    scene = load_scene(scene_path("single_ellipse")).scene
    # the open plane (room.walls = false): with walls the field keeps every robot inside
    scene = replace(scene, sim=replace(scene.sim, duration=4.0), walls=WallConfig(enabled=False))
    W, D = scene.room
    starts = np.array([
        [scene.goal[0] - 0.6, scene.goal[1], 0.0],  # 0.6 m before the goal, facing it: goal
        [0.1, D - 0.05, 0.0],  # in the north-west corner: the first arc leaves the room
        [0.8, 0.8, 0.0],  # far from the goal, 4 s is not enough: timeout
    ])
    res = rollout(scene, starts)
    assert res.end_reason == ["goal", "left_room", "timeout"]
    assert res.reached.tolist() == [True, False, False]
    assert res.steps[2] == round(4.0 / scene.sim.dt)
    assert res.time[0] < res.time[2] and res.steps[0] < res.steps[2]
    # Robots that stopped are not simulated any more: the work is the sum of their steps.
    assert res.robot_steps == int(res.steps.sum())
    assert np.hypot(*(res.final[0, :2] - scene.goal)) <= scene.goal_tolerance
    assert not (0 <= res.final[1, 0] <= W and 0 <= res.final[1, 1] <= D)


def test_start_grid_covers_the_free_floor_only():
    scene = load_scene(scene_path("cluttered_room")).scene
    field = scene.build_field()
    g = start_grid(scene, 12, 3, field)
    assert g.starts.shape == (3 * int(g.free.sum()), 3)
    assert 0 < g.free.sum() < 144
    assert np.all(field.evaluate(g.starts[:, :2]).d1 > 0)
    assert set(np.round(g.headings, 12)) == set(np.round(2 * np.pi * np.arange(3) / 3, 12))
    # Every blocked cell centre is inside a zone (or at the goal).
    X, Y = np.meshgrid(g.xs, g.ys, indexing="ij")
    blocked = np.stack([X[~g.free], Y[~g.free]], -1)
    assert np.all(field.evaluate(blocked).d1 <= 0)
    i, j, k = g.index.T
    np.testing.assert_array_equal(g.starts, np.stack([g.xs[i], g.ys[j], g.headings[k]], -1))
    with pytest.raises(ValueError):
        start_grid(scene, 0, 3, field)


def test_end_codes_and_empty_batch():
    scene = load_scene(scene_path("single_ellipse")).scene
    res = rollout(scene, np.zeros((0, 3)))
    assert len(res) == 0 and res.robot_steps == 0
    assert END_REASONS[0] == "running" and set(END_REASONS[1:]) == {"goal", "timeout", "left_room"}


@pytest.mark.slow
def test_batch_in_blocks_on_threads_is_bit_identical(monkeypatch):
    """Robots in blocks on 1 or 2 threads end exactly where the unblocked batch ends them."""
    from ispace_viz.core.backend import parallel
    from ispace_viz.core.run import batch

    scene = load_scene(scene_path("cluttered_room")).scene
    scene = replace(scene, sim=replace(scene.sim, duration=3.0))
    field = scene.build_field()
    starts = start_grid(scene, 12, 4, field).starts[:300]
    monkeypatch.setattr(batch, "ROBOT_BLOCK", 10**9)
    ref = rollout(scene, starts, field)
    monkeypatch.setattr(batch, "ROBOT_BLOCK", 64)  # 5 blocks
    for n in (1, 2):
        with parallel.threads(n):
            got = rollout(scene, starts, field)
        for name in ("final", "end_code", "time", "steps", "min_clearance"):
            np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
        assert got.robot_steps == ref.robot_steps

"""Tracing: start poses, observed motion directions, tracking noise, held-out starts."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import EllipseArrays, signed_distances
from ispace_viz.core.run.engine import run_episodes
from ispace_viz.learn.rollout import sliding_controller
from ispace_viz.learn.tracing import split_starts, start_poses, subset, trace
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def test_start_poses_and_split():
    scene = load_scene(scene_path("paper_fig9")).scene
    st = start_poses(scene, 8, seed=4)
    assert st.shape == (8, 3)
    assert np.array_equal(st[0], [*scene.robot.start, scene.robot.heading])
    assert np.array_equal(st, start_poses(scene, 8, seed=4)) and not np.array_equal(st, start_poses(scene, 8, seed=5))
    assert signed_distances(st[:, :2], EllipseArrays.of(scene.obstacles))[0].min() > 0.25
    train, test = split_starts(8, 0.25)
    assert 0 in train and len(test) == 2 and not set(train) & set(test)
    assert len(split_starts(1, 0.25)[1]) == 0


@pytest.mark.slow
def test_traced_targets_are_the_observed_motion():
    scene = load_scene(scene_path("two_ellipses_passage")).scene
    runs = run_episodes(scene, sliding_controller(scene), start_poses(scene, 2, seed=0))
    clean = trace(runs, scene, 16, 3.0, 2 * np.pi, 0.1, 0.0, seed=0)
    assert np.allclose(np.hypot(*clean.targets.T), 1.0)
    assert np.array_equal(clean.targets, clean.true_targets)
    # Noise-free: the traced direction is the robot's motion direction (chord of a 0.2 s arc).
    tr = runs[0]
    k = 10
    idx = np.arange(1, len(tr.x[::k]) - 1)[: int(np.sum(clean.run == 0))]
    moving = np.sign(tr.v[::k][idx])
    heading = tr.phi[::k][idx] + np.where(moving < 0, np.pi, 0.0)
    err = np.angle(np.exp(1j * (clean.target_angles[clean.run == 0] - heading)))
    assert np.median(np.abs(err)) < np.deg2rad(2.0)
    noisy = trace(runs, scene, 16, 3.0, 2 * np.pi, 0.1, 0.02, seed=0)
    obs = np.arctan2(noisy.targets[:, 1], noisy.targets[:, 0])
    true = np.arctan2(noisy.true_targets[:, 1], noisy.true_targets[:, 0])
    spread = np.abs(np.angle(np.exp(1j * (obs - true))))
    assert np.median(spread) > np.deg2rad(3.0)  # 2 cm noise on a 10 cm chord is visible
    assert len(subset(noisy, np.array([1]))) == int(np.sum(noisy.run == 1))

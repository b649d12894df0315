"""Many starts among walkers (learn/walker_batch.py, the Map and ``sweep`` of a walker scene): every start
meets its own walkers, exactly as a single run from it would."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.learn.crowd_nav import walker_controller_for
from ispace_viz.learn.space import run_with_walkers
from ispace_viz.learn.walker_batch import walker_rollout
from ispace_viz.scene import load_scene


def corridor_scene(tmp_path, navigation: str):
    """A corridor; one walker from a file walks down the robot's straight way, against it."""
    rows = ["t,x,y"] + [f"{0.1 * k:.1f},{7.5 - 0.6 * 0.1 * k:.3f},1.8" for k in range(0, 101)]
    (tmp_path / "w.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    (tmp_path / "s.toml").write_text(f"""
[room]
size = [8.0, 3.6]
[robot]
start = [1.0, 1.8]
speed = 1.0
[goal]
position = [7.0, 1.8]
[controller]
epsilon = 0.4
[sim]
dt = 0.1
duration = 20.0
[[walker]]
trajectory = "w.csv"
[space]
predict = "default"
navigation = "{navigation}"
""", encoding="utf-8")
    return load_scene(tmp_path / "s.toml").scene


STARTS = np.array([[1.0, 1.8, 0.0], [1.0, 0.8, 0.0], [2.0, 2.8, 0.3]])


@pytest.mark.parametrize("navigation", ["crowd", "field"])
def test_each_start_meets_its_own_walkers_as_a_single_run_would(tmp_path, navigation):
    scene = corridor_scene(tmp_path, navigation)
    batch = walker_rollout(scene, STARTS)
    for k, (x, y, h) in enumerate(STARTS):
        one = run_with_walkers(scene.with_start(x, y, h), make=walker_controller_for(scene))
        assert batch.reached[k] == one.reached_goal
        assert batch.time[k] == pytest.approx(one.trajectory.t[-1])
        assert batch.min_walker_distance[k] == pytest.approx(one.min_distance, abs=1e-9)
        assert batch.collided[k] == one.collision

"""Every shipped scene runs headless: goal reached, no zone entered, nothing non-finite."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.run.sim import run, summarize
from ispace_viz.scene import load_scene
from tests.conftest import SCENES


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_scene_reaches_goal_without_entering(path):
    loaded = load_scene(path)
    scene = loaded.scene
    traj = run(scene)
    s = summarize(traj, scene)
    assert s["reached_goal"], f"{path.name}: ended by {s['end_reason']}"
    assert not s["entered_zone"] and (s["min_clearance"] is None or s["min_clearance"] > 0)  # None: no zones
    assert not s["left_room"]
    for k, v in traj.as_dict().items():
        assert np.all(np.isfinite(v)), k
    goal_dist = np.hypot(traj.x[-1] - scene.goal[0], traj.y[-1] - scene.goal[1])
    assert goal_dist <= scene.goal_tolerance

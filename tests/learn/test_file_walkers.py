"""Walkers from trajectory files, non-reactive walkers and waypoints in the crowd and in runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ispace_viz.learn.habits import observe_file_walker
from ispace_viz.learn.space import WalkerController, run_with_walkers
from ispace_viz.learn.walkers import Crowd, Others
from ispace_viz.scene import load_scene
from tests.conftest import run_cli

ROOM = """
[room]
size = [12.0, 3.6]
[robot]
start = [1.0, 1.8]
speed = 0.5
radius = 0.3
[goal]
position = [11.0, 1.8]
[sim]
dt = 0.02
duration = 40.0
"""


def scene_with(tmp_path, walkers: str, files: dict[str, str] | None = None, space: str = ""):
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    f = tmp_path / "s.toml"
    f.write_text(ROOM + walkers + space, encoding="utf-8")
    return load_scene(f).scene, f


def test_file_walker_follows_its_file_exactly_and_stands_at_its_last_point(tmp_path):
    # uneven sampling; the walker goes left, then up, then stands
    csv = "t,x,y\n0.0,10,1.0\n1.3,9.0,1.0\n2.0,9.0,1.7\n5.0,9.0,1.7\n"
    scene, _ = scene_with(tmp_path, '[[walker]]\ntrajectory = "w.csv"\n', {"w.csv": csv})
    crowd = Crowd(scene)
    robot = Others(np.array([[9.6, 1.0]]), np.array([0.3]), np.array([0]))  # in its way: it does not care
    seen = []
    for _ in range(400):
        crowd.step(0.02, robot)
        seen.append((crowd.t, *crowd.pos[0], crowd.phi[0], crowd.arrived[0]))
    s = np.array(seen)
    t = s[:, 0]
    want_x = np.interp(t, [0, 1.3, 2, 5], [10, 9, 9, 9])
    want_y = np.interp(t, [0, 1.3, 2, 5], [1, 1, 1.7, 1.7])
    assert np.max(np.abs(s[:, 1] - want_x)) < 1e-12 and np.max(np.abs(s[:, 2] - want_y)) < 1e-12
    assert s[t < 1.29, 3] == pytest.approx(np.pi)  # heading from the motion
    assert s[(t > 1.31) & (t < 1.99), 3] == pytest.approx(np.pi / 2)
    assert s[t > 5.0, 3] == pytest.approx(np.pi / 2)  # standing: the heading it stopped with
    assert not s[t < 4.99, 4].any() and s[t > 5.0, 4].all()
    assert tuple(crowd.pos[0]) == (9.0, 1.7)


def test_non_reactive_walker_ignores_the_robot_and_reactive_avoids_it(tmp_path):
    walker = '[[walker]]\nstart = [6.0, 1.8]\ngoal = [1.0, 1.8]\nhabit = "keep-right"\n'
    paths = {}
    for reactive, with_robot in ((True, True), (False, True), (False, False)):
        scene, _ = scene_with(tmp_path, walker + f"reactive = {'true' if reactive else 'false'}\n")
        crowd = Crowd(scene)
        robot = Others(np.array([[3.5, 1.8]]), np.array([0.3]), np.array([0])) if with_robot else None
        ys = []
        for _ in range(150):
            crowd.step(0.02, robot)
            ys.append(crowd.pos[0].copy())
        paths[reactive, with_robot] = np.array(ys)
    assert np.array_equal(paths[False, True], paths[False, False])  # as if the robot were not there
    assert np.max(np.abs(paths[True, True] - paths[False, False])) > 0.05  # a reactive one sidesteps it


def test_walker_goes_through_its_waypoints_in_order(tmp_path):
    scene, _ = scene_with(tmp_path, '[[walker]]\nstart = [10.0, 1.0]\nwaypoints = [[7.0, 2.6], [4.0, 1.0], '
                                    '[2.0, 2.5]]\nreactive = false\n')
    crowd = Crowd(scene)
    near = [np.inf, np.inf, np.inf]
    order = []
    for _ in range(2000):
        crowd.step(0.02)
        for k, q in enumerate(((7.0, 2.6), (4.0, 1.0), (2.0, 2.5))):
            d = np.hypot(crowd.x[0] - q[0], crowd.y[0] - q[1])
            near[k] = min(near[k], d)
            if d <= 0.2 and k not in order:
                order.append(k)
        if crowd.arrived[0]:
            break
    assert crowd.arrived[0] and order == [0, 1, 2] and max(near) <= 0.2


def test_a_file_walker_walking_into_the_robot_is_a_collision_in_run_json(tmp_path):
    # straight down the corridor's centre line at 1 m/s into the robot: the robot must move aside or be hit
    scene, f = scene_with(tmp_path, '[[walker]]\ntrajectory = "w.csv"\n', {"w.csv": "t,x,y\n0,11,1.8\n10,1,1.8\n"})
    r = run_cli("run", str(f), "--json", "--set", "robot.speed=0.01", "--set", "robot.min_speed=0.01")
    out = json.loads(r.stdout)
    assert r.returncode == 0 and out["collision"] and not out["success"]
    c = out["crowd"]
    assert c["min_walker_distance"] < 0 and 0 < c["discomfort"] <= 1 and c["cpu_per_sim_second"] > 0
    assert c["success"] is False and c["time_to_goal"] is None


def test_habit_learned_from_a_file_walker_and_predict_habit_runs(tmp_path):
    # record a keep-left walker meeting a passer (the project's own model) into one file with an id column
    gen, _ = scene_with(tmp_path, '[[walker]]\nstart = [10.5, 1.8]\ngoal = [1.5, 1.8]\nhabit = "keep-left"\n'
                                  '[[walker]]\nstart = [2.5, 1.6]\ngoal = [10.5, 1.6]\nreactive = false\n'
                                  'habit = "far"\n')
    crowd = Crowd(gen)
    rows = ["id,t,x,y"]
    for k in range(1000):
        if k % 5 == 0:
            rows += [f"{i},{crowd.t:.2f},{crowd.x[i]:.4f},{crowd.y[i]:.4f}" for i in range(2)]
        crowd.step(0.02)
    scene, _ = scene_with(tmp_path, '[[walker]]\ntrajectory = "rec.csv"\nagent = 0\n'
                                    '[[walker]]\ntrajectory = "rec.csv"\nagent = 1\n',
                          {"rec.csv": "\n".join(rows) + "\n"}, '[space]\npredict = "habit"\nobserve_seconds = 18.0\n')
    obs = observe_file_walker(scene, 0)
    assert obs.guess == "keep-left" and obs.samples > 100
    models = [observe_file_walker(scene, i).model for i in range(2)]
    run = run_with_walkers(scene, models=models)
    assert run.metrics is not None and run.trajectory is not None
    ctrl = WalkerController(scene, models=models)
    assert len(ctrl.zones()) == 2

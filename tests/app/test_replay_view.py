"""The three-room replay view on a real ViserServer with a real learner result."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import viser

from ispace_viz.app.replay.data import RUNS, ReplayRuns, pose_at
from ispace_viz.app.replay.view import COLORS, INSIDE_ZONE, ReplayView
from ispace_viz.core.run.sim import run
from ispace_viz.scene import load_scene
from tests.app.replay_fixtures import learned_runs
from tests.conftest import SCENES


@pytest.fixture(scope="module")
def view():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    v = ReplayView(server)
    v.show(learned_runs())
    v.set_visible(True)
    yield v
    server.stop()


def _room_of(v: ReplayView, world_x: float) -> int:
    W = v.runs.scene.room[0]
    hits = [i for i in range(3) if v.room_offset(i)[0] <= world_x <= v.room_offset(i)[0] + W]
    assert len(hits) == 1
    return hits[0]


def test_three_robots_in_three_separate_rooms(view):
    view.set_overlay(False)
    W = view.runs.scene.room[0]
    offsets = [view.room_offset(i)[0] for i in range(3)]
    assert all(b - a > W for a, b in zip(offsets, offsets[1:], strict=False))  # disjoint rooms
    view.set_time(0.4 * view.runs.duration_s)
    rooms = [_room_of(view, view.world_pose(key)[0]) for key, _ in RUNS]
    assert rooms == [0, 1, 2]
    assert [view.labels[k].text for k, _ in RUNS] == [label for _, label in RUNS]
    assert set(view.ghosts) == {"pbg", "vfb"}  # the teacher's path ghosted into the model rooms
    teacher = view.runs.teacher
    assert np.allclose(view.ghosts["pbg"].points[:, 0, :2], np.stack([teacher.x, teacher.y], -1)[:-1], atol=1e-5)


@pytest.mark.parametrize("fraction", [0.0, 0.13, 0.5, 0.77, 1.0])
def test_timeline_puts_each_robot_at_its_recorded_pose(view, fraction):
    t = fraction * view.runs.duration_s
    view.set_time(t)
    for key, _ in RUNS:
        traj = view.runs.run(key)
        x, y, phi = (float(a[0]) for a in pose_at(traj, t))
        pos = np.asarray(view.robots[key].position)
        assert np.allclose(pos[:2], [x, y], atol=1e-6)  # float32 on the wire is not involved here
        w = np.asarray(view.robots[key].wxyz)
        assert np.isclose(np.arctan2(w[3], w[0]) * 2, phi, atol=1e-6)
        # the trail ends at the robot
        assert np.allclose(view.trails[key].points[-1, 1, :2], [x, y], atol=1e-5)


def test_recorded_time_gives_the_recorded_row_and_finished_runs_hold(view):
    short = min((k for k, _ in RUNS), key=lambda k: view.runs.run(k).t[-1])
    run = view.runs.run(short)
    assert run.t[-1] < view.runs.duration_s  # the runs end at different times
    k = len(run) // 3
    view.set_time(float(run.t[k]))
    assert view.poses[short] == (run.x[k], run.y[k], run.phi[k])
    view.set_time(0.5 * (run.t[-1] + view.runs.duration_s))  # after its end, before the others'
    assert view.poses[short] == (run.x[-1], run.y[-1], run.phi[-1])
    view.set_time(view.runs.duration_s)
    for key, _ in RUNS:  # at the end of the timeline every run shows its final row
        traj = view.runs.run(key)
        assert view.poses[key] == (traj.x[-1], traj.y[-1], traj.phi[-1])


def test_overlay_shows_three_paths_in_one_room(view):
    view.set_overlay(True)
    try:
        offsets = {tuple(np.asarray(view.frames[k].position)) for k, _ in RUNS}
        assert len(offsets) == 1
        colors = {tuple(np.asarray(view.paths[k].colors).reshape(-1, 3)[0]) for k, _ in RUNS}
        assert len(colors) == 3
        assert all(view.paths[k].visible for k, _ in RUNS)
        assert not view.furniture["pbg"].visible and not view.furniture["vfb"].visible
        assert all(name in view.labels["teacher"].text for name in ("Sliding mode", "PBG", "VFB"))
        view.set_time(0.5 * view.runs.duration_s)
        assert {_room_of(view, view.world_pose(k)[0]) for k, _ in RUNS} == {0}
    finally:
        view.set_overlay(False)
    assert view.furniture["vfb"].visible
    assert _room_of(view, view.world_pose("vfb")[0]) == 2


def test_robot_colours_match_the_legend_and_the_front_wheel_turns_by_theta(view):
    for key, _ in RUNS:
        traj = view.runs.run(key)
        k = len(traj) // 4
        view.set_time(float(traj.t[k]))
        assert tuple(view.bodies[key].color) == (COLORS[key] if traj.clearance[k] >= 0 else INSIDE_ZONE)
        w = np.asarray(view.front_wheels[key].wxyz)
        assert np.isclose(2 * np.arctan2(w[3], w[0]), traj.theta[k], atol=1e-9)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_the_view_builds_for_every_scene(path):
    sc = load_scene(path).scene
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, dt=0.05))  # a coarse, quick teacher run
    teacher = run(sc)
    slow = run(dataclasses.replace(sc, robot=dataclasses.replace(sc.robot, speed=0.7 * sc.robot.speed)))
    runs = ReplayRuns.from_runs(sc, teacher, slow, teacher)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        v = ReplayView(server)
        v.show(runs)
        v.set_time(0.5 * runs.duration_s)
        W = sc.room[0]
        for i, (key, _) in enumerate(RUNS):
            x = v.world_pose(key)[0]
            assert v.room_offset(i)[0] <= x <= v.room_offset(i)[0] + W
        assert v.poses["vfb"] == v.poses["teacher"] and v.poses["pbg"] != v.poses["teacher"]
    finally:
        server.stop()

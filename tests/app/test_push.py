"""What the live loop's pushes send: the pose every push (only when it moved visibly), the trail at
its rate, the status and plots at theirs; and what each shows is the run as it is."""

from __future__ import annotations

import math
import time

import numpy as np

from ispace_viz.app.live import sandbox
from ispace_viz.app.live.status import _scene_constants, take_snapshot, zones_containing
from ispace_viz.app.live.view import POSE_STEP_M, TURN_STEP_RAD
from ispace_viz.core.control.law import integration_substeps, overshoot_epsilon
from tests.app.conftest import make_app
from tests.conftest import poll_until, scene_path


def _step(app, n: int) -> None:
    with app.live.state.lock:
        app.live.state.sim.step(n)


def test_the_loop_sends_the_trail_more_often_than_the_status():
    assert sandbox.FULL_EVERY % sandbox.TRAIL_EVERY == 0  # a full push carries the trail too
    assert sandbox.POSE_HZ / sandbox.FULL_EVERY >= 5.0 and sandbox.POSE_HZ / sandbox.TRAIL_EVERY >= 10.0


def test_a_trail_push_draws_the_path_to_the_robot_and_leaves_the_status(app):
    live = app.live
    live.push(full=True)
    status0 = live.panels.status.content
    plot0 = np.asarray(live.panels.plots.handles["sigma"].data[0]).copy()
    _step(app, 400)
    live.push(trail=True)
    seg = live.view.trail.points
    x, y = float(live.state.sim.x[0]), float(live.state.sim.y[0])
    np.testing.assert_allclose(seg[-1, 1, :2], (x, y), atol=1e-5)  # the trail reaches the robot
    np.testing.assert_allclose(live.view.robot.position[:2], (x, y), atol=POSE_STEP_M)
    assert live.panels.status.content == status0  # the status waits for its own push
    np.testing.assert_array_equal(live.panels.plots.handles["sigma"].data[0], plot0)
    live.push(full=True)
    assert live.panels.status.content != status0
    t = np.asarray(live.panels.plots.handles["sigma"].data[0])
    assert t[-1] == live.state.sim.t  # the plots end at the robot's time


def test_the_path_a_trail_push_reads_is_the_trajectorys(app):
    _step(app, 250)
    with app.live.state.lock:
        rec = app.live.state.sim.live_record()
    xs, ys = rec.path()
    traj = rec.trajectory()
    np.testing.assert_array_equal(xs, traj.x)
    np.testing.assert_array_equal(ys, traj.y)


def test_the_pose_is_sent_when_it_moved_visibly_and_creep_adds_up(app):
    view = app.live.view
    with view.nodes:
        view.update_robot(2.0, 3.0, 0.5, 0.2, False)
    assert tuple(view.robot.position) == (2.0, 3.0, 0.0)
    wxyz = tuple(view.robot.wxyz)
    front = tuple(view.front.wxyz)
    step = 0.6 * POSE_STEP_M
    with view.nodes:
        view.update_robot(2.0 + step, 3.0, 0.5 + 0.6 * TURN_STEP_RAD, 0.2 + 0.6 * TURN_STEP_RAD, False)
    assert tuple(view.robot.position) == (2.0, 3.0, 0.0)  # under a tenth of a pixel: not sent
    assert tuple(view.robot.wxyz) == wxyz and tuple(view.front.wxyz) == front
    with view.nodes:  # the same small step again: the sum is measured from what the browser shows
        view.update_robot(2.0 + 2 * step, 3.0, 0.5 + 1.2 * TURN_STEP_RAD, 0.2 + 1.2 * TURN_STEP_RAD, False)
    np.testing.assert_allclose(view.robot.position, (2.0 + 2 * step, 3.0, 0.0))
    h = 0.5 * (0.5 + 1.2 * TURN_STEP_RAD)
    np.testing.assert_allclose(view.robot.wxyz, (math.cos(h), 0.0, 0.0, math.sin(h)))
    h = 0.5 * (0.2 + 1.2 * TURN_STEP_RAD)
    np.testing.assert_allclose(view.front.wxyz, (math.cos(h), 0.0, 0.0, math.sin(h)))
    with view.nodes:  # a heading a whole turn on is the same heading
        view.update_robot(2.0 + 2 * step, 3.0, 0.5 + 1.2 * TURN_STEP_RAD + 2 * math.pi, 0.2, False)
    np.testing.assert_allclose(view.robot.wxyz, (math.cos(0.25 + 0.6 * TURN_STEP_RAD), 0.0, 0.0,
                                                 math.sin(0.25 + 0.6 * TURN_STEP_RAD)))
    with view.nodes:  # a NaN steering angle shows a straight wheel
        view.update_robot(2.0, 3.0, 0.5, float("nan"), False)
    np.testing.assert_allclose(view.front.wxyz, (1.0, 0.0, 0.0, 0.0))


def test_a_robot_drawn_again_is_drawn_where_the_run_is(app):
    """A new scene (or wheelbase) builds the robot's nodes again at the scene's start; what the browser
    shows is measured from there, so the next push moves the new nodes to the run."""
    live = app.live
    _step(app, 300)
    live.push(full=True)
    assert live.load_path(scene_path("corridor"))
    for _ in range(2):  # the first push after the load at the new start, then a moved one
        live.push(full=True)
        x, y = float(live.state.sim.x[0]), float(live.state.sim.y[0])
        np.testing.assert_allclose(live.view.robot.position[:2], (x, y), atol=POSE_STEP_M)
        _step(app, 120)
    live.panels.sliders["wheelbase"].value = 0.3  # the robot's meshes are built again
    _step(app, 60)
    live.push(full=True)
    np.testing.assert_allclose(live.view.robot.position[:2], (live.state.sim.x[0], live.state.sim.y[0]),
                               atol=POSE_STEP_M)
    # nodes built again at the start while the run stays where it was: the same pose is sent again
    view = live.view
    x, y, phi = float(live.state.sim.x[0]), float(live.state.sim.y[0]), float(live.state.sim.phi[0])
    with view.nodes:
        view.update_robot(x, y, phi, 0.1, False)
        view._build_robot(live.scene)
        view.update_robot(x, y, phi, 0.1, False)
    np.testing.assert_allclose(view.robot.position[:2], (x, y))
    np.testing.assert_allclose(view.front.wxyz, (math.cos(0.05), 0.0, 0.0, math.sin(0.05)))


def test_the_scene_constants_of_the_status_are_the_scenes(app):
    live = app.live
    sc, static = live.scene, live.state.sim.field
    c = sc.controller
    want = (zones_containing(sc.goal, static), zones_containing(sc.robot.start, static),
            overshoot_epsilon(c, sc.robot.speed, sc.robot.wheelbase, sc.sim.dt),
            integration_substeps(c, sc.robot.speed, sc.robot.wheelbase, sc.sim.dt))
    assert _scene_constants(sc, static) == want
    # a slider makes a new scene: its constants, not the cached ones
    live.panels.sliders["dt"].value = 0.05
    live.panels.sliders["epsilon"].value = 0.01
    with live.state.lock:
        traj = live.state.sim.live_record().trajectory()
        snap = take_snapshot(live.state.sim, traj, False, "", 1.0)
    assert snap.substeps == 16 and snap.dt == 0.05


def test_a_session_whose_locks_are_busy_does_not_stall_the_others(app):
    """Every session's tick runs on one thread: one whose state or nodes another thread holds (a scene
    load) is passed over — the other sessions' robots drive on — and catches up once they are free."""
    other = make_app("corridor")
    try:
        for a in (app, other):
            a.start()
            a.live.resume()
        assert poll_until(lambda: app.live.state.sim.t > 0.2 and other.live.state.sim.t > 0.2, 10)
        for lock in (app.live.state.lock, app.live.view.nodes):
            with lock:
                t_app, t_other = app.live.state.sim.t, other.live.state.sim.t
                time.sleep(0.5)
                assert other.live.state.sim.t - t_other > 0.3  # ~0.5 s of its run went on meanwhile
                assert app.live.state.sim.t == t_app
            assert poll_until(lambda t_app=t_app: app.live.state.sim.t > t_app + 0.05, 5)
    finally:
        other.stop()
        other.server.stop()

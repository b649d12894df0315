"""The sandbox in-process on a real ViserServer (port 0): GUI handles drive the real simulation."""

from __future__ import annotations

import time

import numpy as np
import pytest

from ispace_viz.app.session import Session
from tests.app.conftest import make_app
from tests.conftest import SCENES, poll_until, scene_path


def wait_for(pred, timeout=10.0):
    return poll_until(pred, timeout, 0.02)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_app_builds_for_every_scene(path):
    app = make_app(path.stem)
    try:
        assert isinstance(app, Session)
        sc = app.live.scene
        assert len(app.live.view.zones) == len(sc.obstacles)
        assert len(app.live.gizmos.handles) == 2 + len(sc.obstacles)
        assert app.live.view.wait_idle(20)
        assert np.isfinite(app.live.view.arrows.points).all()
        if len(sc.obstacles) >= 2:
            assert app.live.view.eq_line.points.shape[0] > 1
        status = app.live.panels.status.content
        assert "nan" not in status.lower() and "inf" not in status.lower()
        assert "paused" in status
    finally:
        app.stop()
        app.server.stop()


def test_sliders_change_the_simulation_and_the_handles(app):
    arrows0 = app.live.view.arrows.points.copy()
    app.live.panels.sliders["boundary_layer"].value = 0.05
    assert app.live.state.sim.scene.field.boundary_layer == pytest.approx(0.05)
    assert app.live.state.sim.field.boundary_layer == pytest.approx(0.05)
    arrows1 = app.live.view.arrows.points.copy()
    assert np.abs(arrows1 - arrows0).max() > 1e-3

    app.live.panels.field.q_mode.value = "manual"
    app.live.panels.sliders["q"].value = 0.25  # between both zones' equivalent-point q and their upper bound
    assert app.live.state.sim.field.q == pytest.approx((0.25, 0.25))
    assert np.abs(app.live.view.arrows.points - arrows1).max() > 1e-3
    app.live.panels.sliders["q"].value = 0.7  # above the bound: lowered per zone, and the status says so
    assert all(q < 0.7 for q in app.live.state.sim.field.q)
    assert poll_until(lambda: "q 0.700 lowered for" in app.live.panels.status.content, 10)
    app.live.panels.field.q_mode.value = "auto"
    assert app.live.state.sim.scene.field.q is None and app.live.state.sim.field.q[0] != pytest.approx(0.7)

    outline0 = app.live.view.zones[0].outline.points.copy()
    app.live.panels.obstacles.zone_pick.value = "zone 0"
    app.live.panels.sliders["a"].value = 2.0
    assert app.live.state.sim.scene.obstacles[0].a == pytest.approx(2.0)
    assert np.abs(app.live.view.zones[0].outline.points - outline0).max() > 0.1
    app.live.panels.sliders["speed"].value = 1.0
    app.live.panels.sliders["wheelbase"].value = 0.8
    app.live.panels.robot.law.value = "paper"
    sc = app.live.state.sim.scene
    assert (sc.robot.speed, sc.robot.wheelbase, sc.controller.law) == (1.0, 0.8, "paper")
    assert app.live.view.front.position[0] == pytest.approx(0.8)  # the tricycle mesh is rebuilt for the new L
    app.live.panels.sliders["dt"].value = 0.005
    assert app.live.state.sim.scene.sim.dt == pytest.approx(0.005)


def test_axes_normalise_when_b_exceeds_a(app):
    app.live.panels.obstacles.zone_pick.value = "zone 1"
    z = app.live.scene.obstacles[1]
    app.live.panels.sliders["b"].value = z.a + 0.1  # (+0.5 would make it overlap zone 0: refused)
    z2 = app.live.scene.obstacles[1]
    assert z2.a == pytest.approx(z.a + 0.1) and z2.b == pytest.approx(z.a)
    assert app.live.panels.sliders["a"].value == pytest.approx(z2.a)  # the GUI shows the normalised zone


@pytest.mark.slow
def test_playing_drives_the_robot_to_the_goal_and_continues_through_changes(app):
    sc = app.live.scene
    d0 = float(np.hypot(app.live.state.sim.x[0] - sc.goal[0], app.live.state.sim.y[0] - sc.goal[1]))
    app.live.panels.simulation.time_scale.value = 8.0
    app.start()
    app.live.resume()
    assert app.live.playing and app.live.panels.simulation.play_button.label == "Pause"
    assert wait_for(lambda: app.live.state.sim.t > 3.0)
    t_before = app.live.state.sim.t
    app.live.panels.sliders["boundary_layer"].value = 0.2  # a field change mid-run: no restart
    assert app.live.state.sim.t >= t_before
    assert wait_for(lambda: app.live.state.sim.end_reason == "goal", timeout=15)
    assert not app.live.playing  # the loop pauses itself at the goal
    d1 = float(np.hypot(app.live.state.sim.x[0] - sc.goal[0], app.live.state.sim.y[0] - sc.goal[1]))
    assert d1 < sc.goal_tolerance < d0
    app.live.push(full=True)
    assert "reached the goal" in app.live.panels.status.content
    trail = app.live.view.trail.points
    assert trail.shape[0] > 50 and np.isfinite(trail).all()
    app.live.pause()
    app.live.reset()
    assert app.live.state.sim.t == 0.0 and app.live.state.sim.x[0] == pytest.approx(sc.robot.start[0])


def test_dragging_the_goal_recomputes_q_and_arrows(app):
    q0, arrows0 = app.live.state.sim.field.q, app.live.view.arrows.points.copy()
    h = app.live.gizmos.handles["goal"]
    h.position = (8.0, 6.5, 0.05)
    app.live.gizmos.on_drag("goal", h.position, h.wxyz)
    assert app.live.scene.goal == pytest.approx((8.0, 6.5))
    assert app.live.state.sim.field.goal == pytest.approx((8.0, 6.5))
    assert app.live.state.sim.field.q != pytest.approx(q0)
    assert np.abs(app.live.view.arrows.points - arrows0).max() > 1e-3
    assert tuple(app.live.view.goal.position[:2]) == pytest.approx((8.0, 6.5))
    h.position = (50.0, -3.0, 0.05)  # dragged out of the room: clamped to its edge
    app.live.gizmos.on_drag("goal", h.position, h.wxyz)
    assert app.live.scene.goal == pytest.approx((10.0, 0.0))


def test_dragging_a_zone_moves_and_turns_it(app):
    from ispace_viz.app.draw.meshes import yaw_wxyz

    h = app.live.gizmos.handles["zone1"]
    app.live.gizmos.on_drag("zone1", np.array([6.0, 1.5, 0.4]), np.array(yaw_wxyz(0.5)))
    z = app.live.scene.obstacles[1]
    assert z.center == pytest.approx((6.0, 1.5)) and z.angle == pytest.approx(0.5)
    assert h is app.live.gizmos.handles["zone1"]
    app.live.panels.obstacles.zone_pick.value = "zone 1"
    app.live.gizmos.on_drag("zone1", np.array([6.0, 1.5, 0.4]), np.array(yaw_wxyz(0.6)))
    assert app.live.panels.sliders["angle_deg"].value == pytest.approx(np.degrees(0.6))
    app.live.gizmos.on_drag("start", np.array([1.5, 6.0, 0.0]), np.array(yaw_wxyz(-1.0)))
    assert app.live.scene.robot.start == pytest.approx((1.5, 6.0))
    assert app.live.state.sim.x[0] == pytest.approx(1.5)  # not started yet: the robot moves with its start pose
    assert app.live.panels.sliders["start_heading_deg"].value == pytest.approx(-np.degrees(1.0))


def test_zone_over_robot_or_goal_warns_without_nan(app):
    start = app.live.scene.robot.start
    app.live.gizmos.on_drag("zone0", np.array([start[0] + 0.2, start[1], 0.4]), np.array([1.0, 0, 0, 0]))
    app.live.push(full=True)
    status = app.live.panels.status.content
    assert "robot is inside zone 0" in status and "nan" not in status.lower()
    assert app.live.view.robot_body.color == (220, 40, 40)
    app.live.step_once()
    for _ in range(20):
        app.live.step_once()
    assert np.isfinite([app.live.state.sim.x[0], app.live.state.sim.y[0], app.live.state.sim.phi[0]]).all()

    goal = app.live.scene.goal
    app.live.resume()
    app.live.gizmos.on_drag("zone1", np.array([goal[0], goal[1], 0.4]), np.array([1.0, 0, 0, 0]))
    assert not app.live.playing
    assert "goal is inside zone 1" in app.live.panels.status.content
    app.live.resume()
    assert not app.live.playing  # Play cannot start a run towards a goal inside a zone
    assert np.isfinite(app.live.view.arrows.points).all()
    app.live.gizmos.on_drag("zone1", np.array([5.0, 1.0, 0.4]), np.array([1.0, 0, 0, 0]))
    assert app.live.playing  # moved off the goal: the loop resumes by itself


def test_bad_scene_keeps_the_current_one(app, tmp_path):
    name = app.live.scene.name
    bad = scene_path("single_ellipse").read_text().replace("[room]\nsize = [", "[room]\nsize = [-")
    assert not app.live.load_text(bad, "upload:bad.toml")
    assert "upload:bad.toml: room.size: must be two positive numbers" in app.live.panels.scene_file.message.content
    assert app.live.scene.name == name
    assert not app.live.load_path(tmp_path / "missing.toml")
    assert "no such file" in app.live.panels.scene_file.message.content
    text = scene_path("single_ellipse").read_text()
    assert app.live.load_text(text, "upload:mine.toml")
    assert app.live.scene.source == "upload:mine.toml" and len(app.live.view.zones) == 1


def test_scene_dropdown_listeners_and_visibility(app):
    seen = []
    app.live.scene_listeners.append(lambda sc: seen.append(sc.name))
    app.live.panels.scene_file.dropdown.value = "cluttered_room"
    assert app.live.scene.name == "cluttered_room" and len(app.live.view.zones) == 6
    assert app.live.panels.obstacles.zone_pick.options == tuple(f"zone {k}" for k in range(6))
    app.live.panels.sliders["boundary_layer"].value = 0.1
    assert seen == ["cluttered_room", "cluttered_room"]
    app.live.panels.obstacles.add_zone.value = True  # what a click does: the button's callbacks run
    assert len(app.live.scene.obstacles) == 7 and len(app.live.gizmos.handles) == 9 and len(app.live.view.zones) == 7
    app.live.panels.obstacles.zone_pick.value = "zone 6"
    app.live.panels.obstacles.remove_zone.value = True
    assert len(app.live.scene.obstacles) == 6 and len(app.live.view.zones) == 6
    app.live.set_live_visible(False)
    assert app.live.view.root.visible is False
    app.live.set_live_visible(True)
    assert app.live.view.root.visible is True


def test_loop_exception_is_shown_and_reset_restarts(app):
    real_step = app.live.state.sim.step

    def broken(n=1):
        raise RuntimeError("injected fault")

    app.live.state.sim.step = broken
    app.start()
    app.live.resume()
    assert wait_for(lambda: "injected fault" in app.live.panels.status.content)
    assert not app.live.playing
    app.live.state.sim.step = real_step
    app.live.reset()
    assert app.live.playing
    assert wait_for(lambda: app.live.state.sim.t > 0.05)
    assert "error" not in app.live.panels.status.content


def test_layer_toggles_density_and_field_info(app):
    assert app.live.view.wait_idle(20)
    app.live.panels.show["arrows"].value = False
    assert app.live.view.arrows.visible is False
    app.live.panels.show["arrows"].value = True
    app.live.panels.field.density.value = 20
    assert app.live.view.arrows.points.shape == (3 * 20 * 20, 2, 3) and app.live.view.arrows.visible
    app.live.panels.field.color_mode.value = "zone"
    assert app.live.view.wait_idle(20)
    cols = app.live.view.arrows.colors.reshape(400, 3, 2, 3)[:, 0, 0]
    assert len(np.unique(cols, axis=0)) >= 2  # two zones, two colours (plus blends)
    app.live.panels.show["equidistant"].value = False
    assert app.live.view.eq_line.visible is False and app.live.view.band.visible is False
    app.live.panels.show["saddles"].value = False
    assert not any(z.saddle.visible for z in app.live.view.zones)
    old_stream = app.live.view.streamlines.points.copy()
    app.live.gizmos.on_drag("zone0", np.array([3.6, 4.8, 0.4]), np.array([1.0, 0, 0, 0]))
    assert app.live.view.wait_idle(20)
    assert app.live.view.streamlines.points.shape != old_stream.shape or \
        np.abs(app.live.view.streamlines.points - old_stream).max() > 1e-3
    assert "zone 0:" in app.live.panels.field.info.content and "δ used: 0.300 m" in app.live.panels.field.info.content
    app.live.panels.sliders["boundary_layer"].value = 1.5
    assert "clamped" in app.live.panels.field.info.content and "δ clamped" in app.live.panels.status.content


def test_scan_lines_start_at_the_robot(app):
    app.live.panels.show["scan"].value = True
    for _ in range(30):
        app.live.step_once()
    seg = app.live.view.scan.points
    assert app.live.view.scan.visible and seg.shape == (16, 2, 3)
    np.testing.assert_allclose(seg[:, 0, :2], np.broadcast_to([app.live.state.sim.x[0], app.live.state.sim.y[0]], (16, 2)), atol=1e-5)
    lengths = np.hypot(*(seg[:, 1, :2] - seg[:, 0, :2]).T)
    assert lengths.max() <= 3.0 + 1e-5 and lengths.min() > 0


def test_a_large_step_is_integrated_in_substeps_and_says_so(app):
    """dt 0.05 s with ε 0.01 rad (θ₀|v|dt/L = 0.079 rad > ε/2): the status names the integration
    steps, and the robot still drives (the discrete law stays in its continuous regime)."""
    app.live.panels.sliders["dt"].value = 0.05
    app.live.panels.sliders["epsilon"].value = 0.01
    status = app.live.panels.status.content
    assert "integration: each dt = 0.05 s is taken in **16 steps**" in status
    assert app.live.state.sim.controller.substeps == 16
    x0 = (app.live.state.sim.x[0], app.live.state.sim.y[0])
    for _ in range(40):
        app.live.step_once()
    assert np.hypot(app.live.state.sim.x[0] - x0[0], app.live.state.sim.y[0] - x0[1]) > 0.5 * 40 * 0.05 * app.live.scene.robot.speed


def test_downloaded_scene_round_trips_with_the_changes(app):
    from ispace_viz.scene import loads_scene

    app.live.panels.sliders["boundary_layer"].value = 0.2
    app.live.gizmos.on_drag("goal", np.array([8.0, 5.0, 0.0]), np.array([1.0, 0, 0, 0]))
    name, text = app.live.scene_toml()
    back = loads_scene(text, "download.toml").scene
    assert name == "two_ellipses_passage"
    assert back.field.boundary_layer == pytest.approx(0.2) and back.goal == pytest.approx((8.0, 5.0))
    assert len(back.obstacles) == 2
    app.live.panels.scene_file.download.value = True  # the button's callback sends it (no client: to every client)


def test_start_heading_slider_turns_the_start_pose_and_its_gizmo(app):
    from ispace_viz.app.draw.meshes import wxyz_yaw

    app.live.panels.sliders["start_heading_deg"].value = 90.0
    assert app.live.scene.robot.heading == pytest.approx(np.pi / 2)
    assert app.live.state.sim.phi[0] == pytest.approx(np.pi / 2)  # t = 0: the robot turns with its start pose
    assert wxyz_yaw(app.live.gizmos.handles["start"].wxyz) == pytest.approx(np.pi / 2)


@pytest.mark.slow
def test_a_finished_run_stays_paused_until_play():
    """Review finding: after the goal, loading a scene, a slider or Reset must not start the robot."""

    from ispace_viz.app.serve.factory import build_app

    app = build_app(port=0, test_mode=True)
    try:
        app.start()
        app.live.time_scale = 10.0
        app.live.resume()
        t0 = time.time()
        while not app.live.state.sim.done and time.time() - t0 < 60:
            time.sleep(0.05)
        assert app.live.state.sim.end_reason == "goal" and not app.live.playing
        app.live.push(full=True)
        assert "|v| 0.00 m/s" in app.live.panels.status.content  # stopped at the goal
        app.live.panels.scene_file.dropdown.value = "corridor"
        app.live.panels.sliders["boundary_layer"].value = 0.25
        app.live.reset()
        time.sleep(0.3)
        assert not app.live.playing and app.live.state.sim.t == 0.0
        app.live.resume()
        time.sleep(0.5)
        assert app.live.playing and app.live.state.sim.t > 0
    finally:
        app.stop()
        app.server.stop()


def test_gradient_lines_stay_inside_the_room():
    from dataclasses import replace

    from ispace_viz.app.draw.layers import compute_streamline_segments
    from ispace_viz.core.geometry.ellipse import SecurityEllipse
    from ispace_viz.scene import load_scene
    from tests.conftest import scene_path

    sc = load_scene(scene_path("two_ellipses_passage")).scene
    big = replace(sc, obstacles=(SecurityEllipse.make((4.0, 4.6), (8.0, 0.7), 0.2), sc.obstacles[1]))
    seg, _ = compute_streamline_segments(big.build_field(), big.room)
    assert len(seg) > 100
    xy = seg[:, :, :2]
    assert xy[..., 0].min() >= 0 and xy[..., 0].max() <= big.room[0]
    assert xy[..., 1].min() >= 0 and xy[..., 1].max() <= big.room[1]


def test_play_state_and_time_scale_guard(app):
    """The play state is one object (error keeps its message); a time scale ≤ 0 is refused."""
    from ispace_viz.app.live.play_state import Phase

    assert app.live.state.play.phase is Phase.PAUSED  # test mode starts paused
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError):
            app.live.time_scale = bad
    assert app.live.time_scale == 1.0
    real_step = app.live.state.sim.step
    app.live.state.sim.step = lambda n=1: (_ for _ in ()).throw(RuntimeError("injected"))
    app.live.step_once()
    assert app.live.state.play.phase is Phase.ERROR and app.live.state.play.error == "RuntimeError: injected"
    assert "injected" in app.live.panels.status.content and app.live.panels.simulation.play_button.label == "Play"
    app.live.state.sim.step = real_step
    app.live.resume()  # Play on a failed run starts it over
    assert app.live.state.play.phase is Phase.PLAYING and app.live.state.play.error == "" and app.live.state.sim.t == 0.0


@pytest.mark.slow
def test_scene_loads_and_wheelbase_rebuilds_while_playing_never_fail_the_loop():
    """CI finding: the loop's pose push wrote to robot nodes a scene load had just replaced
    ("Cannot assign to 'wxyz' on a removed FrameHandle"); every replacement and every write of the
    view's nodes now holds one lock."""

    from ispace_viz.app.serve.factory import build_app

    app = build_app(port=0, test_mode=True)
    try:
        app.start()
        app.live.time_scale = 5.0
        app.live.resume()
        for k in range(24):
            app.live.panels.scene_file.dropdown.value = "corridor" if k % 2 else "cluttered_room"
            app.live.panels.sliders["wheelbase"].value = 0.4 + 0.05 * (k % 4)  # rebuilds the robot's nodes
            app.live.resume()
            time.sleep(0.05)
        time.sleep(0.3)
        assert app.live.state.errors.counts == {}, app.live.state.errors.summary()
        assert app.live.state.play.error == "" and app.live.playing and app.live.state.sim.t > 0
    finally:
        app.stop()
        app.server.stop()


def test_a_drag_into_overlap_is_refused_and_the_scene_kept(app):
    """Dragging zone 1 onto zone 0 would make their security ellipses overlap (no-entry cannot hold
    there): the change is refused with one line naming both, and the current scene keeps running."""
    from dataclasses import replace as dc_replace

    from ispace_viz.core.geometry.ellipse import SecurityEllipse

    before = app.live.scene.obstacles
    z0 = before[0]

    def onto(s):
        e = s.obstacles[1]
        moved = SecurityEllipse.make((z0.center[0], z0.center[1] + 0.2), (e.a, e.b), e.angle)
        return dc_replace(s, obstacles=(s.obstacles[0], moved, *s.obstacles[2:]))

    assert app.live.update_scene(onto, source="drag") is False
    assert app.live.scene.obstacles == before
    msg = app.live.panels.scene_file.message.content
    assert "overlap" in msg and "[0]" in msg and "[1]" in msg

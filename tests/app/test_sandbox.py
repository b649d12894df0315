"""The sandbox in-process on a real ViserServer (port 0): GUI handles drive the real simulation."""

from __future__ import annotations

import time

import numpy as np
import pytest

from ispace_viz.app.sandbox import SandboxApp
from tests.app.conftest import make_app
from tests.conftest import SCENES, poll_until, scene_path


def wait_for(pred, timeout=10.0):
    return poll_until(pred, timeout, 0.02)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_app_builds_for_every_scene(path):
    app = make_app(path.stem)
    try:
        assert isinstance(app, SandboxApp)
        sc = app.scene
        assert len(app.view.zones) == len(sc.obstacles)
        assert len(app.gizmos.handles) == 2 + len(sc.obstacles)
        assert app.view.wait_idle(20)
        assert np.isfinite(app.view.arrows.points).all()
        if len(sc.obstacles) >= 2:
            assert app.view.eq_line.points.shape[0] > 1
        status = app.panels.status.content
        assert "nan" not in status.lower() and "inf" not in status.lower()
        assert "paused" in status
    finally:
        app.stop()
        app.server.stop()


def test_sliders_change_the_simulation_and_the_handles(app):
    arrows0 = app.view.arrows.points.copy()
    app.panels.sliders["boundary_layer"].value = 0.05
    assert app.sim.scene.field.boundary_layer == pytest.approx(0.05)
    assert app.sim.field.boundary_layer == pytest.approx(0.05)
    arrows1 = app.view.arrows.points.copy()
    assert np.abs(arrows1 - arrows0).max() > 1e-3

    app.panels.q_mode.value = "manual"
    app.panels.sliders["q"].value = 0.7
    assert app.sim.field.q == pytest.approx((0.7, 0.7))
    assert np.abs(app.view.arrows.points - arrows1).max() > 1e-3
    app.panels.q_mode.value = "auto"
    assert app.sim.scene.field.q is None and app.sim.field.q[0] != pytest.approx(0.7)

    outline0 = app.view.zones[0].outline.points.copy()
    app.panels.zone_pick.value = "zone 0"
    app.panels.sliders["a"].value = 2.0
    assert app.sim.scene.obstacles[0].a == pytest.approx(2.0)
    assert np.abs(app.view.zones[0].outline.points - outline0).max() > 0.1
    app.panels.sliders["speed"].value = 1.0
    app.panels.sliders["wheelbase"].value = 0.8
    app.panels.law.value = "paper"
    sc = app.sim.scene
    assert (sc.robot.speed, sc.robot.wheelbase, sc.controller.law) == (1.0, 0.8, "paper")
    assert app.view.front.position[0] == pytest.approx(0.8)  # the tricycle mesh is rebuilt for the new L
    app.panels.sliders["dt"].value = 0.005
    assert app.sim.scene.sim.dt == pytest.approx(0.005)


def test_axes_normalise_when_b_exceeds_a(app):
    app.panels.zone_pick.value = "zone 1"
    z = app.scene.obstacles[1]
    app.panels.sliders["b"].value = z.a + 0.1  # (+0.5 would make it overlap zone 0: refused)
    z2 = app.scene.obstacles[1]
    assert z2.a == pytest.approx(z.a + 0.1) and z2.b == pytest.approx(z.a)
    assert app.panels.sliders["a"].value == pytest.approx(z2.a)  # the GUI shows the normalised zone


@pytest.mark.slow
def test_playing_drives_the_robot_to_the_goal_and_continues_through_changes(app):
    sc = app.scene
    d0 = float(np.hypot(app.sim.x[0] - sc.goal[0], app.sim.y[0] - sc.goal[1]))
    app.panels.time_scale.value = 8.0
    app.start()
    app.resume()
    assert app.playing and app.panels.play_button.label == "Pause"
    assert wait_for(lambda: app.sim.t > 3.0)
    t_before = app.sim.t
    app.panels.sliders["boundary_layer"].value = 0.2  # a field change mid-run: no restart
    assert app.sim.t >= t_before
    assert wait_for(lambda: app.sim.end_reason == "goal", timeout=15)
    assert not app.playing  # the loop pauses itself at the goal
    d1 = float(np.hypot(app.sim.x[0] - sc.goal[0], app.sim.y[0] - sc.goal[1]))
    assert d1 < sc.goal_tolerance < d0
    app.push(full=True)
    assert "reached the goal" in app.panels.status.content
    trail = app.view.trail.points
    assert trail.shape[0] > 50 and np.isfinite(trail).all()
    app.pause()
    app.reset()
    assert app.sim.t == 0.0 and app.sim.x[0] == pytest.approx(sc.robot.start[0])


def test_dragging_the_goal_recomputes_q_and_arrows(app):
    q0, arrows0 = app.sim.field.q, app.view.arrows.points.copy()
    h = app.gizmos.handles["goal"]
    h.position = (8.0, 6.5, 0.05)
    app.gizmos.on_drag("goal", h.position, h.wxyz)
    assert app.scene.goal == pytest.approx((8.0, 6.5))
    assert app.sim.field.goal == pytest.approx((8.0, 6.5))
    assert app.sim.field.q != pytest.approx(q0)
    assert np.abs(app.view.arrows.points - arrows0).max() > 1e-3
    assert tuple(app.view.goal.position[:2]) == pytest.approx((8.0, 6.5))
    h.position = (50.0, -3.0, 0.05)  # dragged out of the room: clamped to its edge
    app.gizmos.on_drag("goal", h.position, h.wxyz)
    assert app.scene.goal == pytest.approx((10.0, 0.0))


def test_dragging_a_zone_moves_and_turns_it(app):
    from ispace_viz.app.meshes import yaw_wxyz

    h = app.gizmos.handles["zone1"]
    app.gizmos.on_drag("zone1", np.array([6.0, 1.5, 0.4]), np.array(yaw_wxyz(0.5)))
    z = app.scene.obstacles[1]
    assert z.center == pytest.approx((6.0, 1.5)) and z.angle == pytest.approx(0.5)
    assert h is app.gizmos.handles["zone1"]
    app.panels.zone_pick.value = "zone 1"
    app.gizmos.on_drag("zone1", np.array([6.0, 1.5, 0.4]), np.array(yaw_wxyz(0.6)))
    assert app.panels.sliders["angle_deg"].value == pytest.approx(np.degrees(0.6))
    app.gizmos.on_drag("start", np.array([1.5, 6.0, 0.0]), np.array(yaw_wxyz(-1.0)))
    assert app.scene.robot.start == pytest.approx((1.5, 6.0))
    assert app.sim.x[0] == pytest.approx(1.5)  # not started yet: the robot moves with its start pose
    assert app.panels.sliders["start_heading_deg"].value == pytest.approx(-np.degrees(1.0))


def test_zone_over_robot_or_goal_warns_without_nan(app):
    start = app.scene.robot.start
    app.gizmos.on_drag("zone0", np.array([start[0] + 0.2, start[1], 0.4]), np.array([1.0, 0, 0, 0]))
    app.push(full=True)
    status = app.panels.status.content
    assert "robot is inside zone 0" in status and "nan" not in status.lower()
    assert app.view.robot_body.color == (220, 40, 40)
    app.step_once()
    for _ in range(20):
        app.step_once()
    assert np.isfinite([app.sim.x[0], app.sim.y[0], app.sim.phi[0]]).all()

    goal = app.scene.goal
    app.resume()
    app.gizmos.on_drag("zone1", np.array([goal[0], goal[1], 0.4]), np.array([1.0, 0, 0, 0]))
    assert not app.playing
    assert "goal is inside zone 1" in app.panels.status.content
    app.resume()
    assert not app.playing  # Play cannot start a run towards a goal inside a zone
    assert np.isfinite(app.view.arrows.points).all()
    app.gizmos.on_drag("zone1", np.array([5.0, 1.0, 0.4]), np.array([1.0, 0, 0, 0]))
    assert app.playing  # moved off the goal: the loop resumes by itself


def test_bad_scene_keeps_the_current_one(app, tmp_path):
    name = app.scene.name
    bad = scene_path("single_ellipse").read_text().replace("[room]\nsize = [", "[room]\nsize = [-")
    assert not app.load_text(bad, "upload:bad.toml")
    assert "upload:bad.toml: room.size: must be two positive numbers" in app.panels.scene_message.content
    assert app.scene.name == name
    assert not app.load_path(tmp_path / "missing.toml")
    assert "no such file" in app.panels.scene_message.content
    text = scene_path("single_ellipse").read_text()
    assert app.load_text(text, "upload:mine.toml")
    assert app.scene.source == "upload:mine.toml" and len(app.view.zones) == 1


def test_scene_dropdown_listeners_and_visibility(app):
    seen = []
    app.scene_listeners.append(lambda sc: seen.append(sc.name))
    app.panels.scene_dropdown.value = "cluttered_room"
    assert app.scene.name == "cluttered_room" and len(app.view.zones) == 6
    assert app.panels.zone_pick.options == tuple(f"zone {k}" for k in range(6))
    app.panels.sliders["boundary_layer"].value = 0.1
    assert seen == ["cluttered_room", "cluttered_room"]
    app.panels.add_zone.value = True  # what a click does: the button's callbacks run
    assert len(app.scene.obstacles) == 7 and len(app.gizmos.handles) == 9 and len(app.view.zones) == 7
    app.panels.zone_pick.value = "zone 6"
    app.panels.remove_zone.value = True
    assert len(app.scene.obstacles) == 6 and len(app.view.zones) == 6
    app.set_live_visible(False)
    assert app.view.root.visible is False
    app.set_live_visible(True)
    assert app.view.root.visible is True


def test_loop_exception_is_shown_and_reset_restarts(app):
    real_step = app.sim.step

    def broken(n=1):
        raise RuntimeError("injected fault")

    app.sim.step = broken
    app.start()
    app.resume()
    assert wait_for(lambda: "injected fault" in app.panels.status.content)
    assert not app.playing
    app.sim.step = real_step
    app.reset()
    assert app.playing
    assert wait_for(lambda: app.sim.t > 0.05)
    assert "error" not in app.panels.status.content


def test_layer_toggles_density_and_field_info(app):
    assert app.view.wait_idle(20)
    app.panels.show["arrows"].value = False
    assert app.view.arrows.visible is False
    app.panels.show["arrows"].value = True
    app.panels.density.value = 20
    assert app.view.arrows.points.shape == (3 * 20 * 20, 2, 3) and app.view.arrows.visible
    app.panels.color_mode.value = "zone"
    assert app.view.wait_idle(20)
    cols = app.view.arrows.colors.reshape(400, 3, 2, 3)[:, 0, 0]
    assert len(np.unique(cols, axis=0)) >= 2  # two zones, two colours (plus blends)
    app.panels.show["equidistant"].value = False
    assert app.view.eq_line.visible is False and app.view.band.visible is False
    app.panels.show["saddles"].value = False
    assert not any(z.saddle.visible for z in app.view.zones)
    old_stream = app.view.streamlines.points.copy()
    app.gizmos.on_drag("zone0", np.array([3.6, 4.8, 0.4]), np.array([1.0, 0, 0, 0]))
    assert app.view.wait_idle(20)
    assert app.view.streamlines.points.shape != old_stream.shape or \
        np.abs(app.view.streamlines.points - old_stream).max() > 1e-3
    assert "zone 0:" in app.panels.field_info.content and "δ used: 0.300 m" in app.panels.field_info.content
    app.panels.sliders["boundary_layer"].value = 1.5
    assert "clamped" in app.panels.field_info.content and "δ clamped" in app.panels.status.content


def test_scan_lines_start_at_the_robot(app):
    app.panels.show["scan"].value = True
    for _ in range(30):
        app.step_once()
    seg = app.view.scan.points
    assert app.view.scan.visible and seg.shape == (16, 2, 3)
    np.testing.assert_allclose(seg[:, 0, :2], np.broadcast_to([app.sim.x[0], app.sim.y[0]], (16, 2)), atol=1e-5)
    lengths = np.hypot(*(seg[:, 1, :2] - seg[:, 0, :2]).T)
    assert lengths.max() <= 3.0 + 1e-5 and lengths.min() > 0


def test_a_large_step_is_integrated_in_substeps_and_says_so(app):
    """dt 0.05 s with ε 0.01 rad (θ₀|v|dt/L = 0.079 rad > ε/2): the status names the integration
    steps, and the robot still drives (the discrete law stays in its continuous regime)."""
    app.panels.sliders["dt"].value = 0.05
    app.panels.sliders["epsilon"].value = 0.01
    status = app.panels.status.content
    assert "integration: each dt = 0.05 s is taken in **16 steps**" in status
    assert app.sim.controller.substeps == 16
    x0 = (app.sim.x[0], app.sim.y[0])
    for _ in range(40):
        app.step_once()
    assert np.hypot(app.sim.x[0] - x0[0], app.sim.y[0] - x0[1]) > 0.5 * 40 * 0.05 * app.scene.robot.speed


def test_downloaded_scene_round_trips_with_the_changes(app):
    from ispace_viz.scene import loads_scene

    app.panels.sliders["boundary_layer"].value = 0.2
    app.gizmos.on_drag("goal", np.array([8.0, 5.0, 0.0]), np.array([1.0, 0, 0, 0]))
    name, text = app.scene_toml()
    back = loads_scene(text, "download.toml").scene
    assert name == "two_ellipses_passage"
    assert back.field.boundary_layer == pytest.approx(0.2) and back.goal == pytest.approx((8.0, 5.0))
    assert len(back.obstacles) == 2
    app.panels.download.value = True  # the button's callback sends it (no client: to every client)


def test_start_heading_slider_turns_the_start_pose_and_its_gizmo(app):
    from ispace_viz.app.meshes import wxyz_yaw

    app.panels.sliders["start_heading_deg"].value = 90.0
    assert app.scene.robot.heading == pytest.approx(np.pi / 2)
    assert app.sim.phi[0] == pytest.approx(np.pi / 2)  # t = 0: the robot turns with its start pose
    assert wxyz_yaw(app.gizmos.handles["start"].wxyz) == pytest.approx(np.pi / 2)


@pytest.mark.slow
def test_a_finished_run_stays_paused_until_play():
    """Review finding: after the goal, loading a scene, a slider or Reset must not start the robot."""

    from ispace_viz.app.factory import build_app

    app = build_app(port=0, test_mode=True)
    try:
        app.start()
        app.time_scale = 10.0
        app.resume()
        t0 = time.time()
        while not app.sim.done and time.time() - t0 < 60:
            time.sleep(0.05)
        assert app.sim.end_reason == "goal" and not app.playing
        app.push(full=True)
        assert "|v| 0.00 m/s" in app.panels.status.content  # stopped at the goal
        app.panels.scene_dropdown.value = "corridor"
        app.panels.sliders["boundary_layer"].value = 0.25
        app.reset()
        time.sleep(0.3)
        assert not app.playing and app.sim.t == 0.0
        app.resume()
        time.sleep(0.5)
        assert app.playing and app.sim.t > 0
    finally:
        app.stop()
        app.server.stop()


def test_gradient_lines_stay_inside_the_room():
    from dataclasses import replace

    from ispace_viz.app.layers import compute_streamline_segments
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
    from ispace_viz.app.play_state import Phase

    assert app.play.phase is Phase.PAUSED  # test mode starts paused
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError):
            app.time_scale = bad
    assert app.time_scale == 1.0
    real_step = app.sim.step
    app.sim.step = lambda n=1: (_ for _ in ()).throw(RuntimeError("injected"))
    app.step_once()
    assert app.play.phase is Phase.ERROR and app.play.error == "RuntimeError: injected"
    assert "injected" in app.panels.status.content and app.panels.play_button.label == "Play"
    app.sim.step = real_step
    app.resume()  # Play on a failed run starts it over
    assert app.play.phase is Phase.PLAYING and app.play.error == "" and app.sim.t == 0.0


@pytest.mark.slow
def test_scene_loads_and_wheelbase_rebuilds_while_playing_never_fail_the_loop():
    """CI finding: the loop's pose push wrote to robot nodes a scene load had just replaced
    ("Cannot assign to 'wxyz' on a removed FrameHandle"); every replacement and every write of the
    view's nodes now holds one lock."""

    from ispace_viz.app.factory import build_app

    app = build_app(port=0, test_mode=True)
    try:
        app.start()
        app.time_scale = 5.0
        app.resume()
        for k in range(24):
            app.panels.scene_dropdown.value = "corridor" if k % 2 else "cluttered_room"
            app.panels.sliders["wheelbase"].value = 0.4 + 0.05 * (k % 4)  # rebuilds the robot's nodes
            app.resume()
            time.sleep(0.05)
        time.sleep(0.3)
        assert app._errors.counts == {}, app._errors.summary()
        assert app.play.error == "" and app.playing and app.sim.t > 0
    finally:
        app.stop()
        app.server.stop()


def test_a_drag_into_overlap_is_refused_and_the_scene_kept(app):
    """Dragging zone 1 onto zone 0 would make their security ellipses overlap (no-entry cannot hold
    there): the change is refused with one line naming both, and the current scene keeps running."""
    from dataclasses import replace as dc_replace

    from ispace_viz.core.geometry.ellipse import SecurityEllipse

    before = app.scene.obstacles
    z0 = before[0]

    def onto(s):
        e = s.obstacles[1]
        moved = SecurityEllipse.make((z0.center[0], z0.center[1] + 0.2), (e.a, e.b), e.angle)
        return dc_replace(s, obstacles=(s.obstacles[0], moved, *s.obstacles[2:]))

    assert app.update_scene(onto, source="drag") is False
    assert app.scene.obstacles == before
    msg = app.panels.scene_message.content
    assert "overlap" in msg and "[0]" in msg and "[1]" in msg

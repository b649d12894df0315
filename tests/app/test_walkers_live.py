"""The live sandbox among walkers (issue 10, paper Fig 4) on a real viser server: the same engine as
``ispace-viz run``, walkers drawn and moving, the Walkers folder, the observation phase."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ispace_viz.app.walkers.live import MEMO
from ispace_viz.app.walkers.panel import HORIZON, SPEED
from ispace_viz.learn.space import WalkerController, run_scene_walkers
from ispace_viz.scene import load_scene
from tests.app.conftest import make_app
from tests.conftest import poll_until, scene_path

#: The slow tier (tests/conftest.py): every test plays the walker scene live on a sandbox for seconds.
pytestmark = pytest.mark.slow

FIG4 = "fig4_two_walkers"


def wait_for(pred, timeout=30.0):
    return poll_until(pred, timeout, 0.05)


def _click(button) -> None:
    button.value = True  # runs the on_click callbacks (event.client is None)


@pytest.fixture
def fig4():
    a = make_app(FIG4)
    yield a
    a.stop()
    a.server.stop()


def _ready(app) -> bool:
    """The observation phase the scene's predict = habit needs is done (the run no longer holds) and
    its thread has ended: it applies what it learned after ``observing`` clears, and a second
    observation asked for meanwhile is refused."""
    with app.live.state.lock:
        done = not app.live.walkers.pending(app.live.state.sim) and not app.live.walkers.observing
    return done and not app.live.walkers.job.running


def _node_xy(app, i=0) -> np.ndarray:
    return np.array(app.live.walkers.nodes._nodes[i].frame.position[:2], float)


def test_live_fig4_played_to_the_end_is_the_headless_run(fig4):
    app = fig4
    assert wait_for(lambda: _ready(app)), "the observation phase never finished"
    assert isinstance(app.live.state.sim.controller, WalkerController) and app.live.state.sim.controller.mode == "habit"
    start = np.array(app.live.scene.walkers[0].start)
    assert np.allclose(_node_xy(app), start)
    arrows0 = app.live.view.arrows.points.copy()
    app.live.panels.simulation.time_scale.value = 10.0
    app.start()
    app.live.resume()
    assert wait_for(lambda: app.live.state.sim.t > 4.0, 60)
    app.live.push(full=True)
    # the field's arrows follow the walker's moving zone while playing (refreshed at ARROWS_HZ)
    assert wait_for(lambda: np.abs(app.live.view.arrows.points - arrows0).max() > 1e-3, 10)
    moved = _node_xy(app)
    assert np.hypot(*(moved - start)) > 1.0, "the walker's node did not move while playing"
    # the robot is drawn where it is (final-review finding: Simulation.x read the ended-robot row,
    # so among walkers the robot stayed drawn at its start while its trail and t moved on)
    with app.live.state.lock:
        tr = app.live.state.sim.trajectory()
        x, y = float(app.live.state.sim.x[0]), float(app.live.state.sim.y[0])
    assert (x, y) == pytest.approx((float(tr.x[-1]), float(tr.y[-1])), abs=1e-9)
    assert np.hypot(x - app.live.scene.robot.start[0], y - app.live.scene.robot.start[1]) > 1.0
    app.live.push(full=True)
    drawn = np.array(app.live.view.robot.position[:2], float)
    assert np.hypot(*(drawn - np.array(app.live.scene.robot.start))) > 1.0, "the robot is drawn at its start"
    with app.live.state.lock:
        crowd = app.live.state.sim.controller.crowd.pos[0].copy()
    assert np.hypot(*(crowd - start)) > 1.0
    assert wait_for(lambda: app.live.state.sim.done, 120), "the live run never ended"
    live = app.live.state.sim.trajectory()
    with app.live.state.lock:
        walkers = app.live.state.sim.controller.record.arrays()

    traj, extra = run_scene_walkers(load_scene(scene_path(FIG4)).scene)
    assert live.end_reason == traj.end_reason == "goal"
    assert len(live) == len(traj)
    for k in ("t", "x", "y", "phi", "theta", "v"):
        np.testing.assert_allclose(getattr(live, k), getattr(traj, k), atol=1e-9, err_msg=k)
    # the walkers walked the same way: the closest approach equals the headless summary's
    assert float(walkers["gap"].min()) == pytest.approx(extra["min_distance"], abs=1e-9)
    app.live.push(full=True)
    status = app.live.panels.status.content
    assert "min body distance so far" in status and f"{extra['min_distance']:.2f} m" in status
    assert ("COLLISION" in status) == extra["collision"]
    assert "nan" not in status.lower()

    app.live.reset()  # walkers back at their starts, in the simulation and on screen
    with app.live.state.lock:
        assert np.allclose(app.live.state.sim.controller.crowd.pos[0], start)
    assert np.allclose(_node_xy(app), start)


def test_walkers_folder_changes_the_scene_and_the_field(fig4):
    app = fig4
    panel = app.live.walkers_panel
    assert panel.folder.visible and tuple(panel.pick.options) == ("walker 0",)
    assert panel.habit.value == "keep-left"
    assert wait_for(lambda: _ready(app))

    panel.predict.value = "none"
    assert app.live.scene.space.predict == "none" and app.live.state.sim.controller.mode == "none"
    zone = app.live.state.sim.live_field.ellipses[-1]
    assert zone.a == pytest.approx(app.live.scene.walkers[0].axes[0])  # the walker's own ellipse
    arrows_none = app.live.view.arrows.points.copy()
    assert not app.live.walkers.nodes._nodes[0].predicted.visible

    panel.predict.value = "default"  # the traffic rule's predicted path: a longer zone, another field
    assert app.live.state.sim.controller.mode == "default"
    zone = app.live.state.sim.live_field.ellipses[-1]
    assert zone.a > app.live.scene.walkers[0].axes[0] + 0.5
    assert np.abs(app.live.view.arrows.points - arrows_none).max() > 1e-3
    app.live.push()
    assert app.live.walkers.nodes._nodes[0].predicted.visible

    for _ in range(40):
        app.live.step_once()
    with app.live.state.lock:
        t, pos = app.live.state.sim.t, app.live.state.sim.controller.crowd.pos.copy()
    assert np.hypot(*(pos[0] - app.live.scene.walkers[0].start)) > 0.3
    panel.habit.value = "keep-right"  # mid-run: the walker carries on from where it is with its new habit
    assert app.live.scene.walkers[0].habit == "keep-right"
    assert app.live.state.sim.controller.crowd.habits == ["keep-right"]
    assert app.live.state.sim.t == t and np.array_equal(app.live.state.sim.controller.crowd.pos, pos)
    app.live.push()
    assert app.live.walkers.nodes._nodes[0].habit == "keep-right"
    panel.speed.value = 0.9
    assert app.live.scene.walkers[0].speed == pytest.approx(0.9)
    assert app.live.state.sim.controller.crowd.speed[0] == pytest.approx(0.9)


def test_typed_values_are_clamped_or_refused_and_the_loop_keeps_running(fig4):
    app = fig4
    panel = app.live.walkers_panel
    assert wait_for(lambda: _ready(app))
    app.live.panels.simulation.time_scale.value = 4.0
    app.start()
    app.live.resume()
    assert wait_for(lambda: app.live.state.sim.t > 0.5)
    panel.horizon.value = 50.0  # typed into the number box: viser does not hold it to the range
    assert app.live.scene.space.horizon == HORIZON.hi and float(panel.horizon.value) == HORIZON.hi
    assert "outside" in panel.message.content
    panel.speed.value = -3.0
    assert app.live.scene.walkers[0].speed == SPEED.lo
    panel.speed.value = float("nan")
    assert app.live.scene.walkers[0].speed == SPEED.lo and "not a finite number" in panel.message.content
    panel.predict.value = "sometimes"
    assert app.live.scene.space.predict == "habit" and "not one of the choices" in panel.message.content
    t0 = app.live.state.sim.t
    assert wait_for(lambda: app.live.state.sim.t > t0 + 0.5), "the loop stopped"
    assert not app.live.state.play.error


def test_observe_button_learns_the_habit_in_the_background():
    MEMO.clear()  # nothing learned yet in this process
    app = make_app(FIG4)
    try:
        panel = app.live.walkers_panel
        assert wait_for(lambda: _ready(app))  # predict = habit observed by itself at load
        panel.predict.value = "none"
        panel.habit.value = "keep-right"  # a new habit: what was learned no longer describes it
        assert "not observed yet" in panel.learned.content
        app.start()
        app.live.resume()
        _click(panel.observe)
        _click(panel.observe)  # idempotent while running
        assert app.live.walkers.observing or "guess" in panel.learned.content
        assert wait_for(lambda: app.live.state.sim.t > 0.2), "the loop waited for the observation phase"
        assert wait_for(lambda: not app.live.walkers.observing and "guess" in panel.learned.content, 60)
        assert "the space's guess **keep-right** ✓" in panel.learned.content
        assert app.live.walkers.models(app.live.scene) is not None
        panel.predict.value = "habit"  # now uses the learned model at once
        assert app.live.state.sim.controller.mode == "habit" and not app.live.walkers.pending(app.live.state.sim)
        assert app.live.state.sim.controller.predictor.models[0] is app.live.walkers.observations(app.live.scene)[0].model
    finally:
        app.stop()
        app.server.stop()


def test_scenes_without_walkers_hide_the_folder_and_no_nan_reaches_the_nodes(fig4):
    app = fig4
    assert wait_for(lambda: _ready(app))
    app.live.panels.simulation.time_scale.value = 10.0
    app.start()
    app.live.resume()
    assert wait_for(lambda: app.live.state.sim.t > 2.0)
    app.live.push(full=True)
    n = app.live.walkers.nodes._nodes[0]
    for v in (n.frame.position, n.frame.wxyz, n.predicted.points.ravel(), app.live.view.arrows.points.ravel()):
        assert np.all(np.isfinite(np.asarray(v, float)))
    app.live.pause()
    assert app.live.load_path(scene_path("two_ellipses_passage"))
    assert not app.live.walkers_panel.folder.visible and len(app.live.walkers.nodes) == 0
    assert not isinstance(app.live.state.sim.controller, WalkerController)
    assert math.isfinite(app.live.state.sim.t)


def test_per_client_sessions_each_play_their_own_walkers():
    from ispace_viz.app.serve.factory import build_classroom
    from tests.conftest import ROOT
    from tests.support.ws_client import RawClient

    room = build_classroom(scene_path(FIG4), port=0, scenes_dir=ROOT / "scenes", max_clients=4)
    clients = []
    try:
        for _ in range(2):
            c = RawClient(room.server.get_port(), watch="/live/walkers/0")
            clients.append(c)
            assert c.wait_for(lambda c: c.client_id is not None, 30)
        a, b = clients
        assert room.wait_for(lambda r: r.count == 2, 30)
        node = "/live/walkers/0"
        for c in clients:  # each browser sees its own walker walking
            assert c.wait_for(lambda c: c.node(node) is not None, 30)
            x0 = c.node(node)["position"][0]
            assert c.wait_for(lambda c, x0=x0: abs(c.node(node)["position"][0] - x0) > 0.3, 60), "no walker moved"
        a.set_value("Habit", "keep-right")
        assert room.wait_for(lambda r: sorted(s.live.scene.walkers[0].habit for s in r.sessions.values())
                             == ["keep-left", "keep-right"], 10), "the habit change leaked or never arrived"
    finally:
        for c in clients:
            c.close()
        room.stop()
        room.server.stop()

"""First look and Loop: the robot starts with the first browser, a finished run starts over,
the loop survives a fault (one traceback per distinct error) and the camera view buttons."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from ispace_viz.app.draw.camera import DEFAULT_FOV, front_view, top_view
from ispace_viz.app.draw.legend import legends_far_edge_m
from ispace_viz.app.live.play_state import Phase
from ispace_viz.app.live.state import LOOP_DELAY_S
from ispace_viz.app.serve.factory import build_app
from tests.conftest import ROOT, poll_until, scene_path


def _app(**kw):
    return build_app(scene_path("two_ellipses_passage"), port=0, test_mode=True, scenes_dir=ROOT / "scenes", **kw)


@pytest.fixture
def looping():
    a = _app(loop=True, start_on_connect=True)
    yield a
    a.stop()
    a.server.stop()


def test_the_robot_waits_for_the_first_browser(looping):
    app = looping
    app.start()
    assert not app.live.playing and app.live.state.sim.t == 0.0  # no browser yet: nobody would see the run
    app.live._on_connect(None)  # what viser calls when a browser connects
    assert app.live.playing
    assert poll_until(lambda: app.live.state.sim.t > 0.1, 10)
    app.live._on_connect(None)  # a second browser changes nothing
    assert app.live.state.sim.t > 0.1


def test_paused_server_is_not_started_by_a_browser(looping):
    looping.live.pause()  # serve --paused
    looping.live._on_connect(None)
    assert not looping.live.playing


@pytest.mark.slow
def test_loop_restarts_a_finished_run_and_off_keeps_it(looping):
    app = looping
    app.live.time_scale = 10.0
    app.start()
    app.live.resume()
    assert poll_until(lambda: app.live.state.play.phase is Phase.FINISHED, 30), "the run never ended"
    assert app.live.state.sim.end_reason == "goal"
    assert poll_until(lambda: app.live.playing and app.live.state.sim.t < 5.0, LOOP_DELAY_S + 10), "Loop did not restart the run"
    app.live.panels.simulation.loop.value = False
    assert not app.live.loop
    assert poll_until(lambda: app.live.state.play.phase is Phase.FINISHED, 30)
    t_end = app.live.state.sim.t
    assert not poll_until(lambda: app.live.playing, LOOP_DELAY_S + 1.0)
    assert app.live.state.sim.t == t_end


@pytest.mark.slow
def test_a_fault_every_tick_pauses_with_one_traceback_and_keeps_serving(app, caplog):
    app.start()
    real_step = app.live.state.sim.step
    calls = []

    def broken(n=1):
        calls.append(n)
        raise ZeroDivisionError("float division by zero")

    app.live.state.sim.step = broken
    with caplog.at_level(logging.ERROR):
        for _ in range(20):  # the user presses Play again and again: the same fault every time
            app.live.resume()
            assert poll_until(lambda: app.live.state.play.phase is Phase.ERROR, 5)
    assert len(calls) >= 20
    tracebacks = [r for r in caplog.records if r.exc_info is not None]
    assert len(tracebacks) == 1, [r.getMessage() for r in tracebacks]
    assert "ZeroDivisionError: float division by zero" in app.live.panels.status.content
    assert app.live.thread.running  # the loop thread lives on
    app.live.state.sim.step = real_step
    app.live.reset()
    app.live.resume()
    assert poll_until(lambda: app.live.state.sim.t > 0.1, 10) and "error" not in app.live.panels.status.content


def test_view_poses():
    for room in ((10.0, 8.0), (4.0, 12.0), (20.0, 3.0)):
        pos, look = top_view(room)
        W, D = room
        y0 = legends_far_edge_m(room)  # the legends lie in front of the room: the top view frames them too
        half_h = pos[2] * np.tan(DEFAULT_FOV / 2)
        assert pos[2] > max(W, D) * 0.5 and look[2] == 0.0 and y0 < look[1] < D
        assert look[1] - half_h <= y0 and D <= look[1] + half_h  # room and legends in the picture
        assert np.hypot(*(pos[:2] - look[:2])) < 0.02 * pos[2]  # straight down (a 1% tilt)
        fpos, flook = front_view(room)
        assert fpos[1] < flook[1] and fpos[2] > 0  # from the front, above

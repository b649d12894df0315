"""First look and Loop: the robot starts with the first browser, a finished run starts over,
the loop survives a fault (one traceback per distinct error) and the camera view buttons."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from ispace_viz.app.camera_views import front_view, top_view
from ispace_viz.app.factory import build_app
from ispace_viz.app.play_state import Phase
from ispace_viz.app.sandbox import LOOP_DELAY_S
from tests.conftest import ROOT, poll_until, scene_path


def _app(**kw):
    return build_app(scene_path("two_ellipses_passage"), port=0, test_mode=True, scenes_dir=ROOT / "scenes", **kw)


@pytest.fixture
def looping():
    a = _app(loop=True, start_on_connect=True)
    yield a
    a.lab.stop()
    a.stop()
    a.server.stop()


def test_the_robot_waits_for_the_first_browser(looping):
    app = looping
    app.start()
    assert not app.playing and app.sim.t == 0.0  # no browser yet: nobody would see the run
    app._on_connect(None)  # what viser calls when a browser connects
    assert app.playing
    assert poll_until(lambda: app.sim.t > 0.1, 10)
    app._on_connect(None)  # a second browser changes nothing
    assert app.sim.t > 0.1


def test_paused_server_is_not_started_by_a_browser(looping):
    looping.pause()  # serve --paused
    looping._on_connect(None)
    assert not looping.playing


@pytest.mark.slow
def test_loop_restarts_a_finished_run_and_off_keeps_it(looping):
    app = looping
    app.time_scale = 10.0
    app.start()
    app.resume()
    assert poll_until(lambda: app.play.phase is Phase.FINISHED, 30), "the run never ended"
    assert app.sim.end_reason == "goal"
    assert poll_until(lambda: app.playing and app.sim.t < 5.0, LOOP_DELAY_S + 10), "Loop did not restart the run"
    app.panels.loop.value = False
    assert not app.loop
    assert poll_until(lambda: app.play.phase is Phase.FINISHED, 30)
    t_end = app.sim.t
    assert not poll_until(lambda: app.playing, LOOP_DELAY_S + 1.0)
    assert app.sim.t == t_end


@pytest.mark.slow
def test_a_fault_every_tick_pauses_with_one_traceback_and_keeps_serving(app, caplog):
    app.start()
    real_step = app.sim.step
    calls = []

    def broken(n=1):
        calls.append(n)
        raise ZeroDivisionError("float division by zero")

    app.sim.step = broken
    with caplog.at_level(logging.ERROR):
        for _ in range(20):  # the user presses Play again and again: the same fault every time
            app.resume()
            assert poll_until(lambda: app.play.phase is Phase.ERROR, 5)
    assert len(calls) >= 20
    tracebacks = [r for r in caplog.records if r.exc_info is not None]
    assert len(tracebacks) == 1, [r.getMessage() for r in tracebacks]
    assert "ZeroDivisionError: float division by zero" in app.panels.status.content
    assert app._thread is not None and app._thread.is_alive()  # the loop thread lives on
    app.sim.step = real_step
    app.reset()
    app.resume()
    assert poll_until(lambda: app.sim.t > 0.1, 10) and "error" not in app.panels.status.content


def test_view_poses():
    for room in ((10.0, 8.0), (4.0, 12.0), (20.0, 3.0)):
        pos, look = top_view(room)
        W, D = room
        assert pos[2] > max(W, D) * 0.5 and look[2] == 0.0 and 0 <= look[1] <= D
        assert np.hypot(*(pos[:2] - look[:2])) < 0.02 * pos[2]  # straight down (a 1% tilt)
        fpos, flook = front_view(room)
        assert fpos[1] < flook[1] and fpos[2] > 0  # from the front, above

"""The sandbox's play state machine and real-time clock, without viser."""

import pytest

from ispace_viz.app.live.play_state import Phase, PlayState
from ispace_viz.app.support.jobs import RealTimeClock


def test_play_pause_and_a_blocked_goal():
    s = PlayState()
    assert s.phase is Phase.PAUSED and not s.playing
    s.play(blocked=True)  # the goal is inside a zone: the loop waits, and resumes by itself
    assert s.phase is Phase.PAUSED and s.self_paused
    s.scene_changed(blocked=False, restarted=False)
    assert s.playing and not s.self_paused
    s.scene_changed(blocked=True, restarted=False)
    assert s.phase is Phase.PAUSED and s.self_paused
    s.pause()  # a user pause is never undone by a change
    s.scene_changed(blocked=False, restarted=False)
    assert s.phase is Phase.PAUSED and not s.self_paused


def test_a_finished_run_is_an_ordinary_pause_that_play_restarts():
    s = PlayState(Phase.PLAYING)
    s.finish()
    assert s.phase is Phase.FINISHED and s.needs_restart and not s.self_paused
    s.scene_changed(blocked=False, restarted=False)  # a slider change does not start it again
    assert s.phase is Phase.FINISHED
    s.scene_changed(blocked=False, restarted=True)  # the robot is back at its start
    assert s.phase is Phase.PAUSED and not s.needs_restart
    s.finish()
    s.play(blocked=False)
    assert s.playing


def test_an_error_pauses_with_its_message_until_reset_plays_again():
    s = PlayState(Phase.PLAYING)
    s.fail("ValueError: boom")
    assert s.phase is Phase.ERROR and s.error == "ValueError: boom" and s.needs_restart
    s.scene_changed(blocked=False, restarted=False)  # a change does not hide the error
    assert s.phase is Phase.ERROR and s.error
    s.restart(blocked=True)  # Reset while the goal is blocked: waits for the goal to be freed
    assert s.phase is Phase.PAUSED and s.self_paused and s.error == ""
    s.fail("again")
    s.restart(blocked=False)
    assert s.playing and s.error == ""


def test_an_error_while_finished_or_paused_does_not_start_the_robot_on_reset():
    """CI finding: a push failing after the goal (a scene load racing the loop) made Reset play."""
    for phase in (Phase.FINISHED, Phase.PAUSED):
        s = PlayState(phase)
        s.fail("RuntimeError: removed handle")
        assert s.phase is Phase.ERROR and s.error
        s.restart(blocked=False)
        assert s.phase is Phase.PAUSED and not s.playing and s.error == ""


def test_step_on_a_finished_run_rewinds_without_playing():
    s = PlayState(Phase.FINISHED)
    s.rewound()
    assert s.phase is Phase.PAUSED and not s.playing


def test_loading_a_scene_keeps_a_user_pause_and_drops_a_self_pause():
    s = PlayState(Phase.PAUSED, self_paused=True)
    s.loaded(blocked=False)
    assert s.phase is Phase.PAUSED and not s.self_paused
    s = PlayState(Phase.PLAYING)
    s.loaded(blocked=True)  # playing into a blocked scene: resumes once the goal is freed
    assert s.phase is Phase.PAUSED and s.self_paused
    s = PlayState(Phase.ERROR, True, "boom")
    s.loaded(blocked=False)
    assert s.phase is Phase.PAUSED and s.error == ""


def test_clock_turns_wall_time_times_scale_into_whole_steps():
    c = RealTimeClock(max_catch_up_s=0.1)
    dt = 0.01
    n = c.owed(0.035, dt, 2.0)  # 0.07 sim s owed
    assert n == 7
    c.stepped(n, n, dt, 2.0, step_wall_s=0.001)
    assert c.owed(0.0, dt, 2.0) == 0
    assert c.owed(0.004, dt, 2.0) == 0  # 0.008 s: not yet a whole step
    assert c.owed(0.001, dt, 2.0) == 1  # the remainder carries over


def test_clock_catches_up_at_most_one_window_and_measures_its_rate():
    c = RealTimeClock(max_catch_up_s=0.1, window_s=1.0)
    dt = 0.001
    assert c.owed(5.0, dt, 1.0) == 100  # a 5 s stall is caught up by 0.1 s only
    c.stepped(100, 50, dt, 1.0, step_wall_s=0.001)  # only 50 ran (the run ended, say)
    c.ticked(1.0, 1.0)
    assert c.speed_ratio == pytest.approx(0.05)
    c.owed(0.1, dt, 1.0)
    c.stepped(100, 100, dt, 1.0, step_wall_s=0.2)  # stepping is slower than real time: no backlog
    assert c.owed(0.0, dt, 1.0) == 0
    c.idle()
    assert c.speed_ratio == 1.0 and c.owed(0.0, dt, 1.0) == 0


@pytest.mark.parametrize("dt, scale", [(0.0, 1.0), (-0.01, 1.0), (0.01, 0.0), (0.01, -2.0), (0.01, float("nan"))])
def test_clock_rejects_non_positive_dt_and_time_scale(dt, scale):
    with pytest.raises(ValueError):
        RealTimeClock().owed(0.01, dt, scale)

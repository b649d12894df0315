"""The Learn & replay panel on a real session: learning through the GUI handles, the Timeline,
overlay, staleness, save / load and the way back to the live sandbox."""

from __future__ import annotations

import dataclasses
import shutil
import time

import numpy as np
import pytest

from ispace_viz.app.replay.data import RUNS, changed_parts, pose_at, scene_fingerprint
from ispace_viz.core.run.sim import Trajectory
from ispace_viz.learn.pipeline import LearnConfig
from ispace_viz.learn.storage import save_result
from ispace_viz.scene import scene_to_toml
from tests.app.conftest import make_app
from tests.conftest import ROOT

#: A small learning run (3 teacher starts) keeps the module under ~10 s on 2 cores.
STARTS = 3


def _click(button) -> None:
    button.value = True  # runs the on_click callbacks (event.client is None)


@pytest.fixture(scope="module")
def sandbox():
    app = make_app()  # build_app attaches the panel: app.replay
    ctrl = app.replay
    assert ctrl.learn.folder is not None and ctrl in [getattr(f, "__self__", None) for f in app.live.scene_listeners]
    # At 0.1x real time the live run (goal at 15.7 s of sim time) cannot finish while the module
    # learns, even on a loaded machine: the back-to-live test needs a run that is still going.
    app.live.time_scale = 0.1
    app.start()
    app.live.resume()
    yield app, ctrl
    ctrl.stop()
    app.stop()
    app.server.stop()


@pytest.fixture(scope="module")
def learned(sandbox):
    app, ctrl = sandbox
    ctrl.learn.sliders["starts"].value = STARTS
    t_live = app.live.state.sim.t
    _click(ctrl.learn.learn_button)
    assert ctrl.learn.job.running and not ctrl.learn.cancel_button.disabled and ctrl.learn.progress.visible
    assert ctrl.learn.job.wait(timeout=120)
    assert ctrl.learn.job.last_error is None, ctrl.learn.job.last_error
    return app, ctrl, t_live


def test_learning_through_the_gui_gives_three_robots_in_three_rooms(learned):
    app, ctrl, t_live = learned
    assert ctrl.showing and ctrl.runs is not None and ctrl.result.config.starts == STARTS
    assert "Learned in" in ctrl.learn.status.content and not ctrl.learn.progress.visible
    assert ctrl.learn.learn_button.disabled is False and ctrl.learn.cancel_button.disabled is True
    # the live loop kept running while the worker learned, and is paused for the replay
    assert app.live.state.sim.t > t_live and not app.live.playing
    W = ctrl.runs.scene.room[0]
    xs = [ctrl.view.world_pose(k)[0] for k, _ in RUNS]
    rooms = [int(np.floor(x / (W + ctrl.view.room_gap(ctrl.runs.scene)))) for x in xs]
    assert rooms == [0, 1, 2]
    for key, _ in RUNS:  # the runs are the learner's, from the scene's start
        traj = getattr(ctrl.result, key)
        assert ctrl.runs.run(key) is traj and (traj.x[0], traj.y[0]) == ctrl.runs.scene.robot.start
    md = ctrl.metrics_md.content
    mean_pbg = ctrl.result.metrics["pbg"]["mean_deviation"]
    assert f"{mean_pbg:.3g}" in md and "held-out" in md and "nan" not in md.lower()


def test_the_plot_is_each_models_distance_to_the_teacher(learned):
    _, ctrl, _ = learned
    t, d_pbg, d_vfb = ctrl.plot.data
    assert np.isclose(t[-1], ctrl.runs.duration_s) and np.all(np.isfinite(d_pbg)) and np.all(np.isfinite(d_vfb))
    # the curve samples the same distance the learner's max_deviation reports
    for key, d in (("pbg", d_pbg), ("vfb", d_vfb)):
        assert d.max() <= ctrl.result.metrics[key]["max_deviation"] + 0.05


def test_timeline_puts_each_robot_at_its_recorded_pose(learned):
    _, ctrl, _ = learned
    teacher = ctrl.runs.teacher
    for k in (0, len(teacher) // 3, len(teacher) - 1):
        t = float(teacher.t[k])
        ctrl.timeline.value = t
        assert ctrl.view.poses["teacher"] == (teacher.x[k], teacher.y[k], teacher.phi[k])
        for key, _ in RUNS:
            x, y, phi = (float(a[0]) for a in pose_at(ctrl.runs.run(key), t))
            assert np.allclose(ctrl.view.robots[key].position[:2], (x, y), atol=1e-9)
    ctrl.timeline.value = ctrl.runs.duration_s
    for key, _ in RUNS:  # beyond its end each run holds its last pose
        traj = ctrl.runs.run(key)
        assert ctrl.view.poses[key] == (traj.x[-1], traj.y[-1], traj.phi[-1])
    assert "t = " in ctrl.readout.content
    # the status lines give each model's distance at its current row: the learner's mean of them
    for key in ("pbg", "vfb"):
        assert np.isclose(ctrl.runs.row_deviation[key].mean(), ctrl.result.metrics[key]["mean_deviation"])
    assert f"{ctrl.runs.row_deviation['vfb'][-1]:.3f} m from the teacher's path" in ctrl.readout.content


def test_play_advances_the_timeline_and_pause_stops_it(learned):
    _, ctrl, _ = learned
    ctrl.timeline.value = 0.0
    ctrl.speed.value = 4.0
    _click(ctrl.play_button)
    before = dict(ctrl.view.poses)
    deadline = time.time() + 10
    while ctrl.timeline.value < 0.5 and time.time() < deadline:
        time.sleep(0.02)
    _click(ctrl.pause_button)
    t_paused = ctrl.timeline.value
    assert t_paused >= 0.5 and ctrl.view.poses["teacher"] != before["teacher"]
    time.sleep(0.15)
    assert ctrl.timeline.value == t_paused and not ctrl.playing


def test_overlay_checkbox_shows_three_paths_in_one_room(learned):
    _, ctrl, _ = learned
    ctrl.overlay.value = True
    try:
        assert len({tuple(ctrl.view.frames[k].position) for k, _ in RUNS}) == 1
        assert len({tuple(np.asarray(ctrl.view.paths[k].colors).reshape(-1, 3)[0]) for k, _ in RUNS}) == 3
        n = {k: len(ctrl.runs.run(k)) - 1 for k, _ in RUNS}
        assert all(len(ctrl.view.paths[k].points) == n[k] for k, _ in RUNS)
    finally:
        ctrl.overlay.value = False
    assert len({tuple(ctrl.view.frames[k].position) for k, _ in RUNS}) == 3


def test_moving_a_zone_marks_the_replay_stale_and_moving_it_back_clears_it(learned):
    app, ctrl, _ = learned
    original = app.live.scene
    z = original.obstacles[0]
    moved = dataclasses.replace(z, center=(z.center[0], z.center[1] + 0.3))
    assert app.live.update_scene(lambda s: dataclasses.replace(s, obstacles=(moved, *s.obstacles[1:])))
    assert ctrl.stale and ctrl.stale_parts == ["zones"]
    assert ctrl.stale_md.visible and "zones" in ctrl.stale_md.content and ctrl.relearn_button.visible
    assert ctrl.view.stale_label.visible and "STALE" in ctrl.view.stale_label.text
    # the live scene's zones are drawn into every room: the moved zone's outline is among them
    assert set(ctrl.view.live_outlines) == {k for k, _ in RUNS}
    pts = ctrl.view.live_outlines["pbg"].points[:, 0, :2]
    ring = moved.outline(72)
    assert np.min(np.hypot(*(pts[:, None, :] - ring[None]).transpose(2, 0, 1)), axis=0).max() < 1e-5
    assert app.live.update_scene(lambda s: dataclasses.replace(s, obstacles=original.obstacles))
    assert not ctrl.stale and not ctrl.stale_md.visible and not ctrl.view.stale_label.visible
    assert ctrl.view.live_outlines == {}


def _same_run(a: Trajectory, b: Trajectory) -> bool:
    return a.end_reason == b.end_reason and all(np.array_equal(getattr(a, k), getattr(b, k)) for k in Trajectory.ARRAYS)


def test_save_then_load_round_trips_identical_arrays(learned, tmp_path):
    _, ctrl, _ = learned
    before = ctrl.result
    ctrl.path_text.value = str(tmp_path / "replay")
    _click(ctrl.save_button)
    assert "Saved" in ctrl.io_md.content
    _click(ctrl.load_button)
    assert "Loaded" in ctrl.io_md.content and ctrl.result is not before
    for key, _ in RUNS:
        assert _same_run(getattr(before, key), getattr(ctrl.result, key))
    assert changed_parts(scene_fingerprint(ctrl.result.scene), scene_fingerprint(before.scene)) == []
    assert ctrl.result.metrics == before.metrics and not ctrl.stale


def test_a_corrupt_or_mismatched_folder_gives_a_message_and_keeps_the_state(learned, tmp_path):
    _, ctrl, _ = learned
    good = tmp_path / "good"
    assert ctrl.save(str(good))
    current, runs, t = ctrl.result, ctrl.runs, ctrl.timeline.value
    bad = tmp_path / "corrupt"
    shutil.copytree(good, bad)
    (bad / "pbg.npz").write_bytes((good / "pbg.npz").read_bytes()[:100])
    ctrl.path_text.value = str(bad)
    _click(ctrl.load_button)
    msg = ctrl.io_md.content
    assert "Could not load" in msg and "pbg.npz" in msg
    assert ctrl.result is current and ctrl.runs is runs and ctrl.timeline.value == t
    # a run recorded from another start does not belong to this scene's replay
    other = tmp_path / "mismatched"
    shutil.copytree(good, other)
    moved = Trajectory.load(str(good / "vfb.npz"))
    moved.x = moved.x + 0.5
    moved.save(str(other / "vfb.npz"))
    assert not ctrl.load(str(other))
    assert "vfb.npz" in ctrl.io_md.content and ctrl.result is current
    assert not ctrl.load(str(tmp_path / "missing"))
    assert "not a folder" in ctrl.io_md.content and ctrl.result is current


def test_back_to_live_is_one_click_and_keeps_the_live_scene(learned):
    app, ctrl, _ = learned
    live_before = scene_fingerprint(app.live.scene)
    if not ctrl.showing:
        _click(ctrl.show_button)
    t_paused, finished = app.live.state.sim.t, app.live.state.sim.done  # (a finished live run would start over on resume)
    assert t_paused > 0 and not app.live.view.root.visible
    _click(ctrl.back_button)
    assert app.live.view.root.visible
    assert not ctrl.showing and ctrl.show_button.visible and not ctrl.view.visible
    assert not ctrl.timeline.visible and not ctrl.play_button.visible  # no controls for a hidden replay
    assert app.live.playing  # it was playing before the replay opened
    assert scene_fingerprint(app.live.scene) == live_before
    t0 = app.live.state.sim.t
    deadline = time.time() + 5
    while app.live.state.sim.t == t0 and time.time() < deadline:
        time.sleep(0.02)
    assert app.live.state.sim.t > t0
    assert finished or t0 >= t_paused  # the live run continued where it was, not from the start
    _click(ctrl.show_button)
    assert ctrl.showing and ctrl.view.visible and not app.live.playing and ctrl.timeline.visible


def test_cancel_stops_a_learn_and_changes_nothing(learned):
    _, ctrl, _ = learned
    current = ctrl.result
    ctrl.learn.sliders["starts"].value = 24
    try:
        _click(ctrl.learn.learn_button)
        _click(ctrl.learn.cancel_button)
        assert ctrl.learn.job.wait(timeout=60)
    finally:
        ctrl.learn.sliders["starts"].value = STARTS
    assert "cancelled" in ctrl.learn.status.content and ctrl.result is current


def test_another_scene_ends_the_replay_show_and_flags_the_replay(learned, tmp_path):
    """Loading another scene shows it (the replay of the old one leaves the room, kept and flagged
    as recorded elsewhere, without the new scene's zones drawn into its rooms); loading the replay
    folder shows it again."""
    app, ctrl, _ = learned
    d = tmp_path / "fig8"
    assert ctrl.save(str(d))
    if not ctrl.showing:
        _click(ctrl.show_button)
    original = app.live.loaded
    try:
        assert app.live.load_path(ROOT / "scenes" / "corridor.toml")
        assert ctrl.stale and {"room", "zones", "goal"} <= set(ctrl.stale_parts)
        assert app.live.view.root.visible and not ctrl.showing and ctrl.show_button.visible
        assert "another scene" in ctrl.stale_md.content and "corridor" in ctrl.stale_md.content
        assert not ctrl.view.live_outlines  # corridor's zones are not drawn into the old rooms
        assert ctrl.load(str(d))
        assert ctrl.showing and not app.live.view.root.visible
        assert ctrl.stale and "different scene" in ctrl.io_md.content
        assert ctrl.runs.scene.name == "two_ellipses_passage"  # the rooms show the replay's own scene
    finally:
        app.live.load(original)
    assert not ctrl.stale


def test_an_invalid_setting_is_shown_and_nothing_starts(learned):
    _, ctrl, _ = learned
    current = ctrl.result
    ctrl.learn.ridge.value = 0.0
    try:
        _click(ctrl.learn.learn_button)
        assert not ctrl.learn.job.running and "ridge" in ctrl.learn.status.content and ctrl.result is current
    finally:
        ctrl.learn.ridge.value = 1e-3


def test_a_scene_file_with_a_learn_table_sets_the_panel(learned, tmp_path):
    app, ctrl, _ = learned
    original = app.live.loaded
    f = tmp_path / "with_learn.toml"
    f.write_text(scene_to_toml(app.live.scene) + '\n[learn]\nteacher = "far"\nstarts = 5\nZ = 12\nnoise = 0.02\n',
                 encoding="utf-8")
    try:
        assert app.live.load_path(f)
        cfg = ctrl.learn.config()
        assert (cfg.teacher, cfg.starts, cfg.Z, cfg.noise) == ("far", 5, 12, 0.02)
        assert cfg.J == LearnConfig().J  # keys the table does not set keep the learner's defaults
    finally:
        app.live.load(original)
        ctrl.learn.show_config(LearnConfig(starts=STARTS))
    assert ctrl.learn.config() == LearnConfig(starts=STARTS)


@pytest.mark.slow
def test_relearn_after_a_zone_moved_learns_the_live_scene(learned):
    # Last in the module: it leaves a replay of the moved scene.
    app, ctrl, _ = learned
    z = app.live.scene.obstacles[1]
    moved = dataclasses.replace(z, center=(z.center[0] + 0.4, z.center[1]))
    assert app.live.update_scene(lambda s: dataclasses.replace(s, obstacles=(s.obstacles[0], moved)))
    assert ctrl.stale and ctrl.relearn_button.visible
    _click(ctrl.relearn_button)
    assert ctrl.learn.job.wait(timeout=120) and ctrl.learn.job.last_error is None
    assert not ctrl.stale and not ctrl.relearn_button.visible and ctrl.showing
    assert ctrl.runs.scene.obstacles[1].center == moved.center


def test_a_fresh_sandbox_can_load_a_replay_before_learning(tmp_path):
    from tests.app.replay_fixtures import learned as learned_result

    d = tmp_path / "saved"
    save_result(learned_result(), d)
    app = make_app()
    try:
        ctrl = app.replay
        assert not ctrl.folder.visible and ctrl.result is None
        ctrl.path_text.value = str(d)
        _click(ctrl.load_button)
        assert "Loaded" in ctrl.io_md.content and ctrl.folder.visible and ctrl.showing and not ctrl.stale
        assert ctrl.runs.teacher.t[-1] == learned_result().teacher.t[-1]
    finally:
        app.replay.stop()
        app.stop()
        app.server.stop()

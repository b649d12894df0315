"""The encounter replay on a real sandbox (real viser server): "Replay encounter" through its GUI
handle, three lanes (none / default / habit) with their walkers on one Timeline, save / load."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ispace_viz.app.replay.data import pose_at
from ispace_viz.app.replay.encounter_data import EncounterRuns, interpolate_rows, zones_of
from ispace_viz.app.replay.encounter_panel import BUTTON_LABEL, NO_WALKERS
from ispace_viz.app.replay.view import COLORS, INSIDE_ZONE
from ispace_viz.core.world import SpaceConfig
from ispace_viz.learn.encounter_replay import EncounterReplay
from ispace_viz.learn.encounter_storage import save_encounter
from ispace_viz.learn.pipeline import LearnConfig, learn_scene
from ispace_viz.learn.storage import save_result
from ispace_viz.scene import load_scene
from tests.app.conftest import make_app
from tests.conftest import scene_path

#: The slow tier (tests/conftest.py): one encounter recorded through the sandbox GUI (~10 s) shared by its tests.
pytestmark = pytest.mark.slow

LANES = ["none", "default", "habit"]


def _click(button) -> None:
    button.value = True  # runs the on_click callbacks (event.client is None)


@pytest.fixture(scope="module")
def sandbox():
    app = make_app("fig4_two_walkers")
    app.live.time_scale = 0.1  # the live run must still be going after the recording
    app.start()
    app.live.resume()
    yield app, app.replay
    app.replay.stop()
    app.stop()
    app.server.stop()


@pytest.fixture(scope="module")
def recorded(sandbox):
    app, ctrl = sandbox
    panel = ctrl.encounter
    assert panel.button.label == BUTTON_LABEL and not panel.button.disabled
    t_live = app.live.state.sim.t
    _click(panel.button)
    assert panel.job.running and not panel.cancel_button.disabled and panel.progress.visible
    assert panel.job.wait(timeout=180)
    assert panel.job.last_error is None, panel.job.last_error
    return app, ctrl, t_live, ctrl.result


def test_the_button_records_three_lanes_in_the_background(recorded):
    app, ctrl, t_live, _ = recorded
    assert isinstance(ctrl.result, EncounterReplay) and isinstance(ctrl.runs, EncounterRuns)
    assert [k for k, _ in ctrl.runs.lanes] == LANES and ctrl.showing
    assert app.live.state.sim.t > t_live and not app.live.playing  # the live loop ran meanwhile; paused for the replay
    assert "Encounter recorded in" in ctrl.encounter.status.content and not ctrl.encounter.button.disabled
    # three rooms side by side, each with its robot and its own walkers
    offsets = [float(ctrl.view.frames[k].position[0]) for k in LANES]
    assert offsets[0] == 0.0 and offsets[1] > ctrl.runs.scene.room[0] and offsets[2] > offsets[1]
    assert list(ctrl.view.walkers) == LANES and all(len(ctrl.view.walkers[k]) == 1 for k in LANES)
    assert all(ctrl.view.walkers[k].root.startswith(f"/replay/room{i}/") for i, k in enumerate(LANES))
    # the lanes are the scene's own encounter (the live scene as clicked): not stale
    assert not ctrl.stale and ctrl.runs.scene.walkers == app.live.scene.walkers


def test_per_lane_summary_is_visible(recorded):
    _, ctrl, _, _ = recorded
    md = ctrl.metrics_md.content
    for label in ("Collision", "Min body distance (m)", "Time to goal (s)"):
        assert label in md
    for k in LANES:
        s = ctrl.result.lanes[k].summary
        assert f"{s['min_distance']:.2f}" in md and f"{s['time_to_goal']:.1f}" in md
    assert "space's guess: keep-left" in md and "nan" not in md.lower()
    assert ctrl.plot.title.startswith("Body distance") and len(ctrl.plot.series) == len(ctrl.plot.data) == 4
    assert ctrl.legend.content.count("**") == 6 and "learned habit" in ctrl.legend.content


@pytest.mark.parametrize("t", [0.0, 6.0, 9.37, 1e6])
def test_the_timeline_puts_every_lanes_walkers_at_their_recorded_position(recorded, t):
    _, ctrl, _, _ = recorded
    ctrl.set_time(t)
    t = min(t, ctrl.runs.duration_s)
    for key in LANES:
        lane = ctrl.result.lanes[key]
        want = interpolate_rows(lane.t, lane.pos, t)[0]
        node = ctrl.view.walkers[key]._nodes[0]
        assert np.allclose(node.frame.position[:2], want, atol=1e-6) and node.frame.visible
        x, y, _ = (float(v[0]) for v in pose_at(lane.trajectory, t))
        assert np.allclose(ctrl.view.poses[key][:2], (x, y))
        # the robot's field zone: none draws only the walker's own ellipse; the others the path zone
        assert node.predicted.visible == (key != "none")
        if t == 0.0:
            assert np.array_equal(node.frame.position[:2], lane.pos[0, 0])
    k = 300  # a recorded row: exactly its position and its field zone
    ctrl.set_time(float(ctrl.result.lanes["habit"].t[k]))
    for key in LANES:
        lane = ctrl.result.lanes[key]
        node = ctrl.view.walkers[key]._nodes[0]
        assert np.allclose(node.frame.position[:2], lane.pos[k, 0], atol=1e-6)
        if key != "none":
            assert node.shown_zone == zones_of(lane.zone[k])[0]
    assert "nearest walker" in ctrl.readout.content
    # the habit lane's walker says what the space guessed (the guess its prediction used)
    assert ctrl.view.walkers["habit"]._nodes[0].label.text.endswith("(space's guess: keep-left)")
    assert ctrl.view.walkers["none"]._nodes[0].label.text == "walker 0 · keep-left"


def test_the_walkers_differ_between_lanes(recorded):
    """The walker reacts to the robot, and the robots differ: so do the walkers' paths."""
    _, ctrl, _, _ = recorded
    ctrl.set_time(10.0)
    ys = [ctrl.view.walkers[k]._nodes[0].frame.position[1] for k in LANES]
    assert max(ys) - min(ys) > 0.1


def test_save_and_load_through_the_gui(recorded, tmp_path):
    _, ctrl, _, _ = recorded
    before = ctrl.result
    ctrl.path_text.value = str(tmp_path / "saved")
    _click(ctrl.save_button)
    assert "Saved to" in ctrl.io_md.content
    _click(ctrl.load_button)
    assert "Loaded" in ctrl.io_md.content and ctrl.result is not before
    for k in LANES:
        assert np.array_equal(ctrl.result.lanes[k].pos, before.lanes[k].pos)
        assert np.array_equal(ctrl.result.lanes[k].trajectory.x, before.lanes[k].trajectory.x)
    assert list(ctrl.view.walkers) == LANES
    # a damaged walker file: one line, the current replay stays
    bad = tmp_path / "bad"
    save_encounter(before, bad)
    (bad / "walkers.npz").write_bytes(b"garbage")
    current = ctrl.result
    ctrl.path_text.value = str(bad)
    _click(ctrl.load_button)
    assert f"{bad}/walkers.npz: corrupt" in ctrl.io_md.content and "\n" not in ctrl.io_md.content
    assert ctrl.result is current and list(ctrl.view.walkers) == LANES


def test_a_learn_folder_after_an_encounter_is_the_old_three_rooms(recorded, tmp_path):
    app, ctrl, _, _ = recorded
    res = learn_scene(load_scene(scene_path("two_ellipses_passage")).scene, LearnConfig(starts=2))
    save_result(res, tmp_path / "learn")
    assert ctrl.load(str(tmp_path / "learn"))
    assert [k for k, _ in ctrl.runs.lanes] == ["teacher", "pbg", "vfb"] and ctrl.view.walkers == {}
    assert ctrl.plot.title.startswith("Distance to the teacher") and len(ctrl.plot.series) == 3
    assert ctrl.stale  # another scene than the live one


def test_stale_when_the_live_walkers_or_space_change(sandbox, tmp_path):
    app, ctrl = sandbox
    panel = ctrl.encounter
    # record the live scene directly (the worker's function), install it: not stale
    from ispace_viz.learn.encounter_replay import record_encounter

    ctrl.install(record_encounter(app.live.scene, modes=("none", "default")), "test")
    assert [k for k, _ in ctrl.runs.lanes] == ["none", "default"] and not ctrl.stale
    app.live.update_scene(lambda s: dataclasses.replace(s, space=SpaceConfig("none", s.space.horizon)))
    assert ctrl.stale and "space" in ctrl.stale_parts and not ctrl.relearn_button.visible
    assert "Replay encounter again" in ctrl.stale_md.content
    app.live.update_scene(lambda s: dataclasses.replace(s, space=SpaceConfig("habit", s.space.horizon)))
    assert not ctrl.stale
    # a scene without walkers: the button is disabled and says why
    app.live.load_path(scene_path("corridor"))
    assert panel.button.disabled and panel.status.content == NO_WALKERS and not panel.start()


def test_a_collision_turns_the_robot_red(recorded):
    """The body is drawn red at the rows where it overlaps a walker. (No fig4 lane collides; the
    walker is put onto the robot for rows 100–120 of a recorded lane.)"""
    _, ctrl, _, rep = recorded
    lane = rep.lanes["none"]
    pos, gap = lane.pos.copy(), lane.gap.copy()
    rows = np.arange(100, 121)
    pos[rows, 0] = np.stack([lane.trajectory.x[rows], lane.trajectory.y[rows]], -1) + [0.3, 0.0]
    gap[rows, 0] = 0.3 - 0.25 - 0.3
    hit = dataclasses.replace(lane, pos=pos, gap=gap)
    ctrl.install(EncounterReplay(rep.scene, {"none": hit}, rep.info), "test")
    ctrl.set_time(float(lane.t[110]))
    assert tuple(ctrl.view.bodies["none"].color) == INSIDE_ZONE and "bodies overlap" in ctrl.readout.content
    ctrl.set_time(float(lane.t[130]))
    assert tuple(ctrl.view.bodies["none"].color) == COLORS["none"]

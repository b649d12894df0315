"""learn_scene end to end on paper_fig9: the paper's Fig 9 claim, the contract, save/load, cancel."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest

from ispace_viz.core.run.engine import Cancelled, run_episodes
from ispace_viz.core.run.sim import Trajectory, run
from ispace_viz.jsonout import dumps
from ispace_viz.learn.pipeline import (
    LearnConfig,
    ReplayLoadError,
    config_from_scene,
    learn_scene,
)
from ispace_viz.learn.replay import replay
from ispace_viz.learn.rollout import sliding_controller
from ispace_viz.learn.storage import load_result, save_result
from ispace_viz.learn.tracing import trace
from ispace_viz.scene import SceneError, load_scene
from tests.conftest import scene_path
from tests.learn.conftest import PROGRESS

MODEL_KEYS = ("train_angle_error_deg", "test_angle_error_deg", "mean_deviation", "max_deviation", "reached_goal",
              "entered_zone", "min_clearance", "heading_tv", "fit_seconds")


def test_fig9_vfb_reproduces_the_teacher_better_than_pbg(fig9):
    """Paper Fig 9: VFB's held-out angle error and replay deviation are lower than PBG's."""
    m = fig9.metrics
    assert m["teacher"]["reached_goal"] and not m["teacher"]["entered_zone"]
    assert m["teacher"]["runs_reached_goal"] == fig9.config.starts
    assert m["vfb"]["test_angle_error_deg"] < m["pbg"]["test_angle_error_deg"]
    assert m["vfb"]["train_angle_error_deg"] < m["pbg"]["train_angle_error_deg"]
    assert m["vfb"]["mean_deviation"] < m["pbg"]["mean_deviation"]
    assert m["vfb"]["reached_goal"]
    # Closed loop from the held-out starts too.
    assert m["vfb"]["heldout_mean_deviation"] < m["pbg"]["heldout_mean_deviation"]
    assert m["vfb"]["heldout_reached_goal"] == m["vfb"]["heldout_starts"] == len(fig9.test_runs)


def test_result_contract(fig9):
    m = fig9.metrics
    assert {"scene", "teacher", "pbg", "vfb"} <= set(m)
    for k in ("pbg", "vfb"):
        assert all(key in m[k] for key in MODEL_KEYS)
        assert m[k]["safety_layer"] is False
    json.loads(dumps(m))  # strict JSON
    r = fig9.scene.robot
    for tr in (fig9.teacher, fig9.pbg, fig9.vfb):
        assert isinstance(tr, Trajectory)
        assert (tr.x[0], tr.y[0], tr.phi[0]) == (r.start[0], r.start[1], r.heading)
        assert all(np.all(np.isfinite(v)) for v in tr.as_dict().values())
    assert set(fig9.timings) >= {"teacher_s", "trace_s", "fit_s", "replay_pbg_s", "replay_vfb_s"}
    assert 0 in fig9.train_runs and len(fig9.test_runs) >= 1
    assert not set(fig9.train_runs) & set(fig9.test_runs)


@pytest.mark.slow
def test_sliding_teacher_is_the_core_controller():
    """The batched teacher rollout reproduces ispace_viz.core.run.sim.run step for step."""
    scene = load_scene(scene_path("paper_fig9")).scene
    r = scene.robot
    ours = run_episodes(scene, sliding_controller(scene), np.array([[r.start[0], r.start[1], r.heading]] * 2))[0]
    core = run(scene)
    assert ours.end_reason == core.end_reason == "goal" and len(ours) == len(core)
    for k in Trajectory.ARRAYS:
        assert np.allclose(getattr(ours, k), getattr(core, k), atol=1e-8), k


def test_save_load_round_trip_and_replay_reproduces(fig9, tmp_path):
    save_result(fig9, tmp_path / "run")
    back = load_result(tmp_path / "run")
    assert back.metrics == json.loads(dumps(fig9.metrics))
    assert back.config == fig9.config and back.scene.name == fig9.scene.name
    for name in ("teacher", "pbg", "vfb"):
        a, b = getattr(fig9, name), getattr(back, name)
        assert b.end_reason == a.end_reason
        assert all(np.array_equal(getattr(a, k), getattr(b, k)) for k in Trajectory.ARRAYS)
    assert np.array_equal(back.vfb_model.params, fig9.vfb_model.params)
    # The loaded model and scene replay to the saved record.
    again = replay(back.vfb_model, back.scene)[0]
    assert len(again) == len(back.vfb) and np.allclose(again.x, back.vfb.x, atol=1e-9)


def _saved(fig9, tmp_path):
    d = tmp_path / "run"
    save_result(fig9, d)
    return d


@pytest.mark.parametrize("damage, file", [
    (lambda d: (d / "vfb.npz").unlink(), "vfb.npz"),
    (lambda d: (d / "models.npz").write_bytes(b"not a zip"), "models.npz"),
    (lambda d: (d / "summary.json").write_text("{"), "summary.json"),
    (lambda d: (d / "scene.toml").write_text("room = 3"), "scene.toml"),
])
def test_load_errors_name_folder_and_file(fig9, tmp_path, damage, file):
    d = _saved(fig9, tmp_path)
    damage(d)
    with pytest.raises(ReplayLoadError) as e:
        load_result(d)
    msg = str(e.value)
    assert msg.startswith(f"{d}/{file}: ") and "\n" not in msg


def test_load_detects_inconsistent_files(fig9, tmp_path):
    d = _saved(fig9, tmp_path)
    s = json.loads((d / "summary.json").read_text())
    s["config"]["Z"] = 12
    (d / "summary.json").write_text(json.dumps(s))
    with pytest.raises(ReplayLoadError, match="models.npz: .*do not match"):
        load_result(d)
    d2 = tmp_path / "other"
    save_result(fig9, d2)
    z = dict(np.load(d2 / "teacher.npz"))
    z["x"] = z["x"] + 1.0
    np.savez(d2 / "teacher.npz", **z)
    with pytest.raises(ReplayLoadError, match="teacher.npz: starts at"):
        load_result(d2)
    with pytest.raises(ReplayLoadError, match="not a folder"):
        load_result(tmp_path / "missing")


@pytest.mark.slow
def test_cancel_and_progress(fig9):
    scene = load_scene(scene_path("paper_fig9")).scene
    ev = threading.Event()
    ev.set()
    with pytest.raises(Cancelled):
        learn_scene(scene, LearnConfig(starts=2), cancel=ev)
    # Cancel from another thread while the teacher runs: the run stops early.
    ev = threading.Event()
    seen: list[float] = []

    def progress(frac: float, msg: str) -> None:
        seen.append(frac)
        if frac > 0.1:
            ev.set()

    with pytest.raises(Cancelled):
        learn_scene(scene, LearnConfig(starts=2), progress=progress, cancel=ev)
    assert max(seen) < 0.45  # stopped inside the teacher phase
    fracs = [f for f, _ in PROGRESS[("paper_fig9", "sliding")]]  # the uncancelled fig9 run
    assert fracs[0] == 0.0 and fracs[-1] == 1.0 and len(fracs) > 10
    assert all(b >= a for a, b in zip(fracs, fracs[1:], strict=False))


def test_config_validation():
    with pytest.raises(ValueError, match="^Z: "):
        LearnConfig(Z=2).validate()
    with pytest.raises(ValueError, match="^teacher: "):
        LearnConfig(teacher="wander").validate()
    assert config_from_scene({"J": 6, "teacher": "far"}, "s.toml") == {"J": 6, "teacher": "far"}
    with pytest.raises(SceneError, match=r"^s\.toml: learn\.noise: "):
        config_from_scene({"noise": -1.0}, "s.toml")
    with pytest.raises(SceneError, match=r"^s\.toml: learn\.starts: "):
        config_from_scene({"starts": 2.5}, "s.toml")


@pytest.mark.slow
def test_learning_is_reproducible():
    """Same scene and config (noise included): identical samples, models and replays."""
    scene = load_scene(scene_path("symmetric_pair")).scene
    cfg = LearnConfig(starts=2, noise=0.01, seed=3)
    a, b = learn_scene(scene, cfg), learn_scene(scene, cfg)
    assert np.array_equal(a.samples.targets, b.samples.targets)
    assert np.array_equal(a.vfb_model.params, b.vfb_model.params)
    assert np.array_equal(a.vfb.x, b.vfb.x) and np.array_equal(a.pbg.y, b.pbg.y)
    other = trace(a.teacher_runs, scene, 16, 3.0, 2 * np.pi, 0.1, 0.01, seed=4)
    assert not np.array_equal(a.samples.targets, other.targets)  # the seed drives the noise

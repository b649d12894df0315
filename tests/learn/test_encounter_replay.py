"""The recorded encounter (none / default / habit) equals the headless runs, and its folder round-trips."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ispace_viz.app.replay.folders import load_replay
from ispace_viz.core.walkers import walker_zone
from ispace_viz.learn.encounter import EncounterConfig, make_trials
from ispace_viz.learn.encounter_replay import EncounterReplay, record_encounter
from ispace_viz.learn.encounter_storage import ENCOUNTER_FORMAT, load_encounter, save_encounter
from ispace_viz.learn.habits import observe, observe_walker
from ispace_viz.learn.space import WalkerController, run_with_walkers, run_worlds
from ispace_viz.learn.storage import ReplayLoadError
from ispace_viz.scene import load_scene
from tests.conftest import scene_path

#: The slow tier (tests/conftest.py): one recorded encounter (~20 s) shared by its tests.
pytestmark = pytest.mark.slow

MOTION = ("t", "x", "y", "phi", "theta", "v", "sigma", "beta", "phi_rho", "S", "lam")


@pytest.fixture(scope="module")
def scene():
    return load_scene(scene_path("fig4_two_walkers")).scene


@pytest.fixture(scope="module")
def recorded(scene):
    return record_encounter(scene)


def test_each_lane_is_the_headless_run_of_its_mode(scene, recorded):
    models = [o.model for o in observe(scene, seed=0)]
    assert list(recorded.lanes) == ["none", "default", "habit"]
    for mode, lane in recorded.lanes.items():
        ref = run_with_walkers(scene, mode, models=models if mode == "habit" else None)
        a, b = lane.trajectory.as_dict(), ref.trajectory.as_dict()
        for k in a:  # the same engine, the same controller: bit for bit
            assert np.array_equal(a[k], b[k]), (mode, k)
        assert lane.trajectory.end_reason == ref.trajectory.end_reason == "goal"
        n = len(ref.walkers["t"])  # the headless record stops one row before the final row
        assert np.array_equal(lane.pos[:n], ref.walkers["pos"]) and np.array_equal(lane.heading[:n],
                                                                                   ref.walkers["heading"])
        assert lane.summary["collision"] == ref.collision and lane.summary["min_distance"] == ref.min_distance
        assert lane.summary["time_to_goal"] == ref.time_to_goal


def test_walkers_are_recorded_at_every_row_from_their_starts(scene, recorded):
    starts = np.array([w.start for w in scene.walkers])
    for lane in recorded.lanes.values():
        T, W = len(lane.trajectory), len(scene.walkers)
        assert np.array_equal(lane.t, lane.trajectory.t)
        assert lane.pos.shape == (T, W, 2) and lane.heading.shape == (T, W) and lane.zone.shape == (T, W, 5)
        assert np.array_equal(lane.pos[0], starts)
        assert np.all(np.isfinite(lane.pos)) and np.all(np.isfinite(lane.zone))
        # walkers walk: at most speed × dt per row, and they cover most of their way meanwhile
        step = np.hypot(*np.diff(lane.pos, axis=0).transpose(2, 0, 1))
        speed = np.array([w.speed for w in scene.walkers])
        assert np.all(step <= speed * scene.sim.dt + 1e-9)
        assert np.hypot(*(lane.pos[-1] - starts).T).min() > 5.0
        # the gap is body to body: robot–walker centre distance minus both radii
        robot = np.stack([lane.trajectory.x, lane.trajectory.y], -1)
        radii = np.array([w.radius for w in scene.walkers]) + scene.robot.radius
        gap = np.hypot(*(lane.pos - robot[:, None, :]).transpose(2, 0, 1)) - radii
        assert np.allclose(lane.gap, gap, atol=1e-12)


def test_the_zone_is_the_walker_ellipse_or_its_predicted_path(scene, recorded):
    none, default = recorded.lanes["none"], recorded.lanes["default"]
    a, b = scene.walkers[0].axes
    for row in (0, 200, 400):
        z = walker_zone(tuple(none.pos[row, 0]), float(none.heading[row, 0]), scene.walkers[0].axes, 0.25)
        assert np.allclose(none.zone[row, 0], [*z.center, z.a, z.b, z.angle])
    # predicted over a 3 s horizon at ~0.6 m/s the path ellipse is far longer than the walker's own
    walking = default.t < 8.0
    assert np.all(default.zone[walking, 0, 2] > a + 0.5) and np.all(default.zone[walking, 0, 3] >= b - 1e-12)


def test_trial_k_is_the_encounters_trial_k(scene):
    cfg = EncounterConfig(trials=3, seed=2)
    rep = record_encounter(scene, trial=2, cfg=cfg, modes=("default", "habit"))
    trials = make_trials(scene, cfg)
    assert rep.scene.robot.start == tuple(trials.starts[2, :2]) and rep.scene.walkers == (trials.walkers[2],)
    assert rep.info["trial"] == 2 and rep.info["habits"] == ["keep-left"]
    obs = [observe_walker(scene, i, cfg.observe, cfg.seed, walker=w) for i, w in enumerate(trials.walkers)]
    assert rep.info["habit_guesses"] == [obs[2].guess]
    for mode in ("default", "habit"):  # the encounter's own episode: all trials, one world each
        ctrl = WalkerController(scene, mode, None, [o.model for o in obs] if mode == "habit" else None,
                                trials.walkers, trials.world, cfg.trials)
        ref = run_worlds(scene, ctrl, trials.starts, "trajectory")[2]
        lane = rep.lanes[mode]
        a, b = lane.trajectory.as_dict(), ref.trajectory.as_dict()
        # the motion is the same; (the record's clearance columns are the engine's bookkeeping of
        # static zones and differ between a one- and a K-robot episode of a walker scene)
        for k in MOTION:
            assert np.allclose(a[k], b[k], rtol=0, atol=1e-9), (mode, k)
        n = len(lane.t) - 1
        assert np.allclose(lane.pos[:n], ref.walkers["pos"][:n], rtol=0, atol=1e-9)
        assert lane.summary["collision"] == ref.collision
        assert lane.summary["min_distance"] == pytest.approx(ref.min_distance, abs=1e-9)
    with pytest.raises(ValueError, match="trial"):
        record_encounter(scene, trial=3, cfg=cfg)


def test_write_load_round_trip(recorded, tmp_path):
    d = tmp_path / "enc"
    save_encounter(recorded, d)
    back = load_replay(d)
    assert isinstance(back, EncounterReplay) and back.info == recorded.info
    assert dataclasses.replace(back.scene, source=recorded.scene.source) == recorded.scene
    assert list(back.lanes) == list(recorded.lanes)
    for mode, lane in recorded.lanes.items():
        got = back.lanes[mode]
        for k, v in lane.trajectory.as_dict().items():
            assert np.array_equal(got.trajectory.as_dict()[k], v), (mode, k)
        for name in ("t", "pos", "heading", "zone", "gap"):
            assert np.array_equal(getattr(got, name), getattr(lane, name)), (mode, name)
        assert got.summary == json.loads(json.dumps(lane.summary))
    assert json.loads((d / "summary.json").read_text())["format"] == ENCOUNTER_FORMAT


def _broken(recorded, tmp_path, name):
    d = tmp_path / name
    save_encounter(recorded, d)
    return d


def _snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


@pytest.mark.parametrize("damage, where, words", [
    (lambda d: (d / "walkers.npz").write_bytes(b"not a zip"), "walkers.npz", "corrupt"),
    (lambda d: (d / "walkers.npz").unlink(), "walkers.npz", "missing"),
    (lambda d: _rewrite(d, "habit_pos", lambda a: a[:-1]), "walkers.npz", "shape"),
    (lambda d: _rewrite(d, "default_zone", lambda a: np.where(a > 1, np.nan, a)), "walkers.npz", "not finite"),
    (lambda d: _rewrite(d, "none_pos", lambda a: a + 0.5), "walkers.npz", "walkers' starts"),
    (lambda d: _rewrite(d, "none_heading", None), "walkers.npz", "missing array 'none_heading'"),
    (lambda d: _summary(d, format=ENCOUNTER_FORMAT + 1), "summary.json", "newer"),
    (lambda d: _summary(d, modes=["none", "sometimes"]), "summary.json", "modes"),
    (lambda d: (d / "habit.npz").write_bytes(b"\0" * 10), "habit.npz", "corrupt"),
])
def test_a_damaged_folder_is_one_line_and_nothing_is_written(recorded, tmp_path, damage, where, words):
    d = _broken(recorded, tmp_path, "bad")
    damage(d)
    before = _snapshot(d)
    with pytest.raises(ReplayLoadError) as e:
        load_replay(d)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{d}/{where}: ") and words in msg, msg
    assert _snapshot(d) == before


def _rewrite(d, key, fn):
    with np.load(d / "walkers.npz") as z:
        arrays = {k: z[k] for k in z.files}
    if fn is None:
        del arrays[key]
    else:
        arrays[key] = fn(arrays[key])
    np.savez(d / "walkers.npz", **arrays)


def _summary(d, **changes):
    s = json.loads((d / "summary.json").read_text())
    s.update(changes)
    (d / "summary.json").write_text(json.dumps(s))


def test_an_old_learn_folder_still_loads(tmp_path):
    """A learner's folder (format 1, no "kind") loads through the same entry as before."""
    from ispace_viz.learn.pipeline import LearnConfig, learn_scene
    from ispace_viz.learn.storage import save_result

    res = learn_scene(load_scene(scene_path("two_ellipses_passage")).scene, LearnConfig(starts=2))
    d = tmp_path / "learn"
    save_result(res, d)
    summary = json.loads((d / "summary.json").read_text())
    assert summary["format"] == 1 and "kind" not in summary
    back = load_replay(d)
    assert not isinstance(back, EncounterReplay) and np.array_equal(back.teacher.x, res.teacher.x)
    with pytest.raises(ReplayLoadError, match="not a folder"):
        load_encounter(tmp_path / "nothing")

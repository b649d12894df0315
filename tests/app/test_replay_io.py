"""Replay folders: a learner result saved and loaded back, and the one-line errors of bad folders."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from ispace_viz.app.replay.data import RUNS
from ispace_viz.app.replay.folders import load_replay
from ispace_viz.core.run.sim import Trajectory
from ispace_viz.learn.storage import ReplayLoadError, save_result
from tests.app.replay_fixtures import learned


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay") / "fig8"
    save_result(learned(), d)
    return d


def test_save_then_load_gives_identical_arrays(saved):
    before, after = learned(), load_replay(f"  {saved}  ")
    for key, _ in RUNS:
        a, b = getattr(before, key), getattr(after, key)
        assert a.end_reason == b.end_reason
        for col in Trajectory.ARRAYS:
            assert np.array_equal(getattr(a, col), getattr(b, col)), (key, col)
    assert after.config == before.config and after.metrics == before.metrics


def _copy(saved, tmp_path, name):
    d = tmp_path / name
    shutil.copytree(saved, d)
    return d


def test_times_that_do_not_increase_are_refused(saved, tmp_path):
    d = _copy(saved, tmp_path, "shuffled")
    t = Trajectory.load(str(d / "teacher.npz"))
    t.t = t.t[::-1].copy()
    t.save(str(d / "teacher.npz"))
    with pytest.raises(ReplayLoadError, match="teacher.npz: times do not increase"):
        load_replay(d)


@pytest.mark.parametrize("damage", ["truncate", "delete"])
def test_a_damaged_run_file_is_named(saved, tmp_path, damage):
    d = _copy(saved, tmp_path, damage)
    f = d / "vfb.npz"
    if damage == "truncate":
        f.write_bytes(f.read_bytes()[:64])
    else:
        f.unlink()
    with pytest.raises(ReplayLoadError) as e:
        load_replay(d)
    msg = str(e.value)
    assert "vfb.npz" in msg and str(d) in msg and "\n" not in msg


def test_no_folder_and_an_empty_path(tmp_path):
    with pytest.raises(ReplayLoadError, match="not a folder"):
        load_replay(tmp_path / "nope")
    with pytest.raises(ReplayLoadError, match="no folder given"):
        load_replay("   ")


def test_a_folder_without_pbg_or_vfb_says_why(tmp_path):
    """A folder learned with --models pbg-shared,vfb loads as a LearnResult, but the replay view
    (Sliding mode / PBG / VFB) names what is missing instead of failing on it."""
    from ispace_viz.learn.pipeline import LearnConfig, learn_scene
    from ispace_viz.learn.storage import load_result, save_result
    from ispace_viz.scene import load_scene
    from tests.conftest import scene_path

    scene = load_scene(scene_path("symmetric_pair")).scene
    save_result(learn_scene(scene, LearnConfig(starts=1, models=("pbg-shared", "vfb"))), tmp_path / "shared")
    assert list(load_result(tmp_path / "shared").models) == ["pbg-shared", "vfb"]
    with pytest.raises(ReplayLoadError, match=r"pbg\.npz: missing \(the replay view shows PBG and VFB; .*pbg-shared, vfb"):
        load_replay(tmp_path / "shared")

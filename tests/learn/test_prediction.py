"""The walkers' predicted paths (learn/prediction.py): worlds stay apart, standing walkers stay."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.learn.prediction import predict_paths, traffic_rule_predictor
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.fixture(scope="module")
def corridor():
    return replace(load_scene(scene_path("fig4_two_walkers")).scene, walkers=())


def _crowd():
    """Three walkers in world 0 (they see each other), one alone in world 1; walker 2 stands."""
    pos = np.array([[6.0, 1.8], [7.0, 2.2], [3.0, 1.0], [5.0, 1.8]])
    goals = np.array([[1.0, 1.8], [1.5, 1.2], [3.0, 1.0], [11.0, 1.6]])
    return pos, goals, np.array([0.6, 0.8, 0.6, 0.7]), np.full(4, 0.25), np.array([0, 0, 0, 1]), \
        np.array([False, False, True, False])


def _predict(corridor, idx, others=None, horizon=3.0):
    pos, goals, speed, radius, world, arrived = (a[idx] for a in _crowd())
    op, ov, orad, ow = others or (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0, int))
    return predict_paths(traffic_rule_predictor(corridor), pos, goals, speed, radius, world, arrived, op, ov, orad, ow,
                         horizon, 0.5)


def test_each_world_is_predicted_as_if_alone(corridor):
    both = _predict(corridor, np.arange(4))
    assert np.array_equal(both[:3], _predict(corridor, np.arange(3)))
    assert np.array_equal(both[3:], _predict(corridor, np.array([3])))
    # a robot of world 0 is not seen by world 1's walker
    robot = (np.array([[4.0, 1.8]]), np.array([[0.5, 0.0]]), np.array([0.3]), np.array([0]))
    assert np.array_equal(_predict(corridor, np.arange(4), robot)[3], both[3])
    assert not np.array_equal(_predict(corridor, np.arange(4), robot)[0], both[0])  # world 0's walkers see it


def test_walkers_move_at_their_speed_and_standing_ones_stay(corridor):
    paths = _predict(corridor, np.arange(4))
    _, goals, speed, *_ = _crowd()
    steps = np.hypot(*np.diff(paths, axis=1).transpose(2, 0, 1))
    assert (steps <= speed[:, None] * 0.5 + 1e-12).all() and (steps[[0, 1, 3]].sum(1) > 0.5).all()
    assert (paths[2] == paths[2, 0]).all()  # arrived: where it stands, all the horizon
    long = _predict(corridor, np.arange(4), horizon=30.0)  # long enough for walkers to arrive
    there = np.hypot(*(long - goals[:, None]).transpose(2, 0, 1)) <= 0.2  # (W, T+1) within the goal tolerance
    assert there[[1, 3], -1].all()
    for w in np.flatnonzero(there.any(axis=1)):  # from its arrival on, a walker stands
        assert (long[w, there[w].argmax():] == long[w, there[w].argmax()]).all()

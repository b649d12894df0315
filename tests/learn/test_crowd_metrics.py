"""The crowd-navigation metrics on hand-made cases: a known overlap, a known 0.2 m pass."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.learn.crowd_metrics import (
    DISCOMFORT_M,
    aggregate,
    body_gaps_over_time,
    crowd_metrics,
    discomfort_share,
    path_length,
)


def test_body_gaps_are_centre_distance_minus_both_radii():
    robot = np.array([[0.0, 0.0], [1.0, 0.0]])
    walkers = np.array([[[1.0, 0.0], [0.0, 3.0]], [[1.4, 0.0], [1.0, 2.0]]])
    g = body_gaps_over_time(robot, 0.3, walkers, np.array([0.25, 0.5]))
    assert g == pytest.approx(np.array([[1 - 0.55, 3 - 0.8], [0.4 - 0.55, 2 - 0.8]]))


def test_a_known_overlap_is_a_collision_and_no_success():
    # a walker (r 0.25) walks along y = 0.5 past a robot (r 0.3) standing at the origin: the bodies
    # overlap while |x| < sqrt(0.55² − 0.5²) = 0.229 m
    x = np.linspace(-2, 2, 401)
    walkers = np.stack([x, np.full_like(x, 0.5)], -1)[:, None, :]
    g = body_gaps_over_time(np.zeros((401, 2)), 0.3, walkers, [0.25])
    m = crowd_metrics(g, reached_goal=True, left_room=False, end_time=4.0, length_m=0.0)
    assert m.collision and not m.success and m.time_to_goal is None
    assert m.min_walker_distance == pytest.approx(-0.05)
    overlap_rows = np.count_nonzero(np.abs(x) < np.sqrt(0.55 ** 2 - 0.5 ** 2))
    assert np.count_nonzero(g[:, 0] < 0) == overlap_rows > 0


def test_a_known_pass_at_0_2_m_gives_the_hand_computed_discomfort():
    # the robot drives along x at 1 m/s for 10 s (rows every 0.01 s); a walker stands at (5, 0.75):
    # body gap = hypot(x − 5, 0.75) − 0.55, below 0.2 m exactly while |x − 5| < 0 → never (0.75 − 0.55 = 0.2)
    t = np.arange(0, 10.0, 0.01)
    robot = np.stack([t, np.zeros_like(t)], -1)
    g = body_gaps_over_time(robot, 0.3, np.tile([[5.0, 0.75]], (len(t), 1, 1)), [0.25])
    m = crowd_metrics(g, True, False, 10.0, path_length(robot))
    assert m.min_walker_distance == pytest.approx(0.2) and m.discomfort == 0.0 and m.success
    # 0.1 m closer: within 0.2 m while hypot(x − 5, 0.65) < 0.75, |x − 5| < sqrt(0.75² − 0.65²) = 0.374 m
    g2 = body_gaps_over_time(robot, 0.3, np.tile([[5.0, 0.65]], (len(t), 1, 1)), [0.25])
    inside = np.abs(t - 5.0) < np.sqrt(0.75 ** 2 - 0.65 ** 2)
    assert discomfort_share(g2) == pytest.approx(inside.mean())
    assert discomfort_share(g2) == pytest.approx(2 * 0.3742 / 10.0, abs=0.002)
    m2 = crowd_metrics(g2, True, False, 10.0, path_length(robot), cpu_s=0.5)
    assert m2.success and not m2.collision and m2.time_to_goal == 10.0
    assert m2.path_length == pytest.approx(9.99) and m2.cpu_per_sim_second == pytest.approx(0.05)
    assert DISCOMFORT_M == 0.2


def test_leaving_the_room_or_not_reaching_is_no_success():
    g = np.full((5, 1), 1.0)
    assert not crowd_metrics(g, True, True, 3.0, 1.0).success
    assert not crowd_metrics(g, False, False, 3.0, 1.0).success
    agg = aggregate([crowd_metrics(g, True, False, 3.0, 1.0), crowd_metrics(g, False, False, 60.0, 2.0)])
    assert agg["success_rate"] == 0.5 and agg["time_to_goal_mean"] == 3.0 and agg["path_length_mean"] == 1.5
    assert crowd_metrics(np.zeros((0, 0)), True, False, 3.0, 1.0).min_walker_distance is None

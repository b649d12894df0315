"""Navigation in crowds (learn/crowd_nav.py): the space's choice of direction and speed, the static guarantee."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.walkers import Track
from ispace_viz.core.world import WalkerConfig
from ispace_viz.learn.crowd_nav import (
    MARGIN_M,
    SAFETY_HORIZON_S,
    CrowdController,
    choose_motion,
    look_ahead_s,
    roll_candidates,
    roll_times,
    walker_controller_for,
)
from ispace_viz.learn.space import WalkerController, run_with_walkers
from ispace_viz.scene import load_scene, loads_scene
from tests.conftest import scene_path

ROOM = (12.0, 3.6)


def _walker_ahead(p: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(T, 1, 2) a walker from p at constant velocity v at the roll-out times."""
    return (p[None] + roll_times()[:, None] * v[None])[:, None, :]


def test_free_space_goes_straight_along_the_field_at_full_speed():
    psi, s, safe = choose_motion(np.array([2.0, 1.8]), 0.0, 0.0, 1.0, 0.5, 0.3, np.zeros((len(roll_times()), 0, 2)),
                                 np.zeros(0), ROOM, 0.25, None)
    assert safe and psi == pytest.approx(0.0) and s == 1.0


@pytest.mark.parametrize("where, vel, safe_exists", [((5.0, 1.8), (-1.0, 0.0), True),  # head-on
                                                     ((3.0, 0.4), (0.0, 1.0), True),  # from the side
                                                     ((0.6, 1.8), (1.6, 0.0), False)])  # from behind, faster
def test_a_walker_that_does_not_yield_is_avoided(where, vel, safe_exists):
    p0 = np.array([2.0, 1.8])
    walkers = _walker_ahead(np.array(where), np.array(vel))
    psi, s, safe = choose_motion(p0, 0.0, 0.0, 1.0, 0.5, 0.3, walkers, np.array([0.25]), ROOM, 0.25, None)
    path = roll_candidates(p0, 0.0, np.array([psi]), np.array([s]), 0.5, roll_times(), turn_speed=1.0)[0]
    gap = np.hypot(*(path - walkers[:, 0]).T) - 0.55
    straight = roll_candidates(p0, 0.0, np.array([0.0]), np.array([1.0]), 0.5, roll_times())[0]
    gap_straight = np.hypot(*(straight - walkers[:, 0]).T) - 0.55
    assert gap_straight.min() < MARGIN_M  # going on would not do
    assert safe == safe_exists
    if safe:  # the margin (widening with the look-ahead time) is kept
        assert (gap >= MARGIN_M + 0.1 * roll_times() - 1e-9).all()
    else:  # none is: the least bad leaves the walker's line, and keeps the bodies apart longer than going on
        assert abs(psi) > 0.1 and gap.min() > gap_straight.min()


def test_a_standing_walker_blocks_the_direction_into_it_however_far_the_turn():
    p0 = np.array([2.0, 1.8])
    standing = np.broadcast_to(np.array([[2.9, 1.8]]), (len(roll_times()), 1, 2))
    psi, s, safe = choose_motion(p0, np.pi, 0.0, 1.0, 0.5, 0.3, standing, np.array([0.25]), ROOM, 0.25, None,
                                 moving=np.array([False]))
    assert safe and (s == 0 or abs(np.angle(np.exp(1j * psi))) > 0.2)


def _crowd_scene(tmp_path):
    """A corridor with a static zone and walkers from files crossing the robot's way."""
    rows = ["id,t,x,y"]
    for i, (y0, y1) in enumerate(((1.0, 2.6), (2.6, 1.0), (1.8, 2.9))):
        for k in range(0, 101):
            t = 0.1 * k
            x = 9.0 - 0.7 * t if i < 2 else 1.0 + 0.9 * t + 0.6  # two oncoming diagonals, one from behind
            y = y0 + (y1 - y0) * min(t / 10.0, 1.0)
            rows.append(f"{i},{t:.1f},{min(max(x, 0.4), 11.6):.3f},{y:.3f}")
    (tmp_path / "c.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    walkers = "".join(f'[[walker]]\ntrajectory = "c.csv"\nagent = {i}\n' for i in range(3))
    text = f"""
[room]
size = [12.0, 3.6]
[robot]
start = [1.0, 1.8]
speed = 1.0
[goal]
position = [11.0, 1.8]
[[obstacle]]
center = [6.0, 0.9]
axes = [0.5, 0.3]
[controller]
epsilon = 0.4
[sim]
dt = 0.1
duration = 40.0
{walkers}
[space]
predict = "default"
navigation = "crowd"
"""
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    return load_scene(tmp_path / "s.toml").scene


def test_the_static_guarantee_holds_among_walkers(tmp_path):
    scene = _crowd_scene(tmp_path)
    assert walker_controller_for(scene) is CrowdController
    for mode in ("none", "default"):
        run = run_with_walkers(replace(scene, space=replace(scene.space, predict=mode)), make=CrowdController)
        tr = run.trajectory
        assert tr.clearance.min() >= 0  # the static zone and the walls' margin lines: never entered
        W, D = scene.room
        assert (tr.x >= 0.3).all() and (tr.x <= W - 0.3).all() and (tr.y >= 0.3).all() and (tr.y <= D - 0.3).all()
        assert np.isfinite(tr.theta).all() and np.isfinite(tr.v).all()
    assert run.metrics.success  # with the traffic-rule prediction it also gets through


def test_field_navigation_is_the_default_and_the_shipped_crowd_scene_succeeds():
    fig4 = load_scene(scene_path("fig4_two_walkers")).scene
    assert fig4.space.navigation == "field" and walker_controller_for(fig4) is WalkerController
    streams = load_scene(scene_path("crowd_streams")).scene
    run = run_with_walkers(streams, make=walker_controller_for(streams))
    assert run.metrics.success and run.metrics.min_walker_distance > 0


def test_navigation_key_is_validated():
    from ispace_viz.scene import SceneError

    base = "[room]\nsize = [5.0, 5.0]\n[robot]\nstart = [1.0, 1.0]\n[goal]\nposition = [4.0, 4.0]\n"
    with pytest.raises(SceneError, match=r"space.navigation: must be one of field, crowd .*did you mean 'crowd'"):
        loads_scene(base + '[space]\nnavigation = "crwd"\n', "n.toml")


def test_track_walker_config_is_hashable_and_comparable():
    tr = Track.of([0.0, 1.0], [[1.0, 1.0], [2.0, 1.0]])
    a = WalkerConfig(tr.start, tr.end, track=tr, reactive=False)
    assert a == WalkerConfig(tr.start, tr.end, track=Track.of([0.0, 1.0], [[1.0, 1.0], [2.0, 1.0]]), reactive=False)
    assert hash(a) == hash(replace(a))


@pytest.mark.parametrize("speed, wheelbase, radius", [(0.5, 0.5, 0.3), (1.0, 0.5, 0.3), (0.3, 0.8, 0.25), (2.0, 0.5, 0.3)])
def test_the_look_ahead_covers_getting_out_of_a_walkers_way(speed, wheelbase, radius):
    h = look_ahead_s(speed, wheelbase, radius)
    assert h >= (0.5 * np.pi * wheelbase + 2 * radius) / speed - 1e-9  # a quarter turn, then a body width
    assert h >= SAFETY_HORIZON_S and roll_times(h)[-1] == pytest.approx(h)
    assert look_ahead_s(speed, wheelbase, radius, predicting=False) == SAFETY_HORIZON_S


def _head_on_scene(tmp_path, predict: str):
    """Paper Fig 4's corridor: a slow robot (0.5 m/s) and a faster walker (0.6 m/s) from a file, head-on,
    walking to where the robot starts (it never yields)."""
    rows = ["id,t,x,y"]
    a, b = np.array([10.8, 1.8]), np.array([1.3, 1.75])
    n = int(np.hypot(*(b - a)) / 0.6 / 0.2)
    for k in range(n + 1):
        p = a + (b - a) * k / n
        rows.append(f"0,{0.2 * k:.1f},{p[0]:.4f},{p[1]:.4f}")
    (tmp_path / "w.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    text = f"""
[room]
size = [12.0, 3.6]
[robot]
start = [1.0, 1.8]
speed = 0.5
wheelbase = 0.5
radius = 0.3
[goal]
position = [11.0, 1.8]
tolerance = 0.15
[[walker]]
trajectory = "w.csv"
agent = 0
axes = [0.6, 0.4]
radius = 0.25
[controller]
epsilon = 0.4
[sim]
dt = 0.1
duration = 40.0
[space]
predict = "{predict}"
navigation = "crowd"
"""
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    return load_scene(tmp_path / "s.toml").scene


def test_a_slow_robot_steps_out_of_a_faster_head_on_walkers_way(tmp_path):
    """Backing away along the walker's path only delays the conflict (it walks faster, to where the
    robot started): the robot leaves its way in time and gets past, and the static guarantee holds."""
    scene = _head_on_scene(tmp_path, "default")
    run = run_with_walkers(scene, make=CrowdController)
    tr = run.trajectory
    assert run.metrics.success and run.min_distance > MARGIN_M
    assert (np.maximum.accumulate(tr.x) - tr.x).max() < 0.2  # it does not back away along the corridor
    assert tr.clearance.min() >= 0 and (tr.y >= 0.3).all() and (tr.y <= 3.3).all()


def test_one_robots_static_field_is_the_vectorized_field(tmp_path):
    """The crowd controller samples one robot's static field on the field's scalar twin: the same
    sample as the vectorized evaluation, walls and a static zone included."""
    ctrl = CrowdController(_crowd_scene(tmp_path), "none")
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(0.31, 11.69, 300), rng.uniform(0.31, 3.29, 300)])
    ref = ctrl.static_field.evaluate(pts)
    for i in range(len(pts)):
        got = ctrl.sample(pts[i:i + 1])
        for name in ("rho", "jac", "d1", "d2", "lam", "normal1", "normal2"):
            a, b = getattr(got, name)[0], getattr(ref, name)[i]
            assert np.allclose(a, b, rtol=0, atol=1e-12) or (np.isinf(a).all() and np.isinf(b).all()), name
        assert (got.k1[0], got.k2[0], got.inside[0]) == (ref.k1[i], ref.k2[i], ref.inside[i])


def test_walkers_too_far_to_come_near_change_no_choice():
    """Given how fast each walker moves, those that cannot come within the margins over the look-ahead
    are left out: the choice is the one made with every walker counted (up to 2 m/s)."""
    rng = np.random.default_rng(11)
    h = look_ahead_s(0.5, 0.5, 0.3)
    times = roll_times(h)
    for _ in range(150):
        p0 = rng.uniform([1.0, 0.5], [11.0, 3.1])
        m = int(rng.integers(1, 5))
        speed = rng.uniform(0.0, 1.2, m)
        heading = rng.uniform(-np.pi, np.pi, m)
        start = rng.uniform([0.3, 0.3], [11.7, 3.3], (m, 2))
        vel = speed[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
        walkers = start[None] + (times - times[0])[:, None, None] * vel[None]
        moving = rng.random(m) > 0.2
        walkers = np.where(moving[None, :, None], walkers, start[None])
        args = (p0, rng.uniform(-np.pi, np.pi), 0.0, 0.5, 0.5, 0.3, walkers, np.full(m, 0.25), ROOM, 0.3,
                rng.uniform(-1, 1), 8.0, moving, None, h)
        assert choose_motion(*args, walker_speed=speed) == choose_motion(*args)


def test_predicting_only_when_a_walker_can_come_near_changes_nothing(tmp_path, monkeypatch):
    """While every walker is too far to matter, nothing is predicted: the run is the same."""
    scene = _head_on_scene(tmp_path, "default")
    skipped = []
    far = CrowdController._all_far
    monkeypatch.setattr(CrowdController, "_all_far", lambda self: skipped.append(far(self)) or skipped[-1])
    lean = run_with_walkers(scene, make=CrowdController).trajectory
    monkeypatch.setattr(CrowdController, "_all_far", lambda self: False)
    full = run_with_walkers(scene, make=CrowdController).trajectory
    assert 0.1 < np.mean(skipped) < 0.9  # it skipped some predictions, not all
    assert np.array_equal(np.column_stack([lean.x, lean.y, lean.phi]), np.column_stack([full.x, full.y, full.phi]))


def test_a_continued_controller_keeps_the_prediction_it_carries_on_with(tmp_path):
    """A scene change that keeps the walkers and the mode carries on with the latest prediction, and
    with the walkers' speeds it was made at (what bounds which walkers can come near)."""
    scene = _crowd_scene(tmp_path)
    ctrl = CrowdController(scene, "default")
    for k in range(1, 121):  # 12 s: the walkers' speeds have changed since the start
        ctrl.advance_to(0.1 * k, np.array([1.0 + 0.02 * k]), np.array([1.8]))
    new = ctrl.continued(scene)
    assert np.array_equal(new.predicted(), ctrl.predicted())
    assert np.array_equal(new._pred_speed, ctrl._pred_speed)
    assert not np.array_equal(new._pred_speed, CrowdController(scene, "default")._pred_speed)

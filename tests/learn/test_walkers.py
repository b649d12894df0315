"""Walkers follow their habits (paper §3.1 traffic rule, measured along the path) and never
overlap obstacles; the observation phase recognises each habit."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distances
from ispace_viz.core.world import HABITS, RobotConfig, Scene, WalkerConfig
from ispace_viz.learn.habits import observe_walker
from ispace_viz.learn.walkers import Crowd, Others
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def corridor(habit: str, depth: float = 5.0, obstacles=()) -> Scene:
    y = depth / 2
    return Scene("t", (12.0, depth), RobotConfig(start=(1.0, y)), (11.0, y), 0.15, obstacles=tuple(obstacles),
                 walkers=(WalkerConfig((11.0, y), (1.0, y), 0.6, habit),))


def cross(h: np.ndarray, r: np.ndarray) -> np.ndarray:
    return h[..., 0] * r[..., 1] - h[..., 1] * r[..., 0]


@pytest.mark.parametrize("habit, side", [("keep-left", "right"), ("keep-right", "left")])
@pytest.mark.parametrize("offset", [-0.3, 0.0, 0.3])
def test_traffic_habit_passes_an_oncoming_agent_on_its_side(habit, side, offset):
    """Keep-left passes oncoming people on its right, keep-right on its left, wherever they come from."""
    sc = corridor(habit)
    c = Crowd(sc)
    px, py, dt = 1.0, sc.walkers[0].start[1] + offset, 0.02
    got = None
    for _ in range(1500):
        c.step(dt, Others(np.array([[px, py]]), np.array([0.3]), np.array([0])))
        px += 0.5 * dt
        if got is None and c.x[0] <= px:  # abreast: the side of the agent seen from the walker
            h = np.array([np.cos(c.phi[0]), np.sin(c.phi[0])])
            got = "right" if cross(h, np.array([px - c.x[0], py - c.y[0]])) < 0 else "left"
    assert got == side
    assert c.arrived[0]


def nearest_sides(path: np.ndarray, scene: Scene, near_m: float = 0.8) -> tuple[int, int]:
    """(steps with the nearest static obstacle — zone or wall — on the right, on the left)."""
    motion = path[2:] - path[:-2]
    p = path[1:-1]
    W, D = scene.room
    d = [p[:, 0], W - p[:, 0], p[:, 1], D - p[:, 1]]
    to = [np.array([-1.0, 0.0]), np.array([1.0, 0.0]), np.array([0.0, -1.0]), np.array([0.0, 1.0])]
    dist = np.stack(d, -1)
    vec = np.broadcast_to(np.stack(to), (len(p), 4, 2))
    if scene.obstacles:
        dz, nz = signed_distances(p, EllipseArrays.of(scene.obstacles))
        dist = np.concatenate([dist, dz], 1)
        vec = np.concatenate([vec, -nz], 1)
    k = np.argmin(dist, axis=1)
    rows = np.arange(len(p))
    near = dist[rows, k] < near_m
    c = cross(motion, vec[rows, k])
    return int(np.count_nonzero(near & (c < 0))), int(np.count_nonzero(near & (c > 0)))


@pytest.mark.parametrize("habit", ["keep-left", "keep-right"])
@pytest.mark.slow
def test_traffic_habit_keeps_walls_and_zones_on_its_side(habit):
    """Along a corridor past a zone, the nearby wall or zone is on the kept side in ≥ 80% of steps."""
    obstacle = SecurityEllipse.make((6.0, 1.6), (0.6, 0.4))
    sc = corridor(habit, 3.2, (obstacle,))
    c = Crowd(sc)
    path = [c.pos[0].copy()]
    for _ in range(1500):
        c.step(0.02)
        path.append(c.pos[0].copy())
    right, left = nearest_sides(np.array(path), sc)
    kept = left if habit == "keep-left" else right
    assert c.arrived[0] and right + left > 50
    assert kept >= 0.8 * (right + left)


@pytest.mark.parametrize("habit", HABITS)
@pytest.mark.slow
def test_walker_bodies_never_overlap_obstacles(habit):
    base = load_scene(scene_path("cluttered_room")).scene
    starts = [base.robot.start, (base.goal[0], base.robot.start[1]), (base.robot.start[0], base.goal[1])]
    ws = tuple(WalkerConfig(tuple(map(float, s)), base.goal, 0.6, habit, radius=0.25) for s in starts[:1])
    ws += tuple(WalkerConfig(base.goal, tuple(map(float, s)), 0.6, habit, radius=0.25) for s in starts[1:])
    from dataclasses import replace

    sc = replace(base, walkers=ws)
    c = Crowd(sc, world=np.arange(len(ws)))  # each in its own world: obstacles only
    bodies = EllipseArrays.of(sc.obstacles, body=True)
    worst = np.inf
    for _ in range(2500):
        c.step(0.02)
        worst = min(worst, float((signed_distances(c.pos, bodies)[0] - c.radius[:, None]).min()))
        if c.arrived.all():
            break
    assert worst > 0.0


@pytest.mark.parametrize("habit", HABITS)
@pytest.mark.slow
def test_observation_recognises_the_habit(habit):
    sc = corridor(habit, 4.0)
    for seed in (0, 1):
        ob = observe_walker(sc, 0, seed=seed)
        assert ob.guess == habit, ob.scores
        assert ob.samples > 300

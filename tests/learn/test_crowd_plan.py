"""The way around the standing crowd (learn/crowd_plan.py): Euclidean in the open, around people who stand,
none out of a closed ring, and dearer across the places moving walkers will stand."""

from __future__ import annotations

import numpy as np

from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.world import RobotConfig, Scene
from ispace_viz.learn.crowd_plan import CELL_M, way_grid, way_map

NONE = np.zeros((0, 2))


def _scene(zones=()) -> Scene:
    return Scene("t", (10.0, 8.0), RobotConfig(start=(5.0, 0.6), heading=0.0), (5.0, 7.5), 0.15, tuple(zones))


def _ring(n=16, r=3.0):
    a = 2 * np.pi * (np.arange(n) + 0.5) / n
    return np.array([5.0, 4.0]) + r * np.stack([np.cos(a), np.sin(a)], -1)


def test_in_the_open_the_way_is_the_straight_line_within_the_grid():
    g = way_grid(_scene(), 0.3)
    m = way_map(g, 0.3, NONE, np.zeros(0), NONE, np.zeros(0))
    rng = np.random.default_rng(1)
    p = rng.uniform([0.5, 0.5], [9.5, 7.5], (200, 2))
    d = np.hypot(*(p - np.array([5.0, 7.5])).T)
    w = m.at(p)
    # 16 moves: within ~3% of the Euclidean length, plus a cell at each end
    assert np.all(np.abs(w - d) <= 0.03 * d + 2 * CELL_M)


def test_a_closed_ring_of_standing_walkers_has_no_way_out_and_outside_goes_round():
    g = way_grid(_scene(), 0.3)
    ring = _ring()
    m = way_map(g, 0.3, ring, np.full(16, 0.25), NONE, np.zeros(0))
    assert not np.isfinite(m.at(np.array([[5.0, 4.0]]))[0])  # inside: 1.18 m spacing < 2 × 0.6 m discs
    outside = m.at(np.array([[5.0, 0.5]]))[0]
    assert np.isfinite(outside) and outside > 7.0 + 2.0  # round the ring, not through it
    down = m.descent(np.array([5.0, 0.5]))
    assert abs(np.cos(down)) > 0.7  # it leads sideways round the ring, not up into it


def test_places_where_walkers_will_stand_are_passable_but_dearer():
    g = way_grid(_scene(), 0.3)
    ring = _ring()
    open_way = way_map(g, 0.3, NONE, np.zeros(0), NONE, np.zeros(0)).at(np.array([[5.0, 4.0]]))[0]
    future = way_map(g, 0.3, NONE, np.zeros(0), ring, np.full(16, 0.25)).at(np.array([[5.0, 4.0]]))[0]
    assert np.isfinite(future) and future > open_way + 0.5


def test_static_zones_are_never_on_the_way():
    zone = SecurityEllipse((5.0, 4.0), 2.0, 0.8, 0.0, 1.5, 0.5)
    g = way_grid(_scene([zone]), 0.3)
    m = way_map(g, 0.3, NONE, np.zeros(0), NONE, np.zeros(0))
    assert not np.isfinite(m.at(np.array([[5.0, 4.0], [6.5, 4.0]]))).any()
    assert m.at(np.array([[5.0, 0.6]]))[0] > 6.9 + 0.3  # round the zone

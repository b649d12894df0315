"""Walker zones and the predicted-path ellipse (SPEC §10); body distances; ray–disc scans."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.field.navigation import build_field, streamlines
from ispace_viz.core.geometry.ellipse import (
    EllipseArrays,
    SecurityEllipse,
    inside,
    ray_ellipse_distance,
    signed_distances,
)
from ispace_viz.core.walkers import body_gaps, path_zone, ray_disc_distance, walker_zone


def test_walker_zone_has_a_along_the_heading():
    z = walker_zone((2.0, 1.0), np.pi / 2, (0.6, 0.4), 0.25)
    d, _ = signed_distances(np.array([[2.0, 1.59], [2.39, 1.0], [2.41, 1.0]]), EllipseArrays.of([z]))
    assert d[0, 0] < 0 and d[1, 0] < 0 and d[2, 0] > 0
    assert (z.body_a, z.body_b) == (0.25, 0.25)


def test_path_zone_of_a_straight_path():
    path = np.column_stack([np.linspace(0, 2, 21), np.full(21, 1.0)])
    z = path_zone(path, (0.6, 0.4), 0.25)
    assert z.center == pytest.approx((1.0, 1.0))
    assert (z.a, z.b) == pytest.approx((1.0 + 0.6, 0.4))
    assert abs(np.sin(z.angle)) < 1e-12


def test_path_zone_of_a_curved_path_covers_it():
    s = np.linspace(0, 1, 31)
    path = np.column_stack([3 * s, 0.8 * s * s])  # sags below its chord
    z = path_zone(path, (0.6, 0.4), 0.25)
    arc = np.sum(np.hypot(*np.diff(path, axis=0).T))
    u = path[-1] / np.hypot(*path[-1])
    across = path @ np.array([-u[1], u[0]])
    assert z.a == pytest.approx(arc / 2 + 0.6)
    assert z.b == pytest.approx(0.4 + (across.max() - across.min()) / 2)  # b + the lateral spread
    assert inside(path, EllipseArrays.of([z])).all()
    # its centre is the middle of the path's extent, off the chord toward the bend
    chord_mid = (path[0] + path[-1]) / 2
    n = np.array([-path[-1, 1], path[-1, 0]]) / np.hypot(*path[-1])
    assert (np.array(z.center) - chord_mid) @ n < 0  # the path lies right of the chord's left normal


def test_degenerate_path_is_the_walker_zone():
    z = path_zone(np.array([[1.0, 1.0], [1.0, 1.0]]), (0.6, 0.4), 0.25, heading=0.3)
    assert z == walker_zone((1.0, 1.0), 0.3, (0.6, 0.4), 0.25)


def test_body_gaps():
    g = body_gaps(np.array([[0.0, 0.0]]), [0.3], np.array([[1.0, 0.0], [0.5, 0.0]]), np.array([0.25, 0.25]))
    assert g[0] == pytest.approx([0.45, -0.05])


def test_ray_disc_matches_ray_ellipse_on_circles():
    rng = np.random.default_rng(0)
    o = rng.uniform(0, 5, (50, 2))
    a = rng.uniform(0, 2 * np.pi, 50)
    u = np.column_stack([np.cos(a), np.sin(a)])
    c = np.array([[2.0, 2.0], [3.5, 1.0]])
    r = np.array([0.5, 0.3])
    ells = EllipseArrays.of([SecurityEllipse.make(tuple(ci), (ri, ri)) for ci, ri in zip(c, r, strict=True)])
    want = ray_ellipse_distance(o, u, ells)
    got = ray_disc_distance(o, u, c, r)
    fin = np.isfinite(want)
    assert np.array_equal(fin, np.isfinite(got))
    assert np.allclose(got[fin], want[fin], atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_field_with_moving_zones_keeps_the_static_guarantees(seed):
    """At any instant the rebuilt field is an ordinary field of ellipses: gradient lines from a
    seed grid reach the goal and never enter a walker's current or predicted zone."""
    rng = np.random.default_rng(seed)
    static = (SecurityEllipse.make((6.0, 3.0), (0.8, 0.5)),)
    heading = rng.uniform(-np.pi, np.pi)
    walker = walker_zone((float(rng.uniform(3, 9)), float(rng.uniform(1, 2))), heading, (0.6, 0.4), 0.25)
    s = np.linspace(0, 1, 31)
    bend = rng.uniform(-0.6, 0.6)
    path = np.column_stack([8.5 - 2.0 * s, 4.5 + bend * s * s])
    predicted = path_zone(path, (0.6, 0.4), 0.25)
    zones = static + (walker, predicted)
    f = build_field(zones, (11.0, 3.0), None, 0.3)
    if f.overlapping:
        pytest.skip("zones overlap in this draw")
    xs, ys = np.meshgrid(np.linspace(0.5, 4.0, 8), np.linspace(0.5, 5.5, 8))
    seeds = np.column_stack([xs.ravel(), ys.ravel()])
    ells = EllipseArrays.of(list(zones))
    seeds = seeds[signed_distances(seeds, ells)[0].min(axis=1) > 0.05]
    paths, lengths, reached = streamlines(f, seeds, step_m=0.02, max_steps=2500)
    assert reached.all()
    pts = np.concatenate([paths[i, : lengths[i]] for i in range(len(seeds))])
    assert signed_distances(pts, ells)[0].min() > -1e-3


def test_track_bank_equals_each_track():
    from ispace_viz.core.walkers import Track, TrackBank

    rng = np.random.default_rng(3)
    tracks = [Track.of([0.0, 1.3, 2.0, 5.0], [[10, 1.0], [9.0, 1.0], [9.0, 1.7], [9.0, 1.7]]),
              Track.of([0.5], [[2.0, 2.0]]),
              Track.of([1.0, 2.0], [[0.0, 0.0], [1.0, 1.0]])]
    tracks.append(Track.of(np.cumsum(rng.uniform(0.05, 0.4, 40)), rng.uniform(0, 5, (40, 2))))
    bank = TrackBank(tracks)
    for t in np.concatenate([[-1.0, 0.0, 0.5, 1.3, 2.0, 5.0, 20.0], rng.uniform(-1, 12, 200)]):
        pos, heading, speed, arrived = bank.at(float(t))
        for i, tr in enumerate(tracks):
            assert np.allclose(pos[i], tr.position(float(t)), atol=1e-12, rtol=0)
            assert heading[i] == pytest.approx(tr.heading(float(t)), abs=1e-12)
            assert speed[i] == pytest.approx(np.hypot(*tr.velocity(float(t))), abs=1e-12)
            assert arrived[i] == (t >= tr.t_end)

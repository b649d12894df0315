"""Ellipse geometry: Eberly signed distance, normals, inside test, ray intersections."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import (
    EllipseArrays,
    SecurityEllipse,
    ellipse_gap,
    inside,
    ray_ellipse_distance,
    signed_distance,
    signed_distances,
)

ELLIPSES = [
    SecurityEllipse.make((5.0, 4.0), (3.0, 1.0), 0.4),
    SecurityEllipse.make((2.0, 1.0), (4.0, 0.3), -1.1),  # slender
    SecurityEllipse.make((0.0, 0.0), (1.5, 1.5)),  # circle
    SecurityEllipse.make((1.0, -2.0), (0.6, 1.8), 0.2),  # b > a: normalised
]


def brute_force_distance(points, e, n=60_000):
    pts = e.outline(n)
    out = np.empty(len(points))
    for i in range(0, len(points), 100):
        chunk = points[i : i + 100]
        out[i : i + 100] = np.min(np.linalg.norm(chunk[:, None, :] - pts[None], axis=-1), axis=1)
    return out


@pytest.mark.parametrize("e", ELLIPSES)
@pytest.mark.slow
def test_signed_distance_matches_brute_force(e):
    rng = np.random.default_rng(1)
    c = np.array(e.center)
    pts = c + rng.uniform(-1.5 * e.a, 1.5 * e.a, (400, 2))
    d, _ = signed_distance(pts, e)
    bf = brute_force_distance(pts, e)
    assert np.max(np.abs(np.abs(d) - bf)) < 1e-5  # brute force is a 60k-gon
    ins = inside(pts, EllipseArrays.of([e]))[:, 0]
    assert np.array_equal(ins, d < 0)


@pytest.mark.parametrize("e", ELLIPSES)
def test_normal_is_gradient_of_distance(e):
    rng = np.random.default_rng(2)
    c = np.array(e.center)
    pts = c + rng.uniform(-2 * e.a, 2 * e.a, (300, 2))
    d, n = signed_distance(pts, e)
    pts, n = pts[d > 0.05], n[d > 0.05]  # outside, away from the boundary: d is smooth there
    h = 1e-6
    gx = (signed_distance(pts + [h, 0], e)[0] - signed_distance(pts - [h, 0], e)[0]) / (2 * h)
    gy = (signed_distance(pts + [0, h], e)[0] - signed_distance(pts - [0, h], e)[0]) / (2 * h)
    assert np.max(np.abs(np.stack([gx, gy], -1) - n)) < 1e-6
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)


def test_inside_points_including_centre_and_major_axis():
    e = SecurityEllipse.make((0.0, 0.0), (3.0, 1.0))
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.5, 0.0], [0.0, 0.5], [2.9, 0.1]])
    d, n = signed_distance(pts, e)
    bf = brute_force_distance(pts, e)
    assert np.all(d < 0)
    assert np.max(np.abs(-d - bf)) < 1e-5
    assert np.all(np.isfinite(n))


def test_normalisation_swaps_axes_and_rotates():
    e = SecurityEllipse.make((0.0, 0.0), (0.5, 2.0), 0.0)
    assert e.a == 2.0 and e.b == 0.5 and np.isclose(e.angle, np.pi / 2)
    d, _ = signed_distance(np.array([[0.0, 2.5], [0.6, 0.0]]), e)
    assert np.allclose(d, [0.5, 0.1])


def test_many_points_many_ellipses_shapes():
    ells = EllipseArrays.of(ELLIPSES)
    pts = np.random.default_rng(3).uniform(-5, 8, (1000, 2))
    d, n = signed_distances(pts, ells)
    assert d.shape == (1000, len(ELLIPSES)) and n.shape == (1000, len(ELLIPSES), 2)
    for k, e in enumerate(ELLIPSES):
        dk, nk = signed_distance(pts, e)
        assert np.allclose(d[:, k], dk) and np.allclose(n[:, k], nk)


def test_ray_distances_match_marching():
    ells = EllipseArrays.of(ELLIPSES)
    rng = np.random.default_rng(4)
    origins = rng.uniform(-4, 8, (60, 2))
    ang = rng.uniform(-np.pi, np.pi, 60)
    dirs = np.stack([np.cos(ang), np.sin(ang)], -1)
    t = ray_ellipse_distance(origins, dirs, ells)
    s = np.arange(0, 20, 1e-3)
    for i in range(60):
        ray = origins[i] + s[:, None] * dirs[i]
        ins = inside(ray, ells)
        for k in range(len(ELLIPSES)):
            hit = np.nonzero(ins[:, k])[0]
            expected = s[hit[0]] if hit.size else np.inf
            if np.isinf(expected):
                assert np.isinf(t[i, k]) or t[i, k] > 19.9
            else:
                assert abs(t[i, k] - expected) < 2e-3


def test_gap_of_two_circles():
    e1 = SecurityEllipse.make((0.0, 0.0), (1.0, 1.0))
    e2 = SecurityEllipse.make((3.0, 0.0), (0.5, 0.5))
    assert ellipse_gap(e1, e2) == pytest.approx(1.5, abs=1e-4)
    e3 = SecurityEllipse.make((1.2, 0.0), (0.5, 0.5))
    assert ellipse_gap(e1, e3) < 0

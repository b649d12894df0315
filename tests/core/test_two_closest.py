"""The pruned two-closest search and the ray test give exactly what the plain computations give."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import (
    EllipseArrays,
    ray_ellipse_distance,
    signed_distances,
    two_closest,
    two_closest_of,
)
from ispace_viz.scene import load_scene
from tests.conftest import SCENES


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_pruned_two_closest_equals_full_search(path):
    scene = load_scene(path).scene
    if not scene.obstacles:
        pytest.skip("no zones")
    ells = EllipseArrays.of(scene.obstacles)
    rng = np.random.default_rng(7)
    W, D = scene.room
    pts = np.concatenate([
        np.stack([rng.uniform(-1, W + 1, 3000), rng.uniform(-1, D + 1, 3000)], -1),
        np.concatenate([e.outline(64, scale=s) for e in scene.obstacles for s in (0.5, 0.999, 1.001, 1.3)]),
        np.array([e.center for e in scene.obstacles]),  # exact centres (circles: a = b)
    ])
    got = two_closest(pts, ells)
    want = two_closest_of(*signed_distances(pts, ells))
    for name, g, w in zip(("d1", "d2", "k1", "k2", "n1", "n2"), got, want, strict=True):
        np.testing.assert_array_equal(g, w, err_msg=name)
    d1, d2 = got[0], got[1]
    assert np.all(d1 <= d2) and np.all(np.isfinite(d1))


def test_field_with_and_without_precomputed_distances():
    scene = load_scene(SCENES[1]).scene
    field = scene.build_field()
    rng = np.random.default_rng(3)
    pts = np.stack([rng.uniform(0, scene.room[0], 20000), rng.uniform(0, scene.room[1], 20000)], -1)
    a = field.evaluate(pts)  # more than one evaluation block
    b = field.evaluate(pts, distances=signed_distances(pts, field.arrays))
    for name in ("rho", "jac", "d1", "d2", "k1", "k2", "lam", "inside", "normal1"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    c = field.evaluate(pts[:100])
    np.testing.assert_array_equal(a.jac[:100], c.jac)


def test_ray_distance_with_broadcast_origins_and_inside_origin():
    scene = load_scene(SCENES[1]).scene
    ells = EllipseArrays.of(scene.obstacles, body=True)
    ang = np.linspace(0, 2 * np.pi, 90, endpoint=False)
    dirs = np.stack([np.cos(ang), np.sin(ang)], -1)[None].repeat(3, 0)
    origins = np.array([[0.5, 0.5], [6.0, 5.0], list(scene.obstacles[0].center)])
    view = np.broadcast_to(origins[:, None, :], dirs.shape)
    full = np.ascontiguousarray(view)
    np.testing.assert_array_equal(ray_ellipse_distance(view, dirs, ells), ray_ellipse_distance(full, dirs, ells))
    t = ray_ellipse_distance(full, dirs, ells)
    assert np.all(t[2, :, 0] == 0.0)  # the origin inside the first body
    hit = np.isfinite(t) & (t > 0)
    p = full[..., None, :] + np.where(hit, t, 0.0)[..., None] * dirs[..., None, :]
    # Every finite hit lies on its ellipse: (x/a)² + (y/b)² = 1 in the ellipse frame.
    lx = ells.cos * (p[..., 0] - ells.cx) + ells.sin * (p[..., 1] - ells.cy)
    ly = ells.cos * (p[..., 1] - ells.cy) - ells.sin * (p[..., 0] - ells.cx)
    q = (lx / ells.a) ** 2 + (ly / ells.b) ** 2
    assert hit.any() and np.allclose(q[hit], 1.0, atol=1e-9)

"""The closest-zone blends (core/junction.py): compiled = numpy, pruned = unpruned, on rooms with walls.

Random rooms with zones near each other and near the walls, and points where three or more
boundaries meet (corners of the margin rectangle, zone–zone–wall junctions): the places the
pruning (band, third boundary within δ, the distance bound of the third-ellipse search, boundaries
with w_k = 0) decides what is evaluated.
"""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from ispace_viz.core.backend import kernels
from ispace_viz.core.field import junction
from ispace_viz.core.field.navigation import NavigationField, build_field
from ispace_viz.core.geometry.ellipse import SecurityEllipse, signed_distances, two_closest

SWITCHING = ("d1", "d2", "k1", "k2", "lam", "inside", "normal1", "normal2")


def _room_field(seed: int) -> NavigationField:
    """A W×D room with 2–7 zones (none overlapping, none past a margin line) and δ up to 0.6 m."""
    rng = np.random.default_rng(seed)
    W, D = rng.uniform(6, 12), rng.uniform(5, 10)
    margin = rng.uniform(0.1, 0.4)
    goal = (rng.uniform(1, W - 1), rng.uniform(1, D - 1))
    for _ in range(200):
        ells = [SecurityEllipse.make((rng.uniform(0.8, W - 0.8), rng.uniform(0.8, D - 0.8)),
                                     (rng.uniform(0.3, 1.2), rng.uniform(0.2, 0.8)), rng.uniform(0, np.pi))
                for _ in range(rng.integers(2, 8))]
        f = build_field(ells, goal, boundary_layer=rng.uniform(0.2, 0.6), room=(W, D), wall_margin=margin)
        far = np.hypot(*(np.array(goal) - [e.center for e in ells]).T).min() > 1.5
        if not f.overlapping and not f.wall_overlaps and far:
            return f
    raise AssertionError("no valid random room")


def _junction_points(f: NavigationField, seed: int, n: int = 4000) -> np.ndarray:
    """Uniform points, points close to every corner of the margin rectangle, and points where the
    third closest boundary is within δ of the second (found among many candidates)."""
    rng = np.random.default_rng(seed + 1)
    W, D = f.walls.room
    m = f.walls.margin
    uniform = np.stack([rng.uniform(0, W, n), rng.uniform(0, D, n)], -1)
    corners = np.array([(m, m), (W - m, m), (m, D - m), (W - m, D - m)])
    near_corner = (corners[rng.integers(0, 4, n)] + rng.normal(0, f.boundary_layer, (n, 2)))
    many = np.stack([rng.uniform(0, W, 20 * n), rng.uniform(0, D, 20 * n)], -1)
    d = np.sort(f.boundary_distances(many), axis=1)
    triple = many[(d[:, 2] - d[:, 1] < f.boundary_layer) & (d[:, 1] - d[:, 0] < f.boundary_layer)]
    return np.concatenate([uniform, near_corner, triple[:n]])


@pytest.mark.skipif(not kernels.enabled(), reason="numba not installed (numpy path only)")
@pytest.mark.parametrize("seed", range(8))
def test_compiled_blend_equals_numpy_blend_in_rooms(seed):
    """Switching data bit for bit, ρ and J to 1e-12 (the fields' complex arithmetic differs)."""
    f = _room_field(seed)
    pts = _junction_points(f, seed)
    got = f.evaluate(pts)
    with kernels.numpy_only():
        want = f.evaluate(pts)
    for name in SWITCHING:
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    for name in ("rho", "jac"):
        g, w = getattr(got, name), getattr(want, name)
        assert np.all(np.abs(g - w) <= 1e-12 * np.maximum(1.0, np.abs(w))), name
    assert (want.lam[~want.inside] > 0).any() and (got.k2 >= len(f.ellipses)).any()  # blends, walls met


@pytest.mark.parametrize("compiled", [False, True], ids=["numpy", "compiled"])
@pytest.mark.parametrize("seed", range(8))
def test_pruned_blend_equals_the_symmetric_blend_everywhere(seed, compiled):
    """The field (pair blend, the junction blend only where a third boundary is within δ, the
    fields of boundaries with w_k > 0 only) equals the symmetric blend over every boundary taken
    at every point without any pruning: they differ by rounding only."""
    if compiled and not kernels.enabled():
        pytest.skip("numba not installed")
    f = _room_field(seed)
    pts = _junction_points(f, seed)
    with kernels.numpy_only() if not compiled else contextlib.nullcontext():
        s = f.evaluate(pts)
        out = ~s.inside
        p = pts[out]
        z = p[:, 0] + 1j * p[:, 1]
        rho, jac, lam = np.zeros((len(p), 2)), np.zeros((len(p), 2, 2)), np.zeros(len(p))
        junction.junction_blend(f, p, z, np.arange(len(p)), rho, jac, lam, s.k2[out])
    assert np.all(np.abs(rho - s.rho[out]) <= 1e-9 * np.maximum(1.0, np.abs(rho)))
    assert np.all(np.abs(jac - s.jac[out]) <= 1e-9 * np.maximum(1.0, np.abs(jac)))
    assert np.all(np.abs(lam - s.lam[out]) <= 1e-12)
    pair = (s.lam[out] > 0) & (s.lam[out] < 1)
    assert pair.sum() > 100  # the comparison covers the boundary layer, not just single-zone points


@pytest.mark.skipif(not kernels.enabled(), reason="numba not installed (numpy path only)")
@pytest.mark.parametrize("seed", range(6))
def test_junction_kernels_are_bit_identical_to_their_numpy_references(seed):
    """merge_walls, the third-ellipse search and the junction weights, kernel by kernel."""
    f = _room_field(seed)
    pts = _junction_points(f, seed)
    K = len(f.ellipses)
    d1, d2, k1, k2, n1, n2 = two_closest(pts, f.arrays)
    wd = f.walls.distances(pts)
    got = kernels.merge_walls(wd, K, f.walls.normal, d1, d2, k1, k2, n1, n2)
    want = junction._merge_walls_numpy(wd, f.walls, K, d1, d2, k1, k2, n1, n2)
    flat = (np.stack(want[0:2], 1), np.stack(want[2:4], 1), np.stack(want[4:6], 1))
    for g, w, w3 in zip(got, flat, want[6], strict=True):
        np.testing.assert_array_equal(g[:, :2], w)
        np.testing.assert_array_equal(g[:, 2], w3)

    md1, md2, mk1, mk2, mn1, mn2, (d3, k3, n3) = want
    idx = np.arange(len(pts))
    a = (d3.copy(), k3.copy(), n3.copy())
    b = (d3.copy(), k3.copy(), n3.copy())
    kernels.third_ellipse(pts, md2, k1, k2, f.boundary_layer, f.arrays, junction.NEWTON_STOP, *a)
    junction._third_ellipse_numpy(f, pts, idx, md2, (k1, k2), f.boundary_layer, *b)
    for g, w in zip(a, b, strict=True):
        np.testing.assert_array_equal(g, w)
    if K >= 3:  # the search finds ellipses closer than the merge's third (beyond the two closest)
        assert (a[1] != k3).any()

    D = f.boundary_distances(pts)
    nrm = _normals(f, pts)
    got = kernels.junction_weights(D, nrm[..., 0], nrm[..., 1], f.boundary_layer, mk2)
    want = junction._junction_weights_numpy(D, nrm[..., 0], nrm[..., 1], f.boundary_layer, mk2)
    for name, g, w in zip(("on", "wt", "gx", "gy", "lam"), got, want, strict=True):
        np.testing.assert_array_equal(g, w, err_msg=name)
    assert got[0].sum(axis=1).max() >= 3  # three or more boundaries blended somewhere


def _normals(f: NavigationField, pts: np.ndarray) -> np.ndarray:
    _, n = signed_distances(pts, f.arrays)
    return np.concatenate([n, np.broadcast_to(f.walls.normal, (len(pts), 4, 2))], 1)

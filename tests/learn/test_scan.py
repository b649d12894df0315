"""Range scans (SPEC §6) against brute-force ray marching on the map."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.backend import kernels
from ispace_viz.core.geometry.ellipse import EllipseArrays, inside
from ispace_viz.learn.scan import (
    range_scan,
    range_scan_batched,
    range_scan_compiled,
    ray_room_distance,
    ray_segment_distance,
    room_walls,
    scan_angles,
    scan_one,
)
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def _blocked(points: np.ndarray, scene, bodies) -> np.ndarray:
    W, D = scene.room
    out = (points[..., 0] < 0) | (points[..., 0] > W) | (points[..., 1] < 0) | (points[..., 1] > D)
    flat = points.reshape(-1, 2)
    hit = inside(flat, bodies).any(axis=1).reshape(points.shape[:-1])
    return out | hit


def march(poses: np.ndarray, scene, Z: int, r_max: float, fov: float, step: float = 2e-3) -> np.ndarray:
    """First blocked sample along each ray (marching at `step` m), refined by bisection."""
    ang = poses[:, 2:3] + scan_angles(Z, fov)
    u = np.stack([np.cos(ang), np.sin(ang)], -1)
    o = poses[:, None, :2]
    bodies = EllipseArrays.of(scene.obstacles, body=True)
    s = np.arange(0.0, r_max + step, step)
    pts = o[:, :, None, :] + s[None, None, :, None] * u[:, :, None, :]
    blocked = _blocked(pts, scene, bodies)
    first = np.where(blocked.any(-1), blocked.argmax(-1), -1)
    lo = np.where(first > 0, s[np.maximum(first - 1, 0)], 0.0)
    hi = np.where(first >= 0, s[np.maximum(first, 0)], r_max)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        b = _blocked(o + mid[..., None] * u, scene, bodies)
        hi = np.where(b, mid, hi)
        lo = np.where(b, lo, mid)
    return np.where(first >= 0, np.minimum(hi, r_max), r_max)


@pytest.mark.parametrize("fov_deg", [360.0, 120.0])
@pytest.mark.slow
def test_scan_matches_ray_marching(fov_deg):
    scene = load_scene(scene_path("cluttered_room")).scene
    rng = np.random.default_rng(3)
    W, D = scene.room
    poses = np.column_stack([rng.uniform(0.2, W - 0.2, 60), rng.uniform(0.2, D - 0.2, 60),
                             rng.uniform(-np.pi, np.pi, 60)])
    bodies = EllipseArrays.of(scene.obstacles, body=True)
    poses = poses[~inside(poses[:, :2], bodies).any(axis=1)][:40]
    Z, r_max = 16, 3.0
    got = range_scan(poses, scene, Z, r_max, np.deg2rad(fov_deg))
    ref = march(poses, scene, Z, r_max, np.deg2rad(fov_deg))
    assert got.shape == (len(poses), Z)
    assert np.max(np.abs(got - ref)) < 1e-6, np.max(np.abs(got - ref))
    assert np.any(got < r_max) and np.any(got == r_max)  # both hits and clipped lines occur
    if kernels.enabled():  # the compiled scan sees the same map
        compiled = range_scan_compiled(poses, scene, Z, r_max, np.deg2rad(fov_deg))
        assert np.max(np.abs(compiled - ref)) < 1e-6, np.max(np.abs(compiled - ref))


def test_scan_geometry_and_edge_cases():
    scene = load_scene(scene_path("single_ellipse")).scene
    body = scene.obstacles[0].body()
    # Straight at the body centre from 2 m to its left: distance 2 − body's extent along x.
    pose = np.array([[body.center[0] - 2.0, body.center[1], 0.0]])
    ang = scan_angles(8)
    assert ang[0] == 0.0 and np.allclose(np.diff(ang), 2 * np.pi / 8)
    d = range_scan(pose, scene, Z=8, r_max=5.0)
    ca, sa = np.cos(body.angle), np.sin(body.angle)
    extent = 1.0 / np.sqrt((ca / body.a) ** 2 + (sa / body.b) ** 2)  # radius of the body along +x
    assert d[0, 0] == pytest.approx(2.0 - extent, abs=1e-9)
    # Inside a body every line reads 0; r_max clips.
    assert np.all(range_scan(np.array([[*body.center, 0.3]]), scene, Z=8) == 0.0)
    assert np.all(range_scan(pose, scene, Z=8, r_max=0.1) <= 0.1)
    # Room walls: from the room's centre along +x the wall is W/2 away.
    W, D = scene.room
    t = ray_segment_distance(np.array([[W / 2, D / 2]]), np.array([[1.0, 0.0]]), room_walls(scene.room))
    assert np.min(t) == pytest.approx(W / 2)
    with pytest.raises(ValueError):
        scan_angles(0)


def test_room_box_formula_equals_wall_segments():
    rng = np.random.default_rng(5)
    room = (7.0, 4.0)
    o = np.column_stack([rng.uniform(0, 7, 500), rng.uniform(0, 4, 500)])
    a = rng.uniform(-np.pi, np.pi, 500)
    a[:4] = [0.0, np.pi / 2, np.pi, -np.pi / 2]  # axis-parallel rays
    u = np.column_stack([np.cos(a), np.sin(a)])
    seg = ray_segment_distance(o, u, room_walls(room)).min(axis=-1)
    assert np.allclose(ray_room_distance(o, u, room), seg, atol=1e-9)


@pytest.mark.parametrize("name", ["cluttered_room", "corridor", "paper_fig9", "single_ellipse", "two_ellipses_passage"])
def test_single_pose_scan_equals_batched(name):
    """scan_one (the live robot's fused pass) reads what the batched scanner reads, to 1e-12 m."""
    scene = load_scene(scene_path(name)).scene
    W, D = scene.room
    rng = np.random.default_rng(11)
    n = 150
    poses = np.column_stack([rng.uniform(0, W, n), rng.uniform(0, D, n), rng.uniform(-4, 4, n)])
    # Edge cases: on each wall and corner, axis-parallel headings (u = ±0 components), a body centre.
    poses[:8, 2] = [0.0, np.pi / 2, np.pi, -np.pi / 2, 0.0, -0.0, np.pi / 2, 2 * np.pi]
    poses[:8, :2] = [[0.0, D / 2], [W / 2, 0.0], [W, D / 2], [W / 2, D], [0.0, 0.0], [W, D], [W, 0.0], [0.0, D]]
    poses[8, :2] = scene.obstacles[0].center
    for Z, fov in [(200, 2 * np.pi), (16, 2 * np.pi), (7, np.deg2rad(120)), (1, 1.0)]:
        ref = range_scan_batched(poses, scene, Z, 3.0, fov)
        got = np.array([scan_one(*p, scene, Z, 3.0, fov) for p in poses])
        assert got.shape == ref.shape == (n, Z)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
        assert np.all(got[8] == 0.0)  # inside a body
        # Without the compiled scan (tests/learn/test_scan_compiled.py), range_scan of one pose
        # inside the room is scan_one; outside it is the batched path.
        with kernels.numpy_only():
            np.testing.assert_array_equal(range_scan(poses[20:21], scene, Z, 3.0, fov)[0], got[20])
    out = np.array([[-0.5, D / 2, 0.3]])
    with kernels.numpy_only():
        np.testing.assert_array_equal(range_scan(out, scene, 16), range_scan_batched(out, scene, 16))


def test_scan_one_without_obstacles_sees_the_walls():
    scene = load_scene(scene_path("single_ellipse")).scene
    from dataclasses import replace

    empty = replace(scene, obstacles=())
    W, D = empty.room
    d = scan_one(W / 4, D / 2, 0.0, empty, Z=4, r_max=100.0)
    np.testing.assert_allclose(d, [3 * W / 4, D / 2, W / 4, D / 2], rtol=0, atol=1e-12)
    # On the walls and corners, along the axes (u = ±0 components): the batched box formula's
    # arithmetic, so bit-identical.
    corners = [[0.0, D / 2], [W / 2, 0.0], [W, D / 2], [W / 2, D], [0.0, 0.0], [W, D], [W, 0.0], [0.0, D]]
    for h in (0.0, -0.0, np.pi / 2, np.pi, -np.pi / 2, 0.7):
        poses = np.array([[x, y, h] for x, y in corners])
        got = np.array([scan_one(*p, empty, 12, 100.0) for p in poses])
        np.testing.assert_array_equal(got, range_scan_batched(poses, empty, 12, 100.0))


def test_batched_scan_in_blocks_on_threads_is_bit_identical(monkeypatch):
    """Blocks of poses on 1, 2 or 3 threads: the same bits as one block (all poses in the room)."""
    from ispace_viz.core.backend import parallel
    from ispace_viz.learn import scan

    scene = load_scene(scene_path("cluttered_room")).scene
    W, D = scene.room
    rng = np.random.default_rng(4)
    poses = np.column_stack([rng.uniform(0, W, 700), rng.uniform(0, D, 700), rng.uniform(-4, 4, 700)])
    whole = scan._scan_block(poses, scene, 40, 3.0, 2 * np.pi)
    monkeypatch.setattr(scan, "SCAN_BLOCK_RAYS", 40 * 64)  # 11 blocks
    for n in (1, 2, 3):
        with parallel.threads(n):
            np.testing.assert_array_equal(range_scan_batched(poses, scene, 40, 3.0), whole)

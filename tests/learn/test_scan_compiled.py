"""The compiled range scan reads what the numpy scanner reads; its element functions are the numpy closed forms."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.geometry.ellipse import EllipseArrays, ray_ellipse_distance
from ispace_viz.learn import scan
from ispace_viz.learn.scan import (
    range_scan,
    range_scan_batched,
    range_scan_compiled,
    ray_room_distance,
    ray_segment_distance,
    room_walls,
    scan_one,
)
from ispace_viz.learn.scan_elements import box_exit, ellipse_first_hit, ellipse_origin, segment_hit
from ispace_viz.scene import load_scene
from tests.conftest import ROOT, SCENES

needs_numba = pytest.mark.skipif(not kernels.enabled(), reason="numba not installed (numpy path only)")

#: (Z, fov) cases: the benchmark's 200 beams, the learners' 16, a front sector, a single line.
CASES = [(200, 2 * np.pi), (16, 2 * np.pi), (7, np.deg2rad(120)), (1, 1.0)]


def _hard_poses(scene, n: int = 160, seed: int = 11) -> np.ndarray:
    """Random poses in and around the room, plus walls, corners, axis-parallel headings and every
    body's centre and boundary (inside or on a body: all zeros)."""
    rng = np.random.default_rng(seed)
    W, D = scene.room
    poses = np.column_stack([rng.uniform(-0.5, W + 0.5, n), rng.uniform(-0.5, D + 0.5, n), rng.uniform(-4, 4, n)])
    poses[:8, 2] = [0.0, np.pi / 2, np.pi, -np.pi / 2, 0.0, -0.0, np.pi / 2, 2 * np.pi]
    poses[:8, :2] = [[0.0, D / 2], [W / 2, 0.0], [W, D / 2], [W / 2, D], [0.0, 0.0], [W, D], [W, 0.0], [0.0, D]]
    extra = []
    for e in scene.obstacles:
        b = e.body()
        near = b.outline(2, scale=0.999)  # just inside the boundary
        on = b.outline(2)  # on it, to rounding
        extra += [[*b.center, 0.3], *([x, y, 1.1] for x, y in near), *([x, y, -2.0] for x, y in on)]
    return np.concatenate([poses, np.array(extra).reshape(-1, 3)])


@needs_numba
@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_compiled_scan_equals_numpy_on_every_scene(path):
    scene = load_scene(path).scene
    W, D = scene.room
    poses = _hard_poses(scene)
    in_room = (poses[:, 0] >= 0) & (poses[:, 0] <= W) & (poses[:, 1] >= 0) & (poses[:, 1] <= D)
    assert (~in_room).sum() > 10  # outside the room: the batched path's wall segments
    inner = 160 + 5 * np.arange(len(scene.obstacles))[:, None] + np.arange(3)  # centre and just inside
    for Z, fov in CASES:
        got = range_scan_compiled(poses, scene, Z, 3.0, fov)
        ref = np.concatenate([range_scan_batched(p[None], scene, Z, 3.0, fov) for p in poses])
        assert got.shape == ref.shape == (len(poses), Z)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
        # One pose inside the room: the live robot's numpy path, scan_one.
        one = np.array([scan_one(*p, scene, Z, 3.0, fov) for p in poses[in_room]])
        np.testing.assert_allclose(got[in_room], one, rtol=0, atol=1e-12)
        assert np.all(got[inner.ravel()] == 0.0)  # inside a body: every line reads 0
        assert np.all((got >= 0.0) & (got <= 3.0))
        if fov < 2 * np.pi and Z > 1:  # a sector: line 0 at heading − fov/2
            turned = np.array([[*poses[20, :2], poses[20, 2] - fov / 2]])
            assert range_scan_compiled(turned, scene, 1, 3.0, 2 * np.pi)[0, 0] == pytest.approx(got[20, 0], abs=1e-12)


@needs_numba
def test_compiled_scan_on_threads_is_bit_identical_and_r_max_clips():
    scene = load_scene(ROOT / "scenes" / "cluttered_room.toml").scene
    poses = _hard_poses(scene, n=900, seed=4)
    one = range_scan_compiled(poses[:1], scene, 40, 3.0)
    with parallel.threads(1):
        serial = range_scan_compiled(poses, scene, 40, 3.0)
    for n in (2, 3):
        with parallel.threads(n):
            np.testing.assert_array_equal(range_scan_compiled(poses, scene, 40, 3.0), serial)
    np.testing.assert_array_equal(one, serial[:1])
    short = range_scan_compiled(poses, scene, 40, 0.25)
    np.testing.assert_array_equal(short, np.minimum(serial, 0.25))
    np.testing.assert_array_equal(range_scan_compiled(poses, scene, 40, 100.0).min(axis=1) >= 0, True)


@needs_numba
def test_range_scan_dispatch_follows_the_kernels():
    """Once numba is loaded every range_scan is compiled; numpy_only() gives the numpy paths back."""
    scene = load_scene(ROOT / "scenes" / "paper_fig9.toml").scene
    pose = np.array([[1.0, 1.2, 0.4]])
    compiled = range_scan_compiled(pose, scene, 200)  # loads the kernel: small scans follow
    np.testing.assert_array_equal(range_scan(pose, scene, 200), compiled)
    with kernels.numpy_only():
        np.testing.assert_array_equal(range_scan(pose, scene, 200)[0], scan_one(*pose[0], scene, 200))
        with pytest.raises(RuntimeError, match="compiled scan is not available"):
            range_scan_compiled(pose, scene, 200)
        assert scan.warm_compiled(scene) is False


def test_element_functions_are_the_numpy_closed_forms():
    """Called from Python, each element function gives the numpy closed form's bits (signs of zero aside)."""
    rng = np.random.default_rng(8)
    n = 4000
    o = np.column_stack([rng.uniform(-1, 8, n), rng.uniform(-1, 5, n)])
    ang = rng.uniform(-np.pi, np.pi, n)
    ang[:8] = [0.0, np.pi / 2, np.pi, -np.pi / 2, 0.0, np.pi, np.pi / 2, -np.pi / 2]
    u = np.column_stack([np.cos(ang), np.sin(ang)])
    u[:8] = [[1, 0], [0, 1], [-1, 0], [0, -1], [1, -0.0], [-1, 0.0], [0.0, 1], [-0.0, -1]]
    scene = load_scene(ROOT / "scenes" / "cluttered_room.toml").scene
    bodies = EllipseArrays.of(scene.obstacles, body=True)
    o[8 : 8 + len(bodies)] = np.column_stack([bodies.cx, bodies.cy])  # at a body's centre
    ref = ray_ellipse_distance(o, u, bodies)
    for k in range(len(bodies)):
        e = (bodies.cx[k], bodies.cy[k], bodies.a[k], bodies.b[k], bodies.cos[k], bodies.sin[k])
        got = [ellipse_first_hit(*ellipse_origin(px, py, *e), ux, uy, *e[2:]) for (px, py), (ux, uy)
               in zip(o.tolist(), u.tolist(), strict=True)]
        np.testing.assert_array_equal(got, ref[:, k])
    assert np.isinf(ref).any() and (ref == 0).any() and np.isfinite(ref[ref > 0]).any()
    room = (7.0, 4.0)
    inside = np.column_stack([rng.uniform(0, 7, n), rng.uniform(0, 4, n)])
    inside[:4] = [[0.0, 2.0], [7.0, 1.0], [3.0, 0.0], [7.0, 4.0]]
    box = [box_exit(px, py, ux, uy, *room) for (px, py), (ux, uy) in zip(inside.tolist(), u.tolist(), strict=True)]
    np.testing.assert_array_equal(box, ray_room_distance(inside, u, room))
    walls = room_walls(room)
    seg = ray_segment_distance(o, u, walls)
    for s in range(4):
        (ax, ay), (bx, by) = walls[s]
        got = [segment_hit(px, py, ux, uy, ax, ay, bx - ax, by - ay) for (px, py), (ux, uy)
               in zip(o.tolist(), u.tolist(), strict=True)]
        np.testing.assert_array_equal(got, seg[:, s])
    assert math.isinf(segment_hit(1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 7.0, 0.0))  # parallel to the wall


def _in_subprocess(code: str, env: dict[str, str] | None = None) -> str:
    full = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""), **(env or {}))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180, cwd=ROOT, env=full)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip()


_LIVE_THEN_LARGE = """
import sys, numpy as np
from ispace_viz.scene import load_scene
from ispace_viz.learn import scan
from ispace_viz.app.draw import meshes
sc = load_scene('scenes/cluttered_room.toml').scene
one = scan.range_scan(np.array([[1.0, 3.4, 0.2]]), sc, 200)
meshes.scan_segments(1.0, 3.4, 0.2, sc)
before = 'numba' in sys.modules
from ispace_viz.core.backend import kernels
waits = kernels.enabled() and scan._compiled(200) is None  # numba loaded, the scan kernel not yet
many = np.column_stack([np.linspace(0.3, 6, 400), np.full(400, 3.4), np.zeros(400)])
scan.range_scan(many, sc, 200)
print(before, waits, 'numba' in sys.modules, scan._compiled(200) is not None,
      float(np.abs(scan.range_scan(np.array([[1.0, 3.4, 0.2]]), sc, 200) - one).max()))
"""


@pytest.mark.slow
def test_live_scans_stay_on_numpy_until_large_work_loads_numba():
    """A live robot's scan (200 or 16 lines) never imports numba, nor loads the scan kernel once
    numba is in; a learner's 80,000 rays do, and after that the live scan is the compiled one,
    reading the same to 1e-12 m."""
    before, waits, after, compiled, diff = _in_subprocess(_LIVE_THEN_LARGE).split()
    assert before == "False"
    if kernels.enabled():
        assert (waits, after, compiled) == ("True", "True", "True")
        assert float(diff) <= 1e-12
    off = _in_subprocess(_LIVE_THEN_LARGE, {"ISPACE_VIZ_KERNELS": "numpy"}).split()
    assert off[3] == "False" and float(off[4]) == 0.0  # disabled: the numpy paths throughout

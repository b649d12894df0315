"""The compiled kernels compute what their numpy references compute (bit-identical where stated)."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.backend import kernels
from ispace_viz.core.field.navigation import _zone_derivatives_numpy
from ispace_viz.core.geometry.eberly import NEWTON_STOP, _signed_distance_parts_numpy, two_closest_numpy
from ispace_viz.core.geometry.ellipse import EllipseArrays, inside
from ispace_viz.core.scalar.step import FastPathUnavailable, ScalarField
from ispace_viz.scene import load_scene
from tests.conftest import ROOT, SCENES

pytestmark = pytest.mark.skipif(not kernels.enabled(), reason="numba not installed (numpy path only)")


def _points(scene, n: int = 6000, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    W, D = scene.room
    parts = [np.stack([rng.uniform(-1, W + 1, n), rng.uniform(-1, D + 1, n)], -1)]
    for e in scene.obstacles:
        parts += [e.outline(64, scale=s) for s in (0.0, 0.5, 0.999, 1.0, 1.001, 1.3)]
        c, s = np.cos(e.angle), np.sin(e.angle)
        axis = np.linspace(-1.5 * e.a, 1.5 * e.a, 31)  # on the major axis (ly = ±0), through the foci
        parts.append(np.stack([e.center[0] + c * axis, e.center[1] + s * axis], -1))
    return np.concatenate(parts)


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_two_closest_kernel_is_bit_identical(path):
    scene = load_scene(path).scene
    if not scene.obstacles:
        pytest.skip("no zones")
    ells = EllipseArrays.of(scene.obstacles)
    pts = _points(scene)
    got = kernels.two_closest(pts, ells.cx, ells.cy, ells.a, ells.b, ells.cos, ells.sin, NEWTON_STOP)
    want = two_closest_numpy(pts, ells)
    for name, g, w in zip(("d1", "d2", "k1", "k2", "n1", "n2"), got, want, strict=True):
        np.testing.assert_array_equal(g, w, err_msg=name)


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_signed_distance_kernel_is_bit_identical(path):
    scene = load_scene(path).scene
    ells = EllipseArrays.of(scene.obstacles)
    pts = _points(scene, 2000)
    dx, dy = pts[:, 0:1] - ells.cx, pts[:, 1:2] - ells.cy
    lx, ly = ells.cos * dx + ells.sin * dy, ells.cos * dy - ells.sin * dx
    got = kernels.signed_distance_parts(lx, ly, ells.a, ells.b, NEWTON_STOP)
    want = _signed_distance_parts_numpy(lx, ly, ells.a, ells.b)
    for name, g, w in zip(("d", "nx", "ny"), got, want, strict=True):
        np.testing.assert_array_equal(g, w, err_msg=name)


def _close(got, want, what: str, tol: float = 1e-12) -> None:
    """|got − want| ≤ tol·max(1, |want|) where want is finite (the fast-path tests' criterion)."""
    ok = np.isfinite(want)
    assert np.isfinite(got[ok]).all(), what
    err = np.abs(got[ok] - want[ok]) / np.maximum(1.0, np.abs(want[ok]))
    assert err.max() <= tol, (what, err.max())


#: Scenes with security zones (a walkers-only scene has no static zone for the zone maths to check).
ZONED = [p for p in SCENES if load_scene(p).scene.obstacles]


@pytest.mark.parametrize("path", ZONED, ids=[p.stem for p in ZONED])
def test_zone_derivatives_kernel_equals_scalar_path_bits_and_numpy(path):
    """F, F', ζ, ζ − ζ_g of every zone at every point: bit for bit the robot's scalar fast path
    (Python complex arithmetic), and numpy's complex arithmetic to 1e-12."""
    scene = load_scene(path).scene
    field = scene.build_field()
    pts = _points(scene, 3000)
    z = (pts[:, 0] + 1j * pts[:, 1])[:, None]
    zp = field.zones
    got = kernels.zone_derivatives(z, zp.center, zp.rot, zp.c, zp.zeta_goal, zp.q)
    want = _zone_derivatives_numpy(z, zp)
    # Away from the branch cut (the focal segment, inside the zone) both pick the same root.
    w = zp.rot * (z - zp.center)
    off_cut = ~((np.abs(w.imag) < 1e-9) & (np.abs(w.real) <= zp.c))
    for name, g, r in zip(("F", "dF", "zeta", "u"), got, want, strict=True):
        _close(g[off_cut], r[off_cut], name)
    sf = ScalarField.of(field)
    checked = 0
    for i in range(0, len(pts), 13):
        for k in range(len(field.ellipses)):
            try:
                F, dF = sf.zone_derivatives(k, complex(z[i, 0]))
            except FastPathUnavailable:  # a focal point: the scalar path hands over to numpy
                continue
            assert F == got[0][i, k] and dF == got[1][i, k], (i, k)
            checked += 1
    assert checked > 0.9 * len(range(0, len(pts), 13)) * len(field.ellipses)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_field_with_kernels_equals_numpy_field(path):
    """The blended field (NavigationField.evaluate: the compiled field sample, one pass) over a grid
    and around every zone's boundary, with and without the compiled kernels.

    The switching data (distances, zones, normals, λ) is bit-identical; ρ and J agree to 1e-12.
    """
    scene = load_scene(path).scene
    field = scene.build_field()
    W, D = scene.room
    X, Y = np.meshgrid(np.linspace(0, W, 90), np.linspace(0, D, 90))
    pts = [np.stack([X.ravel(), Y.ravel()], -1)]
    for e in scene.obstacles:  # inside, on and just outside every boundary
        c = np.array(e.center)
        pts += [c + s * (e.outline(40, scale=1.0) - c) for s in (0.5, 0.999, 1.0 + 1e-9, 1.02, 1.3)]
    pts = np.concatenate(pts)
    kernels.enabled()
    fast = field.evaluate(pts)
    assert kernels._import_field in kernels._loaded  # the one-pass compiled field served this evaluation
    with kernels.numpy_only():
        ref = field.evaluate(pts)
    for f in ("d1", "d2", "k1", "k2", "lam", "inside", "normal1", "normal2"):
        np.testing.assert_array_equal(getattr(fast, f), getattr(ref, f), err_msg=f)
    _close(fast.rho, ref.rho, "rho")
    _close(fast.jac, ref.jac, "jac")
    assert not inside(pts[~ref.inside], EllipseArrays.of(scene.obstacles)).any()


@pytest.mark.slow
def test_interactive_work_never_imports_numba():
    """The sandbox's layers (arrows, equidistant line, streamlines) and the live robot's step run
    without importing numba (start-up time and memory)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = (
        "import sys; from ispace_viz.scene import load_scene; from ispace_viz.core.run.sim import Simulation\n"
        "from ispace_viz.app.draw import layers\n"
        "sc = load_scene('scenes/cluttered_room.toml').scene; f = sc.build_field()\n"
        "layers.compute_arrow_segments(f, sc.room, 50); layers.equidistant_line_segments(f, sc.room)\n"
        "layers.compute_streamline_segments(f, sc.room); Simulation(sc).step(200)\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT,
                         env=env)
    assert out.stdout.strip() == "False", out.stderr
    assert kernels.MIN_POINTS > 121 * 121

"""The scalar fast path computes exactly what the vectorized kernel computes (one source of truth)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ispace_viz.core.control.robot import tricycle_step, wrap
from ispace_viz.core.run.sim import Simulation, control_step
from ispace_viz.core.scalar.step import (
    FastPathUnavailable,
    ScalarController,
    ScalarField,
    end_code_scalar,
    tricycle_step_scalar,
    wrap_scalar,
)
from ispace_viz.scene import load_scene
from tests.conftest import SCENES


def _poses(scene, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Random poses over the room plus poses near every zone boundary (band, inside, outside)."""
    rng = np.random.default_rng(seed)
    W, D = scene.room
    x = list(rng.uniform(0, W, n))
    y = list(rng.uniform(0, D, n))
    for e in scene.obstacles:
        pts = e.outline(24, scale=1.0)
        c = np.array(e.center)
        for s in (0.6, 0.97, 1.0 + 1e-6, 1.03, 1.4):
            p = c + s * (pts - c)
            x += list(p[:, 0])
            y += list(p[:, 1])
    # around every zone's saddle and along the walls' margin lines (the guards' regions, SPEC §9)
    for sx, sy in scene.build_field().saddles():
        for r in (0.4, 0.08):
            x += list(sx + rng.uniform(-r, r, 30))
            y += list(sy + rng.uniform(-r, r, 30))
    m = scene.walls.margin
    for _ in range(2):
        x += list(rng.uniform(m - 0.05, m + 0.4, 20)) + list(W - rng.uniform(m - 0.05, m + 0.4, 20))
        y += list(rng.uniform(0, D, 40))
        x += list(rng.uniform(0, W, 40))
        y += list(rng.uniform(m - 0.05, m + 0.4, 20)) + list(D - rng.uniform(m - 0.05, m + 0.4, 20))
    x, y = np.array(x), np.array(y)
    phi = rng.uniform(-np.pi, np.pi, x.size)
    beta = rng.choice([-1.0, 0.0, 1.0], x.size)
    return x, y, phi, beta


def _close(a, b, what: str, tol: float = 1e-12) -> None:
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_inf = np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b))
    with np.errstate(invalid="ignore"):
        err = np.where(both_inf, 0.0, np.abs(a - b) / np.maximum(1.0, np.abs(b)))
    assert np.all(err <= tol), f"{what}: worst relative error {err.max():.3g} at {np.argmax(err)}"


@pytest.mark.parametrize("walls,guard", [(True, True), (True, False), (False, True), (False, False)],
                         ids=["walls-guard", "walls-plain", "open-guard", "open-plain"])
@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_scalar_step_equals_control_step(path, walls, guard):
    from dataclasses import replace

    from ispace_viz.core.control.guard import escape_frame, saddle_escape
    from ispace_viz.core.world import WallConfig

    scene = load_scene(path).scene
    scene = replace(scene, walls=WallConfig(enabled=walls), controller=replace(scene.controller, guard=guard))
    for law in ("saturated", "paper"):
        sc = replace(scene, controller=replace(scene.controller, law=law))
        field = sc.build_field()
        x, y, phi, beta = _poses(sc, 400, seed=len(path.stem))
        sf, ctl = ScalarField.of(field), ScalarController.of(sc)
        got, keep = [], []
        for args in zip(x, y, phi, beta, strict=True):
            try:
                got.append(ctl.control_step(sf, *map(float, args)))
                keep.append(True)
            except FastPathUnavailable:  # a zone centre or focal point: Simulation falls back to control_step
                keep.append(False)
        keep = np.array(keep)
        assert keep.mean() > 0.99
        ref = control_step(sc, field, x[keep], y[keep], phi[keep], beta[keep])
        s = ref.sample
        _close([g.sigma for g in got], ref.sigma, "sigma")
        _close([g.theta for g in got], ref.theta, "theta")
        _close([g.v for g in got], ref.v, "v")
        _close([g.beta for g in got], ref.beta, "beta", 0.0)
        _close([g.S for g in got], ref.S, "S")
        _close([g.phi_rho for g in got], ref.phi_rho, "phi_rho")
        _close([(g.sample.rho_x, g.sample.rho_y) for g in got], s.rho, "rho")
        _close([((g.sample.j00, g.sample.j01), (g.sample.j10, g.sample.j11)) for g in got], s.jac, "J")
        _close([g.sample.lam for g in got], s.lam, "lambda")
        _close([g.sample.d1 for g in got], s.d1, "d1")
        _close([g.sample.d2 for g in got], s.d2, "d2")
        _close([(g.sample.n1x, g.sample.n1y) for g in got], s.normal1, "normal1")
        if s.normal2 is None:  # no boundary at all (a walkers-only scene on the open plane): no second one
            assert all(g.sample.k2 == -1 for g in got)
        else:
            _close([(g.sample.n2x, g.sample.n2y) for g in got], s.normal2, "normal2")
        assert [g.sample.k1 for g in got] == list(s.k1)
        assert [g.sample.k2 for g in got] == list(s.k2)
        assert [g.sample.inside for g in got] == list(s.inside)
        # The poses exercise every branch: blend band, inside a zone, both directions.
        if sc.obstacles:
            assert any(g.sample.inside for g in got)
        elif not walls:
            assert not any(g.sample.inside for g in got)
        if len(sc.obstacles) >= 2 and field.boundary_layer > 0:
            assert any(0 < g.sample.lam < 1 for g in got)
        assert {g.beta for g in got} == {-1.0, 1.0}
        if guard and (sc.obstacles or walls):  # the poses exercise the saddle escape and the barrier too
            pts = np.stack([x[keep], y[keep]], -1)
            _, _, mu = saddle_escape(s.rho, s.jac, pts, field.goal, *escape_frame(s, field.saddle_points), 0.3)
            if sc.obstacles:  # only the zones have stagnation points (a wall's field is the goal's sink)
                assert np.count_nonzero(mu > 0) >= 3
            else:
                assert not np.any(mu > 0)
            assert np.count_nonzero(np.abs(ref.theta) == np.pi / 2) >= 5


def test_scalar_kinematics_and_wrap_equal_vectorized():
    rng = np.random.default_rng(3)
    x, y, phi = rng.uniform(-5, 5, (3, 500))
    v = rng.uniform(-0.6, 0.6, 500)
    theta = np.concatenate([rng.uniform(-np.pi / 2, np.pi / 2, 450), np.zeros(50)])
    ref = tricycle_step(x, y, phi, v, theta, 0.5, 0.01)
    got = np.array([tricycle_step_scalar(*a, 0.5, 0.01) for a in zip(x, y, phi, v, theta, strict=True)])
    _close(got, np.stack(ref, -1), "tricycle arc")
    angles = np.concatenate([rng.uniform(-20, 20, 500), [np.pi, -np.pi, 3 * np.pi, 0.0]])
    _close([wrap_scalar(a) for a in angles], wrap(angles), "wrap")
    assert all(-math.pi < wrap_scalar(a) <= math.pi for a in angles)


def test_wrap_scalar_is_bitwise_the_vectorized_wrap_at_its_branch_edges():
    """wrap_scalar writes Python's floored remainder out for |angle + π| < 4π: the same bits as
    numpy's wrap at every edge of those branches (one ulp either side), at −0.0, far out and at inf/NaN."""
    edges = []
    for k in (-6, -4, -2, -1, 0, 1, 2, 3, 4, 6):
        base = k * math.pi - math.pi  # angle + π = kπ
        for ulps in range(-3, 4):
            a = base
            for _ in range(abs(ulps)):
                a = math.nextafter(a, math.inf if ulps > 0 else -math.inf)
            edges.append(a)
    edges += [0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 123456.789, -98765.4321, math.inf, -math.inf, math.nan]
    angles = np.array(edges)
    got = np.array([wrap_scalar(float(a)) for a in angles])
    with np.errstate(invalid="ignore"):  # inf and NaN wrap to NaN
        ref = wrap(angles)
    assert np.array_equal(got.view(np.int64)[np.isfinite(ref)], ref.view(np.int64)[np.isfinite(ref)])
    assert np.array_equal(np.isnan(got), np.isnan(ref))


def test_simulation_last_matches_kernel_at_recorded_pose():
    """`Simulation.last` (built from the fast path) is what control_step gives at that pose."""
    scene = load_scene(SCENES[0]).scene
    sim = Simulation(scene)
    sim.step(5)
    traj = sim.trajectory()
    res = control_step(scene, sim.field, traj.x[4:5], traj.y[4:5], traj.phi[4:5], traj.beta[3:4])
    _close(sim.last.theta, res.theta, "theta")
    _close(sim.last.sample.jac, res.sample.jac, "J")
    assert sim.last.sample.rho.shape == (1, 2) and sim.last.theta.shape == (1,)


def test_exact_zone_centre_falls_back_to_the_kernel():
    """At the exact centre of a circular zone the scalar path divides by zero: the step falls back."""
    from dataclasses import replace

    import pytest

    from ispace_viz.core.scalar.step import FastPathUnavailable
    from tests.conftest import scene_path

    scene = load_scene(scene_path("circle_equivalent_point")).scene
    cx, cy = scene.obstacles[0].center
    scene = replace(scene, robot=replace(scene.robot, start=(cx, cy), heading=0.3))
    field = scene.build_field()
    sf, ctl = ScalarField.of(field), ScalarController.of(scene)
    with pytest.raises(FastPathUnavailable):
        ctl.control_step(sf, cx, cy, 0.3, 0.0)
    sim = Simulation(scene, field)
    assert sim.step(1) == 1
    ref = control_step(scene, field, np.array([cx]), np.array([cy]), np.array([0.3]), np.zeros(1))
    _close(sim.last.theta, ref.theta, "theta")
    _close(sim.last.sample.rho, ref.sample.rho, "rho")
    assert sim.last.sample.inside[0] and np.all(np.isfinite(sim.last.sample.rho))
    # Inside the zone ρ is the outward normal and the clearance is −R (the centre is R deep).
    assert sim.last.sample.d1[0] == pytest.approx(-scene.obstacles[0].a)
    traj = sim.trajectory()
    assert traj.clearance[0] == pytest.approx(-scene.obstacles[0].a)


def test_end_code_scalar_equals_end_code():
    """The run rules' twins: goal before left_room before timeout, on the boundaries too."""
    from ispace_viz.core.rules import GOAL, LEFT_ROOM, RUNNING, TIMEOUT, EpisodeRules, end_code

    scene = load_scene(SCENES[0]).scene
    rules = EpisodeRules.of(scene)
    rng = np.random.default_rng(5)
    W, D = scene.room
    gx, gy = scene.goal
    tol = scene.goal_tolerance
    x = np.concatenate([rng.uniform(-0.5, W + 0.5, 400), [0.0, W, gx + tol, gx, -1e-12, W + 1e-12]])
    y = np.concatenate([rng.uniform(-0.5, D + 0.5, 400), [0.0, D, gy, gy + tol * 0.999, 1.0, 1.0]])
    ang = rng.uniform(0, 2 * np.pi, 60)
    x = np.concatenate([x, gx + 0.8 * tol * np.cos(ang)])
    y = np.concatenate([y, gy + 0.8 * tol * np.sin(ang)])
    for t in (0.5, rules.t_end - 1e-12, rules.t_end, scene.sim.duration):
        ref = end_code(rules, x, y, t)
        got = [end_code_scalar(rules, float(a), float(b), t) for a, b in zip(x, y, strict=True)]
        assert got == ref.tolist()
        assert {GOAL, LEFT_ROOM} <= set(got)
        assert (TIMEOUT in got) == (t >= rules.t_end) and (RUNNING in got) == (t < rules.t_end)


@pytest.mark.parametrize("name", ["cluttered_room", "circle_equivalent_point"])
def test_zone_twins_equal_their_vectorized_functions(name):
    """ScalarField.signed_distance / zone_derivatives / evaluate, one to one against the kernel."""
    from ispace_viz.core.field.navigation import _zone_derivatives
    from ispace_viz.core.geometry.ellipse import signed_distances
    from tests.conftest import scene_path

    scene = load_scene(scene_path(name)).scene
    field = scene.build_field()
    sf = ScalarField.of(field)
    x, y, _, _ = _poses(scene, 200, seed=9)
    pts = np.stack([x, y], -1)
    d, n = signed_distances(pts, field.arrays)
    F, dF, _, _ = _zone_derivatives((x + 1j * y)[:, None], field.zones)
    for k in range(len(field.ellipses)):
        got = np.array([sf.signed_distance(k, float(a), float(b)) for a, b in pts])
        _close(got[:, 0], d[:, k], "signed distance")
        _close(got[:, 1:], n[:, k], "normal")
        inside = d[:, k] < 0  # the zone's own field is not used inside it
        fz = np.array([sf.zone_derivatives(k, complex(a, b)) for a, b in pts[~inside]])
        _close(fz[:, 0].real, F[~inside, k].real, "F")
        _close(fz[:, 1].imag, dF[~inside, k].imag, "F'")
    ref = field.evaluate(pts)
    got, keep = [], []
    for a, b in pts:
        try:
            got.append(sf.evaluate(float(a), float(b)))
            keep.append(True)
        except FastPathUnavailable:
            keep.append(False)
    keep = np.array(keep)
    _close([(g.rho_x, g.rho_y) for g in got], ref.rho[keep], "rho")
    _close([g.d1 for g in got], ref.d1[keep], "d1")
    assert [g.k1 for g in got] == list(ref.k1[keep])


@pytest.mark.parametrize("name", ["cluttered_room", "two_ellipses_passage", "paper_fig9"])
def test_scalar_field_at_junctions_and_walls_equals_the_kernel(name, monkeypatch):
    """Points where three or more boundaries (zones and walls) lie within δ of each other (the
    junction blend) and along the walls, with a wide δ: the scalar field equals the vectorized one,
    although Eberly's iteration runs only for the zones the distance bounds cannot rule out."""
    from dataclasses import replace

    import ispace_viz.core.scalar.field as fast_field
    from ispace_viz.core.world import WallConfig
    from tests.conftest import scene_path

    scene = load_scene(scene_path(name)).scene
    scene = replace(scene, walls=WallConfig(enabled=True), field=replace(scene.field, boundary_layer=1.0))
    field = scene.build_field()
    delta, K = field.boundary_layer, len(field.ellipses)
    W, D = scene.room
    X, Y = np.meshgrid(np.linspace(0.01, W - 0.01, 160), np.linspace(0.01, D - 0.01, 160))
    grid = np.stack([X.ravel(), Y.ravel()], -1)
    d = np.sort(field.boundary_distances(grid), axis=1)
    junction = (d[:, 1] - d[:, 0] < delta) & (d[:, 2] - d[:, 1] < delta)
    rng = np.random.default_rng(1)
    near_wall = np.flatnonzero(np.min(field.walls.distances(grid), axis=1) < 0.4)
    pts = np.concatenate([grid[rng.permutation(np.flatnonzero(junction))[:500]], grid[rng.choice(near_wall, 300)],
                          grid[rng.choice(len(grid), 300)]])
    calls = []
    distance = fast_field.zone_distance
    monkeypatch.setattr(fast_field, "zone_distance", lambda *a: calls.append(1) or distance(*a))
    sf = ScalarField.of(field)
    n_junction = min(500, int(junction.sum()))
    got = [sf.evaluate(float(a), float(b)) for a, b in pts[:n_junction]]
    calls.clear()  # count the zone measurements of the points off the junctions
    got += [sf.evaluate(float(a), float(b)) for a, b in pts[n_junction:]]
    ref = field.evaluate(pts)
    _close([(g.rho_x, g.rho_y) for g in got], ref.rho, "rho")
    _close([((g.j00, g.j01), (g.j10, g.j11)) for g in got], ref.jac, "J")
    _close([g.lam for g in got], ref.lam, "lambda")
    _close([g.d1 for g in got], ref.d1, "d1")
    _close([g.d2 for g in got], ref.d2, "d2")
    _close([(g.n1x, g.n1y) for g in got], ref.normal1, "normal1")
    _close([(g.n2x, g.n2y) for g in got], ref.normal2, "normal2")
    assert [g.k1 for g in got] == list(ref.k1) and [g.k2 for g in got] == list(ref.k2)
    assert junction.sum() >= 100 and np.count_nonzero((ref.lam > 0) & (ref.lam < 1)) >= 300
    assert len(calls) < 0.8 * K * (len(pts) - n_junction)  # the bounds skipped zones (the result is the same)

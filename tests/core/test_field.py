"""Harmonic fields of elliptical zones (SPEC §2–4): analytic derivatives, harmonicity, the
equivalent point placement (saddle on the boundary, no inflow), streamlines, blending."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ispace_viz.core.field.navigation import build_field, streamlines
from ispace_viz.core.field.zones import rho_and_jacobian, zone_field
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distance, to_local
from ispace_viz.scene import load_scene
from tests.conftest import scene_path

# (ellipse, goal): major-axis goal, minor-axis goal, rotated, slender with a close goal, circle.
GEOMETRIES = {
    "major_axis": (SecurityEllipse.make((0.0, 0.0), (3.0, 1.0)), (6.0, 0.3)),
    "minor_axis": (SecurityEllipse.make((0.0, 0.0), (3.0, 1.0)), (0.4, 5.0)),
    "rotated": (SecurityEllipse.make((5.0, 4.0), (2.0, 0.8), np.deg2rad(40)), (9.0, 7.5)),
    "slender": (SecurityEllipse.make((0.0, 0.0), (4.0, 0.3), 0.3), (0.5, 1.2)),
    "circle": (SecurityEllipse.make((1.0, 1.0), (1.2, 1.2)), (5.0, 2.0)),
}


def outside_points(e, goal, n=600, seed=0):
    rng = np.random.default_rng(seed)
    c = np.array(e.center)
    pts = c + rng.uniform(-2.5 * e.a, 2.5 * e.a, (n, 2))
    d, _ = signed_distance(pts, e)
    far_goal = np.hypot(*(pts - goal).T) > 0.2
    return pts[(d > 0.05) & far_goal]


@pytest.mark.parametrize("name", GEOMETRIES)
def test_rho_and_jacobian_match_finite_differences(name):
    e, goal = GEOMETRIES[name]
    f = build_field([e], goal)
    p = outside_points(e, goal)
    s = f.evaluate(p)
    h = 1e-6
    dpsi = np.stack([(f.potential(0, p + d) - f.potential(0, p - d)) / (2 * h) for d in ([h, 0], [0, h])], -1)
    assert np.max(np.abs(s.rho + dpsi) / (1 + np.abs(dpsi))) < 1e-6
    h = 1e-5
    cols = [(f.evaluate(p + d).rho - f.evaluate(p - d).rho) / (2 * h) for d in ([h, 0], [0, h])]
    jac_fd = np.stack(cols, -1)
    assert np.max(np.abs(s.jac - jac_fd) / (1 + np.abs(jac_fd))) < 1e-5


@pytest.mark.parametrize("name", GEOMETRIES)
def test_potential_is_harmonic_outside(name):
    e, goal = GEOMETRIES[name]
    f = build_field([e], goal)
    p = outside_points(e, goal, seed=1)
    h = 1e-3
    psi = lambda q: f.potential(0, q)  # noqa: E731
    c = psi(p)
    dxx = (psi(p + [h, 0]) - 2 * c + psi(p - [h, 0])) / h**2
    dyy = (psi(p + [0, h]) - 2 * c + psi(p - [0, h])) / h**2
    # the Laplacian vanishes up to FD noise, while each second derivative alone does not
    assert np.median(np.abs(dxx + dyy)) < 1e-3 * np.median(np.abs(dxx))
    assert np.max(np.abs(dxx + dyy)) < 1e-3 * np.max(np.abs(dxx)) + 1e-4


def test_affine_shortcut_would_not_be_harmonic():
    """SPEC §3: Ψ_circle(x/a, y/b) is not harmonic for a ≠ b — the reason for the Joukowski map."""
    a, b = 3.0, 1.0
    circle = build_field([SecurityEllipse.make((0.0, 0.0), (1.0, 1.0))], (2.0, 0.5))
    p = np.array([[1.5, 1.7], [-2.0, 1.4], [4.0, -0.8]])
    psi = lambda q: circle.potential(0, q / [a, b])  # noqa: E731
    h = 1e-3
    c = psi(p)
    dxx = (psi(p + [h, 0]) - 2 * c + psi(p - [h, 0])) / h**2
    dyy = (psi(p + [0, h]) - 2 * c + psi(p - [0, h])) / h**2
    assert np.all(np.abs(dxx + dyy) > 0.1 * np.abs(dxx))


@pytest.mark.parametrize("name", GEOMETRIES)
def test_saddle_on_the_boundary_behind_the_obstacle(name):
    e, goal = GEOMETRIES[name]
    f = build_field([e], goal)
    (sx, sy), = f.saddles()
    d, _ = signed_distance(np.array([[sx, sy]]), e)
    assert abs(d[0]) < 1e-9
    rho, _ = f.single_zone(0, np.array([[sx, sy]]))
    assert np.linalg.norm(rho) < 1e-9
    to_goal = np.subtract(goal, e.center)
    assert np.dot(np.subtract((sx, sy), e.center), to_goal) < 0


@pytest.mark.parametrize("name", GEOMETRIES)
def test_no_gradient_line_enters_at_the_boundary(name):
    """ρ·n ≥ 0 on the whole ellipse with equivalent point placement; a 5% smaller q lets lines in."""
    e, goal = GEOMETRIES[name]
    ring = e.outline(4000)
    _, n = signed_distance(ring, e)
    f = build_field([e], goal)
    rho, _ = f.single_zone(0, ring)
    flux = np.sum(rho * n, axis=1)
    assert flux.min() > -1e-9 * np.abs(flux).max()
    zp = dataclasses.replace(f.zones, q=0.95 * f.zones.q)  # the field itself never takes such a q
    Fw, dFw, _ = zone_field(ring[:, 0] + 1j * ring[:, 1], zp)
    rho_w, _ = rho_and_jacobian(Fw, dFw)
    assert np.sum(rho_w * n, axis=1).min() < -1e-4
    # a manual q below the equivalent-point value is raised to it (the inflow above never reaches a robot)
    assert build_field([e], goal, q=0.95 * f.q[0]).q == f.q


def test_circle_reproduces_the_point_source_formula():
    e, goal = GEOMETRIES["circle"]
    o, g = np.array(e.center), np.array(goal)
    R, ecc = e.a, np.linalg.norm(g - o)
    f = build_field([e], goal)
    assert f.q[0] == pytest.approx(R / (R + ecc), rel=1e-12)
    assert np.allclose(f.saddles()[0], o + (R / ecc) * (o - g), atol=1e-12)
    p = outside_points(e, goal, seed=3)
    q = f.q[0]
    expected = -(p - g) / np.sum((p - g) ** 2, 1)[:, None] + q * (p - o) / np.sum((p - o) ** 2, 1)[:, None]
    assert np.allclose(f.evaluate(p).rho, expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", ["circle", "rotated", "slender", "minor_axis"])
def test_streamlines_reach_the_goal_and_never_enter(name):
    e, goal = GEOMETRIES[name]
    f = build_field([e], goal)
    ang = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    radius = 2.2 * e.a
    seeds = np.array(e.center) + radius * np.stack([np.cos(ang), np.sin(ang)], -1)
    seeds = seeds[np.hypot(*(seeds - goal).T) > 0.3]
    paths, lengths, reached = streamlines(f, seeds, step_m=0.02, max_steps=4000, goal_radius_m=0.05)
    assert reached.all()
    loc = to_local(paths.reshape(-1, 2), e.center, e.angle)
    r2 = (loc[:, 0] / e.a) ** 2 + (loc[:, 1] / e.b) ** 2
    assert r2.min() > 1.0


def test_blended_jacobian_matches_finite_differences_in_the_boundary_layer():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    f = sc.build_field()
    rng = np.random.default_rng(5)
    p = rng.uniform([2.5, 2.5], [6.0, 4.5], (4000, 2))
    s = f.evaluate(p)
    band = (s.lam > 0.05) & (s.lam < 0.45) & ~s.inside
    p = p[band][:200]
    assert len(p) > 50
    s = f.evaluate(p)
    h = 1e-6
    jac_fd = np.stack([(f.evaluate(p + d).rho - f.evaluate(p - d).rho) / (2 * h) for d in ([h, 0], [0, h])], -1)
    assert np.max(np.abs(s.jac - jac_fd) / (1 + np.abs(jac_fd))) < 1e-5


@pytest.mark.slow
def test_blend_is_continuous_across_the_equidistant_line():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    f = sc.build_field()
    xs = np.linspace(2.8, 5.5, 300)
    ys = np.linspace(2.6, 4.3, 4000)
    X, Y = np.meshgrid(xs, ys)
    s = f.evaluate(np.stack([X.ravel(), Y.ravel()], -1))
    clear = (s.d1 > 0.05).reshape(len(ys), len(xs))
    pair = clear[1:] & clear[:-1]
    assert (s.lam > 0.4).any()  # the line is crossed inside the sampled window

    def max_jump(sample):
        rho = sample.rho.reshape(len(ys), len(xs), 2)
        return np.max(np.linalg.norm(np.diff(rho, axis=0), axis=-1)[pair])

    jump = max_jump(s)
    assert jump < 2e-3  # smooth in y at a 0.4 mm spacing: no switching discontinuity
    hard_jump = max_jump(build_field(sc.obstacles, sc.goal, None, 0.0).evaluate(np.stack([X.ravel(), Y.ravel()], -1)))
    assert hard_jump > 10 * jump  # δ = 0 switches abruptly on the line (paper Fig 8a)


def test_boundary_layer_clamped_below_the_gap_and_no_entry_kept():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    f = build_field(sc.obstacles, sc.goal, None, 5.0)
    assert f.clamped and f.boundary_layer == pytest.approx(0.95 * f.min_gap)
    for k, e in enumerate(sc.obstacles):
        ring = e.outline(2000)
        s = f.evaluate(ring * 1.0)
        assert np.all(s.k1 == k) and np.all(s.lam == 0)  # each boundary sees only its own field
        _, n = signed_distance(ring, e)
        flux = np.sum(s.rho * n, axis=1)
        assert flux.min() > -1e-9


def test_inside_a_zone_gives_a_finite_outward_push():
    e, goal = GEOMETRIES["rotated"]
    f = build_field([e], goal, boundary_layer=0.3)
    p = np.array(e.center) + np.array([[0.0, 0.0], [0.3, 0.1], [-0.5, 0.2]])
    s = f.evaluate(p)
    assert s.inside.all() and np.all(s.d1 < 0)
    assert np.all(np.isfinite(s.rho)) and np.allclose(np.linalg.norm(s.rho, axis=1), 1.0)
    _, n = signed_distance(p, e)
    assert np.allclose(s.rho, n)


def test_q_auto_per_zone_and_manual_q():
    sc = load_scene(scene_path("cluttered_room")).scene
    f = sc.build_field()
    assert len(f.q) == len(sc.obstacles) and all(0 < q < 1 for q in f.q)
    assert len(set(np.round(f.q, 6))) > 1
    manual = build_field(sc.obstacles, sc.goal, q=0.2)  # the open plane: only zone–zone gaps bound q above
    capped = build_field(sc.obstacles, sc.goal, q=0.99).q
    assert manual.q == tuple(min(max(0.2, q), cap) for q, cap in zip(f.q, capped, strict=True)) and 0.2 in manual.q
    assert len(EllipseArrays.of(sc.obstacles)) == len(sc.obstacles)


def triple_junction_scene(walls: bool = True):
    """paper_fig9 with its third zone moved so that three zones meet (a layout that stalled the
    two-closest blend: its partner zone switched inside the boundary layer where d₂ = d₃).
    With walls, zone 2, zone 1 and the right and top walls also meet near (8.0, 6.0): four
    boundaries within δ."""
    from dataclasses import replace

    from ispace_viz.core.world import WallConfig

    sc = load_scene(scene_path("paper_fig9")).scene
    obs = list(sc.obstacles)
    obs[2] = SecurityEllipse.make((5.6, 6.7), (0.8, 0.5), 0.0)
    return replace(sc, obstacles=tuple(obs), walls=WallConfig(enabled=walls))


@pytest.mark.parametrize("walls", [True, False], ids=["walls", "open_plane"])
def test_three_zone_blend_is_continuous_with_exact_jacobian(walls):
    sc = triple_junction_scene(walls)
    f = sc.build_field()
    xs = np.linspace(0.5, 9.5, 500)
    ys = np.linspace(0.5, 7.5, 400)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X.ravel(), Y.ravel()], -1)
    s = f.evaluate(pts)
    d_all = f.boundary_distances(pts)
    d_sorted = np.sort(d_all, axis=1)
    triple = (d_sorted[:, 2] - d_sorted[:, 1] < f.boundary_layer) & (d_sorted[:, 1] - d_sorted[:, 0] < f.boundary_layer)
    assert triple.sum() > 20  # the grid crosses the junction region
    rho = s.rho.reshape(len(ys), len(xs), 2)
    jnorm = np.linalg.norm(s.jac, axis=(1, 2)).reshape(len(ys), len(xs))
    far_goal = np.hypot(X - sc.goal[0], Y - sc.goal[1]) > 0.5
    clear = (s.d1 > 0.02).reshape(len(ys), len(xs)) & far_goal
    for axis, h_grid in ((0, ys[1] - ys[0]), (1, xs[1] - xs[0])):
        jump = np.linalg.norm(np.diff(rho, axis=axis), axis=-1)
        lip = np.maximum(jnorm[1:], jnorm[:-1]) if axis == 0 else np.maximum(jnorm[:, 1:], jnorm[:, :-1])
        ok = clear[1:] & clear[:-1] if axis == 0 else clear[:, 1:] & clear[:, :-1]
        # continuous: every step between neighbours is bounded by |J| × spacing (no switching jump)
        assert np.all((jump <= 2.0 * h_grid * lip + 1e-4)[ok])
    p = pts[triple & (s.d1 > 0.02)][:150]
    h = 1e-6
    sample = f.evaluate(p)
    jac_fd = np.stack([(f.evaluate(p + d).rho - f.evaluate(p - d).rho) / (2 * h) for d in ([h, 0], [0, h])], -1)
    assert np.max(np.abs(sample.jac - jac_fd) / (1 + np.abs(jac_fd))) < 1e-5
    # away from the junction it is exactly the two-zone blend of SPEC §4
    two = ~triple
    lam_two = np.clip(0.5 + (3 * ((d_sorted[:, 0] - d_sorted[:, 1]) / f.boundary_layer).clip(-1, 1)
                             - ((d_sorted[:, 0] - d_sorted[:, 1]) / f.boundary_layer).clip(-1, 1) ** 3) / 4, 0, 1)
    assert np.allclose(s.lam[two & ~s.inside], lam_two[two & ~s.inside], atol=1e-12)


@pytest.mark.parametrize("walls", [True, False], ids=["walls", "open_plane"])
@pytest.mark.slow
def test_robots_cross_a_triple_junction_without_stalling(walls):
    from ispace_viz.core.run.batch import rollout

    sc = triple_junction_scene(walls)
    f = sc.build_field()
    rng = np.random.default_rng(0)
    starts = []
    while len(starts) < 20:
        x, y = rng.uniform(0.5, 9.5), rng.uniform(0.5, 7.5)
        if f.evaluate(np.array([[x, y]])).d1[0] > 0.3 and np.hypot(x - sc.goal[0], y - sc.goal[1]) > 2:
            starts.append((x, y, rng.uniform(-np.pi, np.pi)))
    res = rollout(sc, np.array(starts), f)
    assert res.reached.all(), np.array(starts)[~res.reached]

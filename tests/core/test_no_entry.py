"""No entry, no exit, no stall from every start (issue 16; SPEC §8–9), each cause covered.

Causes: (1) the field knew no walls — robots and gradient lines left the room; (2) |θ| > π/2
drove the robot against its chosen direction β into a zone; (3) a start on a zone's saddle
axis drove into the saddle and stalled there. The full-size measurement is
scripts/no_entry_study.py (README); these sweeps are sized for CI.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.control.guard import escape_frame, saddle_escape
from ispace_viz.core.control.law import ControllerParams
from ispace_viz.core.field.navigation import streamlines
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.rules import LEFT_ROOM
from ispace_viz.core.run.batch import rollout
from ispace_viz.core.world import FieldConfig, RobotConfig, Scene, SimConfig, WallConfig
from ispace_viz.scene import load_scene
from tests.conftest import SCENES, scene_path
from tests.core.hard_starts import hard_starts, random_scene, saddle_axis_starts, stagnation_points

RANDOM_SEEDS = (3, 4, 12, 21)


def sweep(scene, grid: int, headings: int):
    field = scene.build_field()
    return rollout(scene, hard_starts(scene, field, grid, headings, small=True), field)


def check_sweep(res, name: str) -> None:
    assert len(res) > 15
    assert not res.entered_zone.any(), f"{name}: entered at {res.starts[res.entered_zone][:3]}"
    assert not np.any(res.end_code == LEFT_ROOM), f"{name}: left the room"
    assert res.min_clearance.min() >= 0.0
    assert res.reached.mean() >= 0.98, f"{name}: {res.reached.mean():.3f} reached; {res.starts[~res.reached][:3]}"


@pytest.mark.slow
def test_every_shipped_scene_from_hard_starts():
    """Grid × headings, starts facing the walls, on saddle axes and grazing: none enters, none
    leaves the room, ≥ 98% reach the goal per scene and ≥ 99% pooled."""
    reached = total = 0
    for path in SCENES:
        res = sweep(load_scene(path).scene, 2, 2)
        check_sweep(res, path.stem)
        reached, total = reached + int(res.reached.sum()), total + len(res)
    assert reached / total >= 0.99


@pytest.mark.slow
def test_random_rooms_with_zones_near_walls_and_corners():
    reached = total = 0
    for seed in RANDOM_SEEDS:
        sc = random_scene(seed)
        assert sc.build_field().walls is not None and sc.obstacles
        res = sweep(sc, 2, 2)
        check_sweep(res, sc.name)
        reached, total = reached + int(res.reached.sum()), total + len(res)
    assert reached / total >= 0.99


def test_cause_1_walls_keep_robots_in_the_room():
    """A zone 5 cm from the bottom wall's margin line, starts between it and the wall: the open
    plane's lines dip under the zone and out of the room; the walled field keeps every robot in
    (and out of the zone) and brings it to the goal."""
    sc = Scene("squeeze", (10.0, 8.0), RobotConfig(start=(1.0, 0.4)), (9.0, 0.5), 0.15,
               (SecurityEllipse.make((5.0, 1.2), (2.0, 0.9)),), FieldConfig(None, 0.3), sim=SimConfig(0.01, 40.0))
    starts = np.array([(x, y, h) for x in (0.8, 1.6) for y in (0.3, 0.45) for h in (0.0, 0.5, -0.5)])
    lost = rollout(replace(sc, walls=WallConfig(enabled=False)), starts)
    kept = rollout(sc, starts)
    assert (lost.end_code == LEFT_ROOM).sum() >= len(starts) // 2
    assert kept.reached.all() and not kept.entered_zone.any()


def test_cause_2_steering_beyond_a_quarter_turn_enters_a_zone():
    """The traced start of issue 16 on cluttered_room: the plain law (θ up to 180°) creeps into
    zone 0 while its heading error shrinks; the guard keeps θ within ±90° and arrives."""
    sc = load_scene(scene_path("cluttered_room")).scene
    starts = np.array([[3.75, 3.125, np.pi / 2], [3.75, 3.125, -np.pi / 2]])
    plain = rollout(replace(sc, controller=replace(sc.controller, guard=False), sim=replace(sc.sim, duration=15.0)),
                    starts)
    guarded = rollout(sc, starts)
    assert plain.entered_zone.all() and not plain.reached.any()
    assert guarded.reached.all() and guarded.min_clearance.min() > 0.1


@pytest.mark.parametrize("name", ["circle_equivalent_point", "single_ellipse", "two_ellipses_passage"])
def test_cause_3_saddle_axis_starts_leave_the_saddle(name):
    """Starts on a zone's stable manifold, heading at the saddle: the plain law stalls there
    until the timeout; the guarded direction leaves along the boundary and arrives."""
    sc = load_scene(scene_path(name)).scene
    field = sc.build_field()
    starts = saddle_axis_starts(field)
    plain_sc = replace(sc, controller=replace(sc.controller, guard=False), sim=replace(sc.sim, duration=30.0))
    plain = rollout(plain_sc, starts, field)
    guarded = rollout(sc, starts, field)
    assert (plain.end_code == 2).sum() >= 3 * len(field.ellipses)  # timeouts at the saddles (30 s)
    assert guarded.reached.all() and not guarded.entered_zone.any()
    assert guarded.time.max() < 0.5 * sc.sim.duration


@pytest.mark.parametrize("which", ["cluttered_room", "corridor", "random_0", "random_12"])
@pytest.mark.slow
def test_gradient_lines_never_cross_a_wall_or_enter_a_zone(which):
    sc = random_scene(int(which.split("_")[1])) if which.startswith("random") else load_scene(scene_path(which)).scene
    field = sc.build_field()
    W, D = sc.room
    m = sc.walls.margin
    xs = np.linspace(m + 0.05, W - m - 0.05, 24)
    ys = np.linspace(m + 0.05, D - m - 0.05, 24)
    seeds = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    ok = (field.evaluate(seeds).d1 > 0.02) & (np.hypot(*(seeds - sc.goal).T) > 0.2)
    paths, lengths, reached = streamlines(field, seeds[ok], step_m=0.02, max_steps=2500, goal_radius_m=0.05)
    valid = np.arange(paths.shape[1])[None, :] < lengths[:, None]
    pts = paths[valid]
    d = field.boundary_distances(pts)
    assert d.min() > -1e-3  # no line enters a zone or crosses a margin line (RK4 step 2 cm)
    assert np.all((pts[:, 0] > 0) & (pts[:, 0] < W) & (pts[:, 1] > 0) & (pts[:, 1] < D))
    assert reached.mean() > 0.99


@pytest.mark.parametrize("path", SCENES[:5], ids=[p.stem for p in SCENES[:5]])
def test_blend_has_no_spurious_equilibria(path):
    """The zeros of the blended ρ are exactly the zones' saddles (a wall's field, the goal's sink, has
    none); the guarded direction ρ_des has no zero."""
    sc = load_scene(path).scene
    field = sc.build_field()
    _, kinds = stagnation_points(field, sc.room, 0.05)
    assert not any(k.startswith("SPURIOUS") for k in kinds), kinds
    assert sum(k.endswith("saddle") for k in kinds) == len(sc.obstacles)
    xs = np.arange(0.02, sc.room[0], 0.04)
    ys = np.arange(0.02, sc.room[1], 0.04)
    pts = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    s = field.evaluate(pts)
    keep = (s.d1 >= 0) & (np.hypot(*(pts - sc.goal).T) > 0.1)
    nb, tb, tau, ref = escape_frame(s, field.saddle_points)
    rho, _, _ = saddle_escape(s.rho, s.jac, pts, field.goal, nb, tb, tau, ref, ControllerParams.escape_ratio)
    assert (np.hypot(*rho[keep].T) * np.hypot(*(pts[keep] - sc.goal).T)).min() > 0.05


def test_saddle_escape_keeps_no_inflow_and_leaves_the_saddle():
    sc = load_scene(scene_path("single_ellipse")).scene
    field = sc.build_field()
    e = sc.obstacles[0]
    ring = e.outline(2000) * 1.0
    s = field.evaluate(ring)
    ring = ring + 1e-9 * s.normal1
    s = field.evaluate(ring)
    nb, tb, tau, ref = escape_frame(s, field.saddle_points)
    rho, _, mu = saddle_escape(s.rho, s.jac, ring, field.goal, nb, tb, tau, ref, 0.3)
    assert mu.max() > 0.99  # the escape acts at the saddle
    flux = np.sum(rho * s.normal1, axis=1)
    assert flux.min() >= np.sum(s.rho * s.normal1, axis=1).min() - 1e-12 and flux.min() > -1e-9
    # at the saddle itself the harmonic ρ vanishes; ρ_des points off the boundary and along it
    q = field.saddle_points[0] + 1e-9 * field.evaluate(field.saddle_points[:1]).normal1
    sq = field.evaluate(q)
    r, _, _ = saddle_escape(sq.rho, sq.jac, q, field.goal, *escape_frame(sq, field.saddle_points), 0.3)
    assert np.hypot(*sq.rho[0]) < 1e-6 and np.hypot(*r[0]) > 0.05
    assert np.dot(r[0], sq.normal1[0]) > 0.3 * np.hypot(*r[0])


def test_saddle_escape_jacobian_is_exact_for_a_fixed_direction():
    """Near a zone's saddle, with the escape direction u held fixed (as the Jacobian assumes), the
    escape's Jacobian matches central differences: c = μ(r)/|p − g| is differentiated exactly."""
    sc = load_scene(scene_path("single_ellipse")).scene
    field = sc.build_field()
    rng = np.random.default_rng(0)
    g = np.array(sc.goal)
    sad = field.saddle_points[0]
    n0 = field.evaluate(sad[None]).normal1[0]
    pts = sad + 0.02 * n0 + rng.normal(0.0, 0.15, (4000, 2))
    s0 = field.evaluate(pts)
    frame = escape_frame(s0, field.saddle_points)

    def des(p, rows):
        s = field.evaluate(p)
        return saddle_escape(s.rho, s.jac, p, field.goal, *(a[rows] for a in frame), 0.3)

    every = np.arange(len(pts))
    _, _, mu = des(pts, every)
    pick = np.flatnonzero((mu > 0.05) & (mu < 0.95) & (s0.d1 > 0.01) & (np.hypot(*(pts - g).T) > 0.3))[:100]
    assert len(pick) > 10
    p = pts[pick]
    h = 1e-6
    jfd = np.stack([(des(p + d, pick)[0] - des(p - d, pick)[0]) / (2 * h) for d in ([h, 0], [0, h])], -1)
    jan = des(p, pick)[1]
    assert np.max(np.abs(jan - jfd) / (1 + np.abs(jfd))) < 1e-5

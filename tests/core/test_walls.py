"""Walls whose field is the goal's own sink (issue 19 part 1, docs/maths.md "Walls").

A margin line is one more boundary of the closest-zone switching; its field is log(z − g). The
room is convex and the goal inside the margin rectangle, so on every line the field points
strictly into the room (inflow), nothing bends the path away from the zones, and the lines add
no stagnation point. The image construction it replaced is kept as ``image_wall_field`` and its
cost stated here as a regression.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.field.navigation import build_field
from ispace_viz.core.field.walls import goal_image, image_wall_field, room_walls, wall_field
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.rules import LEFT_ROOM
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.core.run.sim import run, summarize
from ispace_viz.core.world import FieldConfig, RobotConfig, Scene, SimConfig, WallConfig
from ispace_viz.scene import load_scene
from tests.conftest import scene_path
from tests.core.hard_starts import hard_starts, random_scene


def _line_points(walls, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Points on each of the four margin lines (ends excluded) and the line index of each."""
    pts, which = [], []
    for i in range(4):
        (x0, y0), (x1, y1) = walls.line(i)
        s = np.linspace(0.0, 1.0, n + 2)[1:-1]
        pts.append(np.stack([x0 + s * (x1 - x0), y0 + s * (y1 - y0)], -1))
        which.append(np.full(n, i))
    return np.concatenate(pts), np.concatenate(which)


def test_inflow_on_every_margin_line_for_random_goals_and_rooms():
    """ρ·n_in > 0 at every point of every margin line where the line is the closest boundary,
    for 40 random rooms and goals (thin rooms and goals in the margin band's corners included),
    with zones near the walls."""
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(40):
        W, D = rng.uniform(1.2, 14.0), rng.uniform(1.2, 10.0)
        m = rng.uniform(0.1, 0.5)
        lo = m + 1e-3
        goal = (float(rng.uniform(lo, W - lo)), float(rng.uniform(lo, D - lo)))
        zones = ()
        if trial % 2 and min(W, D) > 3:
            zones = (SecurityEllipse.make((W / 2, m + 0.6), (0.5, 0.3), rng.uniform(-1, 1)),)
            if np.hypot(goal[0] - W / 2, goal[1] - m - 0.6) < 0.8:
                zones = ()
        field = build_field(zones, goal, None, 0.3, room=(W, D), wall_margin=m)
        pts, which = _line_points(field.walls)
        s = field.evaluate(pts)
        own = s.k1 == len(zones) + which  # the line is its own closest boundary (not beside a zone)
        flux = np.sum(s.rho * field.walls.normal[which], axis=1)
        assert np.all(flux[own] > 0), (W, D, m, goal)
        checked += int(own.sum())
    assert checked > 40 * 4 * 300


def test_wall_field_is_the_goals_sink_and_the_open_plane_away_from_zones():
    """Without zones the walled field is −(p − g)/|p − g|² everywhere, so a robot drives straight."""
    goal = (7.0, 5.0)
    z = np.array([1.0 + 1.0j, 0.3 + 6.0j, 9.6 + 0.4j])
    F, dF = wall_field(z, complex(*goal))
    np.testing.assert_allclose(F, -1.0 / (z - complex(*goal)), rtol=1e-15)
    np.testing.assert_allclose(dF, 1.0 / (z - complex(*goal)) ** 2, rtol=1e-15)
    sc = Scene("empty", (10.0, 8.0), RobotConfig(start=(1.5, 1.5), heading=np.arctan2(3.5, 5.5)), goal, 0.15,
               (), FieldConfig(None, 0.3), sim=SimConfig(0.01, 40.0), walls=WallConfig(True, 0.25))
    s = summarize(run(sc), sc)
    assert s["reached_goal"] and s["detour"] < 1.001  # (measured 1.00009)


@pytest.mark.slow
def test_a_corner_goal_and_a_zone_near_a_wall_from_every_start():
    """Goal 0.3 m from two margin lines, a zone 0.1 m from the bottom line next to it: from a grid
    of every free cell × 4 headings plus starts facing the walls, on the saddle axis and grazing
    the zone, all arrive, none enters, none leaves."""
    W, D, m = 10.0, 8.0, WallConfig.margin
    goal = (W - m - 0.3, m + 0.3)
    e = SecurityEllipse.make((W - 3.0, m + 0.1 + 0.5), (1.2, 0.5), 0.0)
    sc = Scene("corner", (W, D), RobotConfig(start=(1.0, 1.0)), goal, 0.15, (e,), FieldConfig(None, 0.3),
               sim=SimConfig(0.01, 80.0), walls=WallConfig(True, m))
    field = sc.build_field()
    res = rollout(sc, hard_starts(sc, field, 8, 4), field)
    assert len(res) > 200
    assert res.reached.all(), res.starts[~res.reached][:3]
    assert not res.entered_zone.any() and not np.any(res.end_code == LEFT_ROOM)


@pytest.mark.slow
def test_random_rooms_with_zones_near_walls_keep_the_open_planes_times():
    """The walls cost (almost) no time: on the two random rooms (of 14) where walls cost the most
    — zones 0.08–0.4 m from a wall, where the blend with the line's field acts — the median and
    the slowest time to goal of a 10 × 10 × 4 sweep stay within 5% of the open plane's (measured
    +3.7% / +1.9% and +1.9% / +3.7%; the image construction cost +4–17% / +10–23%)."""
    for seed in (0, 3):
        sc = random_scene(seed)
        field = sc.build_field()
        starts = start_grid(sc, 10, 4, field).starts
        walled = rollout(sc, starts, field)
        open_ = rollout(replace(sc, walls=WallConfig(enabled=False)), starts)
        assert walled.reached.all() and not walled.entered_zone.any()
        t_w, t_o = walled.time[walled.reached], open_.time[open_.reached]
        assert np.median(t_w) / np.median(t_o) < 1.05 and t_w.max() / t_o.max() < 1.05, sc.name


@pytest.mark.slow
def test_the_image_construction_bent_paper_fig9_and_the_goals_sink_does_not():
    """Regression for the field it replaced: with the goal's images across the lines, the field at
    paper_fig9's start points 40° away from the open plane's direction (its teacher turned 40° in
    0.4 m, path 10.88 m against 9.77 m); the goal's sink leaves the start's direction as on the
    open plane, and the path is within 0.5% of the open plane's."""
    sc = load_scene(scene_path("paper_fig9")).scene
    start = np.array([sc.robot.start])
    walls = room_walls(sc.room, sc.walls.margin)
    z = complex(*sc.robot.start)
    F_img, _ = image_wall_field(np.array([z]), complex(*sc.goal), goal_image(walls, sc.goal)[None, :][:, :1])
    # the start is closest to the left line: compare the left wall's image field with its sink
    F_new, _ = wall_field(np.array([z]), complex(*sc.goal))
    ang = lambda F: np.angle(np.conj(F[0]))  # noqa: E731 (ρ = conj(F))
    assert np.degrees(abs(np.angle(np.exp(1j * (ang(F_img) - ang(F_new)))))) > 20
    open_sc = replace(sc, walls=WallConfig(enabled=False))
    s_w, s_o = summarize(run(sc), sc), summarize(run(open_sc), open_sc)
    walled_dir = np.arctan2(*sc.build_field().evaluate(start).rho[0][::-1])
    open_dir = np.arctan2(*open_sc.build_field().evaluate(start).rho[0][::-1])
    assert abs(np.degrees(walled_dir - open_dir)) < 5.0
    assert s_w["reached_goal"] and abs(s_w["path_length"] / s_o["path_length"] - 1) < 0.005
    assert s_w["path_length"] < 10.0  # the image field's 10.88 m is gone

"""Field layers: arrows follow ρ, the equidistant line is equidistant, gradient lines reach the goal."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ispace_viz.app.draw import layers, meshes
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distances
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


@pytest.fixture(scope="module")
def scene():
    return load_scene(scene_path("two_ellipses_passage")).scene


def test_arrows_point_along_rho_and_skip_zones(scene):
    field = scene.build_field()
    pts, cols = layers.compute_arrow_segments(field, scene.room, 20)
    assert pts.shape == (3 * 400, 2, 3) and cols.shape == pts.shape and cols.dtype == np.uint8
    assert np.all(np.isfinite(pts))
    shafts = pts.reshape(400, 3, 2, 3)[:, 0]
    centres = 0.5 * (shafts[:, 0, :2] + shafts[:, 1, :2])
    direction = shafts[:, 1, :2] - shafts[:, 0, :2]
    length = np.hypot(*direction.T)
    grid, cell = layers.arrow_grid(scene.room, 20)
    np.testing.assert_allclose(centres, grid, atol=1e-5)
    s = field.evaluate(grid)
    shown = length > 0
    assert not np.any(shown & s.inside), "no arrow inside a security ellipse"
    assert shown.sum() > 300
    rho_dir = s.rho[shown] / np.hypot(*s.rho[shown].T)[:, None]
    cosang = np.sum(direction[shown] / length[shown, None] * rho_dir, axis=1)
    assert np.all(cosang > 0.9999)
    np.testing.assert_allclose(length[shown], 0.75 * cell, rtol=1e-4)


def test_arrows_change_with_q_and_delta_and_cache_is_per_zone_set(scene):
    base = layers.compute_arrow_segments(scene.build_field(), scene.room, 30)[0]
    q = dataclasses.replace(scene, field=dataclasses.replace(scene.field, q=0.6))
    d0 = dataclasses.replace(scene, field=dataclasses.replace(scene.field, boundary_layer=0.0))
    assert np.abs(layers.compute_arrow_segments(q.build_field(), scene.room, 30)[0] - base).max() > 1e-3
    assert np.abs(layers.compute_arrow_segments(d0.build_field(), scene.room, 30)[0] - base).max() > 1e-3
    moved = dataclasses.replace(scene, obstacles=(scene.obstacles[0], dataclasses.replace(
        scene.obstacles[1], center=(4.4, 1.6))))
    f = moved.build_field()
    got = layers.compute_arrow_segments(f, scene.room, 30)[0].reshape(900, 3, 2, 3)[:, 0]
    grid, _ = layers.arrow_grid(scene.room, 30)
    s = f.evaluate(grid)  # uncached distances for the moved zone
    d = got[:, 1, :2] - got[:, 0, :2]
    ok = np.hypot(*d.T) > 0
    assert np.all(np.sum(d[ok] * s.rho[ok], 1) > 0)


def test_zone_colour_mode_follows_closest_zone(scene):
    field = scene.build_field()
    _, cols = layers.compute_arrow_segments(field, scene.room, 20, color_mode="zone")
    grid, _ = layers.arrow_grid(scene.room, 20)
    s = field.evaluate(grid)
    pure = (s.lam == 0) & (s.k1 >= 0)
    expected = layers.ZONE_PALETTE[s.k1[pure]]
    np.testing.assert_array_equal(cols.reshape(400, 3, 2, 3)[pure, 0, 0], expected)
    with pytest.raises(ValueError, match="color_mode"):
        layers.compute_arrow_segments(field, scene.room, 5, color_mode="rainbow")


def test_equidistant_line_is_equidistant_and_band_is_delta_wide(scene):
    field = scene.build_field()
    line, band = layers.equidistant_line_segments(field, scene.room, res=100)
    assert line.shape[0] > 20 and band.shape[0] > 40
    for seg, target in ((line, 0.0), (band, field.boundary_layer)):
        p = seg[:, 0, :2].astype(float)
        d = field.boundary_distances(p)  # the zones and the walls' margin lines
        d.sort(axis=1)
        assert np.all(d[:, 0] > 0)
        np.testing.assert_allclose(d[:, 1] - d[:, 0], target, atol=0.01)
    one_zone = dataclasses.replace(scene, obstacles=scene.obstacles[:1])
    # one zone and four walls still switch (zone–wall lines, the corners' diagonals) ...
    assert layers.equidistant_line_segments(one_zone.build_field(), scene.room)[0].shape[0] > 20
    # ... and in the open plane one zone has no switching line
    open_plane = dataclasses.replace(one_zone, walls=dataclasses.replace(scene.walls, enabled=False))
    assert layers.equidistant_line_segments(open_plane.build_field(), scene.room)[0].shape == (0, 2, 3)


def test_wall_margin_lines_are_drawn_on_the_margin(scene):
    seg = layers.wall_margin_segments(scene.build_field())
    assert seg.shape[0] > 40 and seg.dtype == np.float32
    d = scene.build_field().walls.distances(seg.reshape(-1, 3)[:, :2].astype(float))
    assert np.allclose(d.min(axis=1), 0.0, atol=1e-5)  # every dash lies on a margin line
    open_plane = dataclasses.replace(scene, walls=dataclasses.replace(scene.walls, enabled=False))
    assert layers.wall_margin_segments(open_plane.build_field()).shape == (0, 2, 3)


def test_cell_contour_saddle_and_simple_cases():
    sq = np.array([[[0, 0], [1, 0], [1, 1], [0, 1]]], float)
    seg = layers.cell_contour(sq, np.array([[-1.0, 1.0, 1.0, -1.0]]))
    assert seg.shape == (1, 2, 2)
    np.testing.assert_allclose(sorted(seg[0, :, 0]), [0.5, 0.5])
    saddle = layers.cell_contour(sq, np.array([[1.0, -1.0, 1.0, -1.0]]))
    assert saddle.shape == (2, 2, 2)
    assert layers.cell_contour(sq, np.array([[1.0, 1.0, 1.0, 1.0]])).shape == (0, 2, 2)


def test_gradient_lines_reach_goal_without_entering(scene):
    field = scene.build_field()
    seg, reached = layers.compute_streamline_segments(field, scene.room, count=8)
    assert reached.size > 0 and reached.all()
    d, _ = signed_distances(seg[:, 0, :2].astype(float), field.arrays)
    assert d.min() > -1e-3


def test_meshes_have_the_scene_sizes(scene):
    z = SecurityEllipse.make((3.0, 2.0), (1.0, 0.5), np.pi / 6)
    m = _closed(meshes.obstacle_mesh(z))
    np.testing.assert_allclose(m.volume, np.pi * z.body_a * z.body_b * meshes.OBSTACLE_HEIGHT_M, rtol=0.01)
    outline = meshes.ellipse_outline_segments(z)
    d, _ = signed_distances(outline[:, 0, :2].astype(float), EllipseArrays.of([z]))
    assert np.abs(d).max() < 1e-5
    floor = meshes.floor_mesh(scene.room)
    np.testing.assert_allclose(floor.bounds[:, :2], [[0, 0], list(scene.room)])
    assert meshes.wall_mesh(scene.room).bounds[1, 2] == pytest.approx(meshes.WALL_HEIGHT_M)
    assert meshes.wxyz_yaw(meshes.yaw_wxyz(2.0)) == pytest.approx(2.0)


def _closed(m: meshes.Mesh):
    """The mesh checked by an independent library: closed, consistently wound, outward (volume > 0)."""
    import trimesh

    t = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert t.is_watertight and t.is_winding_consistent and t.volume > 0
    return t


def test_numpy_meshes_are_closed_outward_solids_of_their_size():
    np.testing.assert_allclose(_closed(meshes.box((1.0, 2.0, 3.0), (2.0, 4.0, 6.0))).volume, 6.0)
    np.testing.assert_allclose(_closed(meshes.cylinder(0.5, 2.0, 400)).volume, np.pi * 0.25 * 2.0, rtol=1e-3)
    walls = _closed(meshes.wall_mesh((5.0, 4.0)))
    t = meshes.WALL_THICKNESS_M
    np.testing.assert_allclose(walls.volume, meshes.WALL_HEIGHT_M * ((5 + 2 * t) * (4 + 2 * t) - 5 * 4))
    parts = meshes.robot_parts(0.5)
    for part in parts.values():
        assert part.bounds[0, 2] >= 0.0  # on the floor, not below it
        _closed(part)
    front = parts["front_wheel"].bounds  # a wheel stands upright: its axle along y, its diameter in x and z
    assert front[1, 0] - front[0, 0] == pytest.approx(front[1, 2] - front[0, 2])
    assert front[1, 1] - front[0, 1] < 0.5 * (front[1, 0] - front[0, 0])


def test_scan_lines_stop_at_bodies_and_walls(scene):
    seg = meshes.scan_segments(1.0, 3.4, 0.0, scene, Z=8, r_max=20.0)
    lengths = np.hypot(*(seg[:, 1, :2] - seg[:, 0, :2]).T)
    assert lengths[4] == pytest.approx(1.0, abs=1e-5)  # straight back to the wall at x = 0
    assert lengths[0] == pytest.approx(9.0, abs=1e-5)  # forward through the passage to the far wall
    up = meshes.scan_segments(4.0, 3.4, np.pi / 2, scene, Z=4, r_max=20.0)
    hit = float(np.hypot(*(up[0, 1, :2] - up[0, 0, :2])))
    assert 0.5 < hit < 1.2 - 0.3  # the body of zone 0 (centre 1.2 m above), long before the wall (4.6 m)

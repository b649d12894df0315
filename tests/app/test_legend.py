"""The view's scales and legends without a browser (ispace_viz/app/draw/legend.py): ticks where the
room's metres are, one legend row per layer shown (with the values in use), a picture that draws
them, and camera framings that keep rooms, ticks and legends in the picture."""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from ispace_viz.app.draw import legend
from ispace_viz.app.draw.camera import FREE_WIDTH, _project, box_view
from ispace_viz.app.draw.layers import _CMAP
from ispace_viz.app.panels import params as P
from ispace_viz.core.run.sim import Simulation
from ispace_viz.scene import load_scene
from tests.conftest import scene_path

ALL = {"arrows": True, "streamlines": True, "equidistant": True, "saddles": True}


def _scene_field(name="two_ellipses_passage", change=lambda s: s):
    sc = change(load_scene(scene_path(name)).scene)
    return sc, Simulation(sc).field


@pytest.mark.parametrize("room", [(10.0, 8.0), (12.0, 3.6), (30.0, 20.0), (2.5, 2.0)])
def test_ticks_mark_every_step_of_both_edges_outside_the_walls(room):
    segs, labels = legend.tick_marks(room)
    step = legend.tick_step(max(room))
    W, D = room
    along_x = [at[0] for _, at in labels if at[1] < 0 and at[0] >= 0]
    along_y = [at[1] for _, at in labels if at[0] < 0]
    assert along_x == pytest.approx(list(np.arange(0, W + 1e-9, step)))
    assert along_y == pytest.approx(list(np.arange(0, D + 1e-9, step)))
    assert all(text == f"{v:g} m" for (text, _), v in zip(labels, along_x + along_y, strict=True))
    assert segs.shape == (len(labels), 2, 3) and np.isfinite(segs).all()
    assert np.all((segs[..., 0] < 0) | (segs[..., 1] < 0))  # outside the floor, past the walls
    assert len(labels) <= 2 * 13


def test_rows_follow_what_is_shown_and_say_the_values_in_use():
    sc, f = _scene_field()
    rows = legend.layer_rows(sc, f, ALL, "magnitude")
    texts = " | ".join(r.text for r in rows)
    bar = next(r for r in rows if r.kind == "bar")
    assert "|ρ| (1/m" in bar.text and bar.ticks == ("0.1", "1", "10") and len(bar.colors) == len(_CMAP)
    assert f"δ = {f.boundary_layer:.2f} m" in texts and f"wall margin ℓ, {f.walls.margin:.2f} m" in texts
    assert "zone–wall, corners" in texts and "saddle" in texts
    outline = next(r for r in rows if r.kind == "outline")
    assert len(outline.colors) == len(sc.obstacles)

    none = legend.layer_rows(sc, f, {k: False for k in ALL}, "magnitude")
    assert not any(r.kind == "bar" or "σ_eq" in r.text or "saddle" in r.text or "gradient" in r.text for r in none)
    zone = legend.layer_rows(sc, f, ALL, "zone")
    assert any(r.kind == "swatch" and "zone k₁" in r.text and len(r.colors) == len(sc.obstacles) for r in zone)

    sc0, f0 = _scene_field(change=lambda s: P.with_field_config(s, boundary_layer=0.0))
    assert not any(r.kind == "band" for r in legend.layer_rows(sc0, f0, ALL, "magnitude"))
    open_sc, open_f = _scene_field(change=lambda s: dataclasses.replace(
        s, walls=dataclasses.replace(s.walls, enabled=False)))  # the paper's open plane
    assert open_f.walls is None
    assert not any(r.kind == "dashed" for r in legend.layer_rows(open_sc, open_f, ALL, "magnitude"))


def test_a_walker_scene_names_its_habits():
    sc, f = _scene_field("fig4_two_walkers")
    rows = legend.layer_rows(sc, f, ALL, "magnitude")
    walkers = next(r for r in rows if r.text.startswith("walkers by habit"))
    for w in sc.walkers:
        assert w.habit in walkers.text


def test_the_picture_draws_the_rows():
    sc, f = _scene_field()
    rows = legend.layer_rows(sc, f, ALL, "magnitude")
    img = legend.legend_image(rows, "Legend")
    assert img.dtype == np.uint8 and img.shape[1] == legend.LEGEND_PX and img.shape[2] == 4
    assert img.shape[0] == round(legend.legend_depth_m((legend.LEGEND_PX, 1.0), len(rows)))  # its depth, in px
    assert img[..., 3].mean() > 150  # an (almost) opaque card
    rgb = img[..., :3].reshape(-1, 3).astype(int)
    for stop in (_CMAP[0], _CMAP[-1]):  # both ends of the colour bar are painted
        assert (np.abs(rgb - stop).max(1) < 12).sum() > 20
    fewer = legend.legend_image(rows[1:], "Legend")
    assert fewer.shape != img.shape or not np.array_equal(fewer, img)


def test_sessions_that_ask_at_once_share_one_drawing():
    """A class joining together: eight threads ask for the same new legend; it is drawn once and every
    session gets that one read-only picture."""
    sc, f = _scene_field()
    rows = legend.layer_rows(sc, f, ALL, "magnitude")
    title = "Legend — drawn once for everyone"
    misses = legend._legend_image.cache_info().misses
    with ThreadPoolExecutor(8) as pool:
        images = list(pool.map(lambda _: legend.legend_image(rows, title), range(8)))
    assert legend._legend_image.cache_info().misses == misses + 1
    assert all(im is images[0] for im in images) and not images[0].flags.writeable


@pytest.mark.parametrize("box", [(21.8, 8.0), (33.6, 8.0), (10.0, 8.0), (25.6, 3.6)])
def test_rooms_side_by_side_fill_the_free_width(box):
    lo, hi = np.zeros(3), np.array([box[0], box[1], 0.0])
    fov, aspect = math.radians(75), 1280 / 800
    pos, look = box_view(lo, hi, fov, aspect)
    corners = np.array([[x, y, 0.0] for x in (0.0, box[0]) for y in (0.0, box[1])])
    p = _project(corners, pos, look, fov, aspect)
    assert p[:, 0].min() >= -1.0 and p[:, 0].max() <= 2 * FREE_WIDTH - 1.0 + 1e-6  # left of the panel
    assert np.abs(p[:, 1]).max() <= 0.86
    assert p[:, 0].max() - p[:, 0].min() > 0.9 * (2 * FREE_WIDTH - 1.0 + 0.96) or np.ptp(p[:, 1]) > 1.6

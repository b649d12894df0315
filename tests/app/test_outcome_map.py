"""The outcome map: the same numbers as the batch engine, cells folded worst-first, and the Map
folder on a real session (worker, Cancel, click → start pose, stale on a scene change)."""

from __future__ import annotations

import io
import types
from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.app.lab.map_panel import MAP_Z, map_image
from ispace_viz.app.lab.outcome_map import ENTERED, LEFT, REACHED, TIMED_OUT, fold_cells, map_outcomes, same_map_scene
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.scene import load_scene
from tests.conftest import poll_until, scene_path


def _scene(name="two_ellipses_passage"):
    return load_scene(scene_path(name)).scene


@pytest.mark.slow
def test_map_matches_the_batch_engine_and_the_status_line_counts_starts():
    sc = _scene()
    m = map_outcomes(sc, 6, 2)
    grid = start_grid(sc, 6, 2)
    ref = rollout(sc, grid.starts)
    assert np.array_equal(m.result.end_code, ref.end_code) and np.allclose(m.result.time, ref.time)
    s = m.shares()
    line = m.status_line()
    assert line.startswith(f"{len(ref)} starts: {100 * ref.reached.mean():.0f}% reached, "
                           f"{100 * ref.entered_zone.mean():.0f}% entered, ")
    assert "% left the room" in line
    assert s["reached"] + s["timeout"] + s["left_room"] == pytest.approx(1.0)
    # every free cell has a coloured outcome; cells without starts stay empty
    assert np.array_equal(m.cell > 0, m.free)
    lo, hi = m.time_range()
    assert 0 < lo <= hi <= sc.sim.duration
    cols = m.colors()
    assert (cols[m.free].sum(-1) > 0).all() and (cols[~m.free] == 0).all()


def test_fold_takes_the_worst_heading_and_the_mean_time_of_reached_cells():
    idx = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1], [0, 1, 0], [1, 1, 0]])
    res = types.SimpleNamespace(end_code=np.array([1, 1, 1, 2, 3, 1]), time=np.array([2.0, 4.0, 3.0, 60, 5, 7]),
                                entered_zone=np.array([False, False, False, False, False, True]))
    cell, t = fold_cells(2, idx, res)
    assert cell[0, 0] == REACHED and t[0, 0] == pytest.approx(3.0)
    assert cell[1, 0] == TIMED_OUT and np.isnan(t[1, 0])
    assert cell[0, 1] == LEFT and cell[1, 1] == ENTERED


def test_npz_holds_the_per_start_outcomes():
    m = map_outcomes(_scene(), 4, 1)
    with np.load(io.BytesIO(m.save_npz())) as z:
        assert np.array_equal(z["end_code"], m.result.end_code) and z["starts"].shape == (len(m.result), 3)
        assert np.array_equal(z["cell"], m.cell) and str(z["scene"]) == m.scene.name


def test_start_pose_does_not_make_a_map_stale():
    sc = _scene()
    assert same_map_scene(sc, sc.with_start(1.0, 1.0, 0.5))
    assert not same_map_scene(sc, replace(sc, goal=(sc.goal[0] - 0.5, sc.goal[1])))


@pytest.mark.slow
def test_map_folder_sweeps_while_the_robot_drives_and_a_click_moves_the_start(app):
    panel = app.lab.map
    app.start()
    app.live.resume()
    panel.grid.value = 8
    panel.headings.value = 2
    t0 = app.live.state.sim.t
    assert panel.start()
    assert panel.job.wait(120)
    assert app.live.state.sim.t > t0, "the live robot stopped during the sweep"
    m = panel.map
    assert m is not None and m.n == 8 and m.headings.size == 2
    assert "starts:" in panel.status.content and "% left the room" in panel.status.content
    assert panel._cells is not None and panel._cells.render_width == app.live.scene.room[0]
    img = map_image(m)
    p = img.shape[0] // m.n
    # pixel (row, col) of cell (i, j)'s centre is that cell's colour, opaque; no-start cells are transparent
    for i, j in np.argwhere(m.free)[:5]:
        assert tuple(img[j * p + p // 2, i * p + p // 2]) == (*m.colors()[i, j], 255)
    for i, j in np.argwhere(~m.free)[:5]:
        assert img[j * p + p // 2, i * p + p // 2, 3] == 0
    # a click ray onto a free cell moves the start there (the robot starts over)
    i, j = map(int, np.argwhere(m.free)[len(np.argwhere(m.free)) // 2])
    target = np.array([m.xs[i], m.ys[j], MAP_Z])
    origin = target + np.array([0.3, -2.0, 5.0])
    ev = types.SimpleNamespace(ray_origin=tuple(origin), ray_direction=tuple((target - origin) / np.linalg.norm(target - origin)))
    panel._on_click(ev)
    assert app.live.scene.robot.start == pytest.approx((m.xs[i], m.ys[j]))
    assert not panel.stale  # a start-pose change keeps the map
    # a field change marks it stale (dimmed)
    app.live.panels.sliders["boundary_layer"].value = 0.1
    assert panel.stale and "Stale" in panel.status.content
    assert map_image(m, stale=True)[..., 3].max() < 255
    panel.stop()


def test_cancel_stops_the_sweep_and_keeps_the_previous_map(app):
    panel = app.lab.map
    panel.grid.value = 40
    panel.headings.value = 8
    assert panel.start()
    assert poll_until(lambda: panel.progress.visible, 5)
    panel.job.cancel()
    assert panel.job.wait(30)
    assert panel.map is None and panel.status.content.startswith("Cancelled")
    assert not panel.run_button.disabled and not panel.cancel_button.visible

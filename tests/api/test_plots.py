"""ispace_viz.api.plots: what each picture draws, on a given Axes or a display-free new one."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import ispace_viz as iv
from tests.conftest import scene_path


def test_a_run_draws_its_path_and_field_lines_and_saves_without_a_display(tmp_path):
    had_pyplot = "matplotlib.pyplot" in sys.modules
    r = iv.run(scene_path("single_ellipse"))
    ax = r.plot()
    path = [ln for ln in ax.get_lines() if ln.get_label().startswith("robot path")]
    assert len(path) == 1 and np.array_equal(path[0].get_xdata(), r.trajectory.x)
    assert f"{r['time_to_goal']:.2f} s" in path[0].get_label()
    grey = [ln for ln in ax.get_lines() if ln.get_color() == "#a3a3a3"]
    assert len(grey) >= 10  # the field's gradient lines
    ax.figure.savefig(tmp_path / "run.png")
    assert (tmp_path / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if not had_pyplot:
        assert "matplotlib.pyplot" not in sys.modules  # a plain Agg figure: no pyplot state
    bare = r.plot(field_lines=False)
    assert not [ln for ln in bare.get_lines() if ln.get_color() == "#a3a3a3"]


def test_a_given_axes_is_drawn_on_and_returned():
    from matplotlib.figure import Figure

    fig = Figure()
    ax0, ax1 = fig.subplots(1, 2)
    r = iv.run(scene_path("single_ellipse"))
    assert r.plot(ax1, field_lines=False) is ax1 and not ax0.get_lines() and ax1.get_lines()


@pytest.mark.slow  # a sweep (seconds, rule 3)
def test_a_sweep_outlines_every_cell_where_a_heading_failed():
    scene = iv.load_scene(scene_path("two_ellipses_passage")).with_({"field.boundary_layer": 0.0,
                                                                     "sim.duration": 25.0})
    r = iv.sweep(scene, grid=6, headings=1)
    reached, entered = r.cell_shares()
    ax = r.plot()
    black = [p for p in ax.patches if p.get_edgecolor()[:3] == (0.0, 0.0, 0.0)]
    assert len(black) == int(np.sum(np.nan_to_num(reached, nan=1.0) < 1)) > 0
    img = ax.get_images()[0].get_array()
    assert img.mask.sum() == int(np.sum(~r.grid.free | (np.nan_to_num(reached) == 0)))  # no start or none arrived
    assert np.nanmax(img) <= scene.scene.sim.duration

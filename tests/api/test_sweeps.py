"""ispace_viz.api.sweep: counts and shares of the grid, the map file, the sweep command's numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ispace_viz as iv
from ispace_viz.api.sweeps import MAP_KEYS, check_counts
from ispace_viz.scene import SceneError
from tests.conftest import run_cli, scene_path

PASSAGE = scene_path("two_ellipses_passage")


@pytest.mark.slow  # a batch of small sweeps: ~3 s on the 2-core machine (rule 3)
def test_every_free_cell_and_heading_is_a_start_and_the_shares_add_up(tmp_path):
    calls = []
    r = iv.sweep(PASSAGE, grid=5, headings=2, progress=lambda f, msg: calls.append((f, msg)))
    s = r.summary
    assert s["starts"] == 2 * s["free_cells"] == len(r.batch) and s["free_cells"] == int(r.grid.free.sum()) < 25
    assert sum(s["end_shares"].values()) == pytest.approx(1.0)
    assert s["reached_share"] == pytest.approx(np.mean(r.batch.reached)) and s["entered_share"] == 0.0
    assert calls and calls[-1][0] == pytest.approx(1.0) and calls[-1][1].endswith(f"/{s['starts']} running")
    reached, entered = r.cell_shares()
    assert np.isnan(reached[~r.grid.free]).all() and np.all((reached[r.grid.free] >= 0) & (reached[r.grid.free] <= 1))
    assert np.nanmean(reached) == pytest.approx(s["reached_share"])  # every free cell has the same K headings
    r.save(str(tmp_path / "m.npz"))
    with np.load(tmp_path / "m.npz") as m:
        assert set(MAP_KEYS) <= set(m.files) and np.array_equal(m["reached"], r.batch.reached)
    with pytest.raises(SceneError, match="must end in .npz"):
        r.save(str(tmp_path / "m.csv"))


@pytest.mark.slow  # two sweeps of 25 s runs (rule 3)
def test_the_hard_switch_stalls_some_starts_on_the_equidistant_line():
    scene = iv.load_scene(PASSAGE).with_({"sim.duration": 25.0})  # every start that passes arrives in ~20 s
    soft = iv.sweep(scene, grid=6, headings=1)
    hard = iv.sweep(scene.with_({"field.boundary_layer": 0.0}), grid=6, headings=1)
    assert soft["reached_share"] == 1.0 and hard["reached_share"] < 1.0 and hard["end_shares"]["timeout"] > 0
    assert hard["entered_share"] == 0.0  # stalling, not entering: the field keeps every robot out


def test_counts_out_of_range_are_one_line():
    for grid, headings, msg in ((0, 4, "grid: 0: must be an integer in 1..2000"),
                                (4, 361, "headings: 361: must be an integer in 1..360"),
                                (2.5, 4, "grid: 2.5: must be an integer")):
        with pytest.raises(SceneError, match=msg):
            iv.sweep(PASSAGE, grid=grid, headings=headings)
    with pytest.raises(SceneError, match="^--grid: 0:"):
        check_counts(0, 1, prefix="--")


@pytest.mark.slow  # ispace-viz in a subprocess (rule 2)
def test_the_summary_is_sweep_json():
    cli = run_cli("sweep", str(PASSAGE), "--grid", "7", "--headings", "3", "--json", "--quiet")
    assert cli.returncode == 0, cli.stderr
    a, b = iv.sweep(PASSAGE, grid=7, headings=3).summary, json.loads(cli.stdout)
    wall = ("seconds", "robot_steps_per_second")
    assert {k: v for k, v in a.items() if k not in wall} == {k: v for k, v in b.items() if k not in wall}

"""ispace_viz.api.run: the run command's numbers, the paper's Fig 8 claim through the API, the record."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ispace_viz as iv
from ispace_viz.core.run.record import Trajectory
from tests.conftest import run_cli, scene_path

PASSAGE = scene_path("two_ellipses_passage")
#: Keys of the summary that are wall-clock measurements (differ run to run), at any depth.
WALL = ("wall_seconds", "steps_per_second", "cpu_per_sim_second")


def _same(a, b, tol: float = 1e-12, key: str = "") -> None:
    """Equal summaries, wall-clock keys aside; floats to ``tol`` (relative and absolute)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), key
        for k in a:
            if k not in WALL:
                _same(a[k], b[k], tol, f"{key}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), key
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, tol, f"{key}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=tol, abs=tol), key
    else:
        assert a == b, key


def test_the_boundary_layer_claim_through_the_api():
    """Fig 8: with δ = 0.3 m the robot passes between the zones; with δ = 0 it stalls on the line."""
    scene = iv.load_scene(PASSAGE)
    smooth, hard = iv.run(scene), iv.run(scene.with_({"field.boundary_layer": 0.0}))
    assert smooth["reached_goal"] and not smooth["entered_zone"] and smooth["switch_count"] < 20
    assert not hard["reached_goal"] and hard["end_reason"] == "timeout" and hard["switch_count"] > 4 * smooth["switch_count"]
    tr = smooth.trajectory
    assert len(tr) == smooth["steps"] + 1 and np.hypot(tr.x[-1] - 8.5, tr.y[-1] - 3.4) <= scene.scene.goal_tolerance
    assert np.all(np.isfinite(tr.x)) and json.loads(smooth.to_json())["time_to_goal"] == smooth["time_to_goal"]
    assert "reached the goal at" in repr(smooth) and "timeout" in repr(hard)


def test_the_record_saves_and_loads(tmp_path):
    r = iv.run(scene_path("single_ellipse"))
    r.save(str(tmp_path / "r.npz"))
    back = Trajectory.load(str(tmp_path / "r.npz"))
    assert np.array_equal(back.x, r.trajectory.x) and np.array_equal(back.sigma, r.trajectory.sigma)


@pytest.mark.slow  # ispace-viz in a subprocess (rule 2)
def test_the_summary_is_run_json():
    for args, changes in (((), ()), (("--set", "field.boundary_layer=0", "--set", "robot.speed=0.8"),
                                     ({"field.boundary_layer": 0, "robot.speed": 0.8},))):
        cli = run_cli("run", str(PASSAGE), *args, "--json")
        assert cli.returncode == 0, cli.stderr
        _same(iv.run(iv.load_scene(PASSAGE).with_(*changes)).summary, json.loads(cli.stdout))


@pytest.mark.slow  # a walker scene's run (several seconds) and the command in a subprocess
def test_a_walker_scene_runs_among_its_walkers_as_the_command_does():
    path = scene_path("fig4_two_walkers")
    api = iv.run(path).summary
    cli = run_cli("run", str(path), "--json")
    assert cli.returncode == 0, cli.stderr
    # measured: heading_tv and min_walker_distance ~1e-14 apart between this process and a fresh one
    # (rounding in the walkers' vectorized step; not traced further), so equal to 1e-9, not bit for bit
    _same(api, json.loads(cli.stdout), tol=1e-9)
    assert api["walkers"] and "collision" in api

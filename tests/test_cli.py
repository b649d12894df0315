"""The CLI contract: `ispace-viz run` (human, --json, --set, --out) and `ispace-viz check`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ispace_viz.core.run.sim import Trajectory
from tests.conftest import SCENES, run_cli, scene_path

REQUIRED = {"scene", "reached_goal", "time_to_goal", "entered_zone", "min_clearance", "left_room", "steps",
            "path_length", "switch_count", "heading_tv", "reaching_time", "reaching_time_bound", "q"}


def strict_json(text):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")
    return json.loads(text, parse_constant=bad)


@pytest.mark.slow
def test_run_json_is_one_strict_object_with_the_contract_keys():
    # a start heading 30° off the field (with the walls the scene's own start is aligned with it, σ₀ = 0)
    res = run_cli("run", str(scene_path("two_ellipses_passage")), "--json", "--set", "robot.heading_deg=30")
    assert res.returncode == 0, res.stderr
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    d = strict_json(lines[0])
    assert REQUIRED <= d.keys()
    assert d["scene"] == "two_ellipses_passage" and d["reached_goal"] is True and d["entered_zone"] is False
    assert isinstance(d["time_to_goal"], float) and d["min_clearance"] > 0 and len(d["q"]) == 2
    assert 0 < d["reaching_time"] <= d["reaching_time_bound"]


@pytest.mark.slow
def test_set_overrides_change_the_run():
    res = run_cli("run", str(scene_path("two_ellipses_passage")), "--json", "--set", "field.boundary_layer=0",
                  "--set", "sim.duration=15", "--set", 'controller.law="saturated"', "--set", "obstacle.0.axes=[1.5,0.7]",
                  "--set", "controller.guard=false")  # the plain law chatters on the hard switch (the guard stalls)
    assert res.returncode == 0, res.stderr
    d = strict_json(res.stdout)
    assert d["boundary_layer_used"] == 0.0 and d["reached_goal"] is False and d["switch_count"] > 100
    assert d["time_to_goal"] is None  # null, not NaN
    bad = run_cli("run", str(scene_path("two_ellipses_passage")), "--set", "obstacle.7.axes=[1,1]")
    assert bad.returncode == 2 and "obstacle.7.axes" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.slow
def test_run_out_npz_and_csv(tmp_path):
    npz, csv = tmp_path / "run.npz", tmp_path / "run.csv"
    for out in (npz, csv):
        res = run_cli("run", str(scene_path("corridor")), "--out", str(out))
        assert res.returncode == 0, res.stderr
        assert "goal reached" in res.stdout and str(out) in res.stdout
    traj = Trajectory.load(str(npz))
    assert traj.end_reason == "goal" and np.all(np.isfinite(traj.x))
    header = csv.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t", "x", "y", "phi"] and "clearance" in header and "lam" in header
    bad = run_cli("run", str(scene_path("corridor")), "--out", str(tmp_path / "run.txt"))
    assert bad.returncode == 2
    missing = run_cli("run", str(scene_path("corridor")), "--out", str(tmp_path / "no" / "such" / "run.npz"))
    assert missing.returncode == 2 and "--out" in missing.stderr and "cannot write" in missing.stderr
    assert "Traceback" not in missing.stderr and missing.stdout == ""


@pytest.mark.slow
def test_check_all_shipped_scenes_and_missing_file():
    res = run_cli("check", *map(str, SCENES))
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("ok: ") == len(SCENES)
    missing = run_cli("check", "does/not/exist.toml")
    assert missing.returncode == 2 and "does/not/exist.toml: no such file" in missing.stderr


@pytest.mark.slow
def test_serve_rejects_a_port_out_of_range():
    res = run_cli("serve", "--port", "99999", timeout=60)
    assert res.returncode == 2 and "99999 is outside 0–65535" in res.stderr


@pytest.mark.slow
def test_a_closed_stdout_pipe_ends_quietly():
    """`ispace-viz run SCENE | head`: the reader leaves before the summary is printed."""
    import os
    import subprocess
    import sys

    from tests.conftest import ROOT

    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for args in (["run", str(scene_path("two_ellipses_passage"))], ["learn", "--help"]):
        r, w = os.pipe()
        os.close(r)  # nobody will read: the first write fails with EPIPE
        proc = subprocess.run([sys.executable, "-m", "ispace_viz", *args], stdout=w, stderr=subprocess.PIPE,
                              text=True, timeout=120, cwd=str(ROOT), env=env)
        os.close(w)
        assert "Traceback" not in proc.stderr and "BrokenPipeError" not in proc.stderr, proc.stderr
        # run: stops as a SIGPIPE'd tool would; --help: argparse exits 0 before anything is flushed
        assert proc.returncode == (141 if args[0] == "run" else 0), (args, proc.returncode, proc.stderr)


def test_ci_runs_the_readme_test_command():
    """.ci/run's last command is the README's (Set up) test command, ruff included."""
    import re

    from tests.conftest import ROOT

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    setup = readme.split("## Set up", 1)[1].split("```", 2)[1]
    readme_cmd = next(line.split("#")[0].strip() for line in setup.splitlines() if "pytest" in line)
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
          if line.strip() and not line.lstrip().startswith("#")]
    assert ci[-1] == readme_cmd
    assert re.match(r"ruff check \. && python -m pytest$", readme_cmd)
    assert 'python -m pytest -m "not slow"' in setup  # the fast tier (tests/conftest.py), named beside it


def test_the_process_entry_runs_main_then_freezes_the_collector(monkeypatch, capsys):
    """``ispace-viz`` and ``python -m ispace_viz`` enter through cli.entry: main's exit code, then
    gc.freeze (a faster interpreter exit); main itself, which tests and the API call, does not freeze."""
    import gc
    import sys

    from ispace_viz import cli

    monkeypatch.setattr(sys, "argv", ["ispace-viz", "check", str(scene_path("single_ellipse"))])
    assert cli.main(sys.argv[1:]) == 0 and gc.get_freeze_count() == 0
    try:
        assert cli.entry() == 0
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
    assert "single_ellipse" in capsys.readouterr().out

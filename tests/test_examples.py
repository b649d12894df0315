"""Every script under examples/ runs, writes its figure, and prints the numbers the commands print.

Each example runs in a subprocess against this checkout with ``--out`` a temporary folder; its
printed numbers are compared with ``python -m ispace_viz … --json`` of the same scene and settings.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from tests.conftest import ROOT, run_cli, scene_path

pytestmark = pytest.mark.slow  # subprocesses (rule 2), each running scenes for seconds

EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))
PNG = b"\x89PNG\r\n\x1a\n"


def _run_example(path, out) -> list[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    res = subprocess.run([sys.executable, str(path), "--out", str(out)], capture_output=True, text=True,
                         timeout=600, cwd=str(out), env=env)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    fig = out / f"{path.stem}.png"
    assert lines[-1] == f"figure: {fig}" and fig.read_bytes()[:8] == PNG and fig.stat().st_size > 20_000
    return lines


def _cli_json(*args: str) -> dict:
    res = run_cli(*args, "--json", timeout=600)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_there_are_numbered_examples_each_with_a_title_a_sentence_and_features():
    assert len(EXAMPLES) >= 2
    for path in EXAMPLES:
        doc = path.read_text(encoding="utf-8").split('"""')[1].strip().splitlines()
        assert doc[0] and not doc[1] and doc[2].endswith(".") and "Features:" in doc, path.name


def test_run_and_plot_prints_what_run_json_says(tmp_path):
    lines = _run_example(ROOT / "examples" / "01_run_and_plot.py", tmp_path)
    passage = str(scene_path("two_ellipses_passage"))
    for line, args in zip(lines[:2], ((), ("--set", "field.boundary_layer=0")), strict=True):
        s = _cli_json("run", passage, *args)
        end = (f"reached the goal at {s['time_to_goal']:.2f} s" if s["reached_goal"]
               else f"{s['end_reason']} at {s['duration']:.2f} s")
        assert line.endswith(f": {end}, {s['switch_count']} switches, min clearance {s['min_clearance']:.3f} m"), line
    assert "reached the goal" in lines[0] and "timeout" in lines[1]  # Fig 8b passes, Fig 8a stalls


def test_sweep_and_learn_prints_what_sweep_and_learn_json_say(tmp_path):
    lines = _run_example(ROOT / "examples" / "02_sweep_and_learn.py", tmp_path)
    s = _cli_json("sweep", str(scene_path("two_ellipses_passage")), "--grid", "10", "--headings", "2", "--quiet")
    assert lines[0] == (f"sweep: {s['starts']} starts, {100 * s['reached_share']:.1f}% reached the goal, "
                        f"{100 * s['entered_share']:.1f}% entered a zone, median time to goal "
                        f"{s['time_to_goal_median']:.2f} s")
    m = _cli_json("learn", str(scene_path("paper_fig9")), "--starts", "4", "--quiet")
    printed = {ln.split(":")[0]: ln for ln in lines[1:-1]}
    assert set(printed) == set(m["config"]["models"])
    for kind, line in printed.items():
        got = re.search(r"test angle error ([\d.]+)°, mean deviation from the teacher ([\d.]+) m, goal (\w+)", line)
        assert got, line
        assert got[1] == f"{m[kind]['test_angle_error_deg']:.2f}" and got[2] == f"{m[kind]['mean_deviation']:.3f}"
        assert got[3] == ("reached" if m[kind]["reached_goal"] else "missed")
    assert float(printed["vfb"].split("teacher ")[1].split(" m")[0]) < float(printed["pbg"].split("teacher ")[1].split(" m")[0])


def _notebook_as_script(path) -> str:
    """The notebook's code cells as one script that prints each cell's last expression, as Jupyter shows it."""
    import ast

    out = []
    for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        if cell["cell_type"] != "code":
            continue
        tree = ast.parse("".join(cell["source"]))
        if tree.body and isinstance(tree.body[-1], ast.Expr):  # shown unless None, as Jupyter does
            show = ast.parse("_shown = None\nif _shown is not None:\n    print(repr(_shown))").body
            show[0].value = tree.body[-1].value
            tree.body[-1:] = show
        out.append(ast.unparse(ast.fix_missing_locations(tree)))
    return "\n\n".join(out)


def test_the_notebook_runs_top_to_bottom_and_stores_no_stale_outputs():
    nb = ROOT / "examples" / "03_notebook.ipynb"
    cells = json.loads(nb.read_text(encoding="utf-8"))["cells"]
    assert all(c["outputs"] == [] and c["execution_count"] is None for c in cells if c["cell_type"] == "code")
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""), "MPLBACKEND": "Agg"}
    res = subprocess.run([sys.executable, "-c", _notebook_as_script(nb)], capture_output=True, text=True,
                         timeout=600, cwd=str(ROOT), env=env)
    assert res.returncode == 0, res.stderr
    shown = res.stdout.splitlines()
    s = _cli_json("run", str(scene_path("two_ellipses_passage")))
    assert shown[0].startswith("RunResult(two_ellipses_passage: reached the goal at") and \
        f"{s['switch_count']} switches" in shown[0]
    both = eval(shown[1], {"__builtins__": {}})  # noqa: S307  (a dict of numbers the notebook displayed)
    assert both["reached_goal"] == (True, False) and both["switch_count"][0] == s["switch_count"]
    assert shown[2].startswith("SweepResult(two_ellipses_passage: ") and "entered" in shown[2]
    devs = eval(shown[3], {"__builtins__": {}})  # noqa: S307
    assert set(devs) == {"pbg", "vfb"} and devs["vfb"] < devs["pbg"]

"""``ispace-viz sweep``: strict JSON summary, progress bar, the saved map, clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ispace_viz.commands.sweep import MAP_KEYS
from tests.conftest import run_cli, scene_path

#: The slow tier (tests/conftest.py): `ispace-viz sweep` in a subprocess.
pytestmark = pytest.mark.slow


def _strict(text: str) -> dict:
    def reject(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=reject)


def test_sweep_json_and_map(tmp_path):
    out = tmp_path / "map.npz"
    r = run_cli("sweep", str(scene_path("two_ellipses_passage")), "--grid", "5", "--headings", "2",
                "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = _strict(r.stdout)
    for key in ("starts", "reached_share", "entered_share", "min_clearance", "robot_steps", "seconds"):
        assert key in s
    assert s["grid"] == 5 and s["headings"] == 2 and s["starts"] == 2 * s["free_cells"] > 0
    assert 0 <= s["reached_share"] <= 1 and 0 <= s["entered_share"] <= 1
    assert abs(sum(s["end_shares"].values()) - 1) < 1e-12
    assert s["robot_steps"] > s["starts"] and s["seconds"] > 0
    assert "sweep [" in r.stderr and "100.0%" in r.stderr  # progress bar on stderr only

    with np.load(out, allow_pickle=False) as m:
        assert set(MAP_KEYS) <= set(m.files)
        M = s["starts"]
        assert m["starts"].shape == (M, 3) and m["reached"].shape == (M,)
        assert m["free"].shape == (5, 5) and m["headings"].shape == (2,)
        assert np.isclose(m["reached"].mean(), s["reached_share"])
        assert np.isclose(m["min_clearance"].min(), s["min_clearance"])
        assert int(m["steps"].sum()) == s["robot_steps"]
        rm = m["reached_map"]
        assert np.all(np.isnan(rm[~m["free"]])) and np.all((rm[m["free"]] >= 0) & (rm[m["free"]] <= 1))
        # The map's per-cell share is the mean over that cell's headings.
        i, j = m["index"][0, :2]
        same = (m["index"][:, 0] == i) & (m["index"][:, 1] == j)
        assert np.isclose(rm[i, j], m["reached"][same].mean())
        assert "two_ellipses_passage" in str(m["scene_toml"])


def test_sweep_text_summary_and_bad_input(tmp_path):
    r = run_cli("sweep", str(scene_path("single_ellipse")), "--grid", "4", "--headings", "1", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "goal reached" in r.stdout and "robot-steps" in r.stdout
    assert r.stderr == ""
    bad = run_cli("sweep", str(scene_path("single_ellipse")), "--grid", "0")
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0 and "--grid" in bad.stderr
    bad = run_cli("sweep", str(scene_path("single_ellipse")), "--out", str(tmp_path / "x.csv"))
    assert bad.returncode == 2 and "--out" in bad.stderr
    missing = run_cli("sweep", str(tmp_path / "nope.toml"))
    assert missing.returncode == 2 and "nope.toml" in missing.stderr

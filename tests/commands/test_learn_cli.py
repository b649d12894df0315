"""``ispace-viz learn``: table, strict JSON, --out folder, one-line errors (exit 2)."""

from __future__ import annotations

import json

import pytest

from ispace_viz.learn.storage import load_result
from ispace_viz.learn.teachers import TEACHERS
from tests.conftest import run_cli, scene_path

#: The slow tier (tests/conftest.py): `ispace-viz learn` in a subprocess.
pytestmark = pytest.mark.slow


def test_learn_json_and_out(tmp_path):
    out = tmp_path / "fig9"
    p = run_cli("learn", str(scene_path("paper_fig9")), "--starts", "3", "--json", "--out", str(out))
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)  # exactly one strict JSON object
    assert {"scene", "teacher", "pbg", "vfb"} <= set(m) and m["scene"] == "paper_fig9"
    assert m["teacher"]["starts"] == 3 and m["teacher"]["style"] == "sliding"
    for k in ("pbg", "vfb"):
        for key in ("train_angle_error_deg", "test_angle_error_deg", "mean_deviation", "max_deviation",
                    "reached_goal", "entered_zone", "min_clearance", "heading_tv", "fit_seconds"):
            assert key in m[k]
    assert "[100%] done" in p.stderr  # the progress line
    back = load_result(out)
    assert back.metrics == m


def test_learn_table_uses_scene_learn_table(tmp_path):
    text = scene_path("symmetric_pair").read_text().replace('teacher = "sliding"', 'teacher = "keep-right"')
    text = text.replace("starts = 8", "starts = 2")
    f = tmp_path / "kr.toml"
    f.write_text(text)
    p = run_cli("learn", str(f), "--quiet")
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""
    assert "teacher  keep-right: 2 runs" in p.stdout
    for row in ("test angle error", "mean deviation m", "goal reached", "zone entered", "heading TV rad", "timings"):
        assert row in p.stdout


def test_learn_bad_input_is_one_line_exit_2(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(scene_path("symmetric_pair").read_text().replace("starts = 8", "starts = 0"))
    cases = [
        (("learn", str(f)), f"{f}: learn.starts: must be an integer"),
        (("learn", str(scene_path("symmetric_pair")), "--J", "1"), "--J: must be an integer ≥ 2"),
        (("learn", str(scene_path("symmetric_pair")), "--noise", "-0.1"), "--noise: must be a non-negative"),
        (("learn", str(tmp_path / "none.toml")), "none.toml: no such file"),
        (("learn", str(scene_path("symmetric_pair")), "--out", str(f / "sub")), "--out: "),
        (("learn", str(scene_path("symmetric_pair")), "--teacher", "wander"), "invalid choice: 'wander'"),
    ]
    for args, expected in cases:
        p = run_cli(*args)
        assert p.returncode == 2, (args, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and expected in lines[0], (args, p.stderr)
        assert p.stdout == ""


def test_learn_all_teachers_json(tmp_path):
    p = run_cli("learn", str(scene_path("symmetric_pair")), "--teacher", "all", "--starts", "1", "--json", "--quiet",
                "--out", str(tmp_path / "all"))
    assert p.returncode == 0, p.stderr
    cmp = json.loads(p.stdout)
    assert set(cmp["teachers"]) == set(TEACHERS) >= {"sliding", "far", "close", "keep-right", "keep-left"}
    assert set(cmp["cross_deviation"]["vfb"]["far"]) == set(cmp["teachers"])
    assert cmp["teachers"]["far"]["teacher"]["style"] == "far"
    assert load_result(tmp_path / "all" / "close").config.teacher == "close"



def test_learn_models_option(tmp_path):
    """--models fits and replays exactly the selected models; the folder loads back with them."""
    out = tmp_path / "three"
    p = run_cli("learn", str(scene_path("symmetric_pair")), "--starts", "2", "--models", "pbg,pbg-shared,vfb",
                "--json", "--quiet", "--out", str(out))
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)
    assert m["config"]["models"] == ["pbg", "pbg-shared", "vfb"]
    assert m["pbg-shared"]["n_params"] == 1 + 5 and m["pbg"]["n_params"] == 1 + 16 * 5
    back = load_result(out)
    assert list(back.models) == ["pbg", "pbg-shared", "vfb"] and (out / "pbg-shared.npz").is_file()
    p = run_cli("learn", str(scene_path("symmetric_pair")), "--starts", "1", "--models", "pbg-shared", "--quiet",
                "--out", str(tmp_path / "one"))
    assert p.returncode == 0, p.stderr
    assert "PBG-shared" in p.stdout and " VFB" not in p.stdout
    one = load_result(tmp_path / "one")
    assert list(one.replays) == ["pbg-shared"] and one.vfb is None and not (tmp_path / "one" / "vfb.npz").exists()
    p = run_cli("learn", str(scene_path("symmetric_pair")), "--models", "pbg,svm")
    assert p.returncode == 2 and "--models: unknown model 'svm'" in p.stderr

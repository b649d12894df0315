"""``ispace-viz encounter`` and ``run --json`` on a walker scene: JSON shape and one-line errors."""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_cli, scene_path

#: The slow tier (tests/conftest.py): `ispace-viz encounter` in a subprocess.
pytestmark = pytest.mark.slow

MODE_KEYS = {"collision_rate", "robot_reached_share", "min_distance_median", "time_to_goal_median"}


def test_encounter_json_shape():
    r = run_cli("encounter", str(scene_path("fig4_two_walkers")), "--trials", "2", "--json", "--quiet")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {"scene", "trials", "none", "default", "habit", "habit_accuracy"} <= set(out)
    assert out["trials"] == 2
    for mode in ("none", "default", "habit"):
        assert MODE_KEYS <= set(out[mode])
        assert 0.0 <= out[mode]["collision_rate"] <= 1.0


def test_encounter_bad_input_is_one_line_exit_2():
    r = run_cli("encounter", str(scene_path("fig4_two_walkers")), "--trials", "0")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--trials" in r.stderr
    r = run_cli("encounter", str(scene_path("corridor")))
    assert r.returncode == 2 and "walker" in r.stderr and r.stderr.count("\n") == 1


def test_run_json_on_a_walker_scene_adds_walkers():
    r = run_cli("run", str(scene_path("fig4_two_walkers")), "--json", "--set", 'space.predict="none"')
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert isinstance(out["collision"], bool)
    assert len(out["walkers"]) == 1 and {"reached_goal", "min_distance"} <= set(out["walkers"][0])
    assert out["reached_goal"]

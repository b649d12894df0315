"""``ispace-viz check``: every problem of a scene file is one line (file and key), exit 2; a mistake
that other checks depend on is still one line, not a cascade."""

from __future__ import annotations

import pytest

from ispace_viz.scene import SceneError, loads_scene
from tests.conftest import run_cli
from tests.test_scene import BASE

pytestmark = pytest.mark.slow  # ispace-viz in a subprocess (tests/conftest.py, rule 2)

#: Three mistakes in different tables, none read by another's check.
THREE = {"speed = 0.5": 'speed = "fast"', "dt = 0.01": "dt = -0.01", "axes = [0.8, 0.5]": "axes = [0.8, -0.5]"}
THREE_KEYS = ("robot.speed: must be a number", "obstacle[1].axes: must be two positive numbers",
              "sim.dt: must be positive")


def edited(changes: dict[str, str]) -> str:
    text = BASE
    for old, new in changes.items():
        assert old in text
        text = text.replace(old, new, 1)
    return text


def error_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.strip()]


def test_three_independent_problems_are_three_lines(tmp_path):
    path = tmp_path / "three.toml"
    path.write_text(edited(THREE))
    res = run_cli("check", str(path))
    assert res.returncode == 2 and res.stdout == "" and "Traceback" not in res.stderr
    lines = error_lines(res.stderr)
    assert len(lines) == 3, lines
    for line, key in zip(lines, THREE_KEYS, strict=True):  # in the order the tables are checked
        assert line.startswith(f"error: {path}: ") and key in line


def test_run_prints_the_same_lines_and_the_loader_raises_the_first(tmp_path):
    path = tmp_path / "three.toml"
    path.write_text(edited(THREE))
    res = run_cli("run", str(path), "--json")
    assert res.returncode == 2 and res.stdout == ""
    assert error_lines(res.stderr) == error_lines(run_cli("check", str(path)).stderr)
    with pytest.raises(SceneError) as exc:
        loads_scene(edited(THREE), "three.toml")
    assert exc.value.key == "robot.speed" and "\n" not in str(exc.value)
    assert [p.key for p in exc.value.problems] == ["robot.speed", "obstacle[1].axes", "sim.dt"]


def test_a_good_file_and_a_bad_one_and_the_learn_values(tmp_path):
    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text(BASE)
    bad.write_text(edited({"speed = 0.5": "speed = -1"}) + '\n[learn]\nteacher = "bogus"\nZ = 1\n')
    res = run_cli("check", str(good), str(bad))
    assert res.returncode == 2 and res.stdout.splitlines() == [f"ok: {good}: 't', 2 zone(s), room 10×8 m"]
    lines = error_lines(res.stderr)
    assert [ln.split(": ")[2] for ln in lines] == ["robot.speed", "learn.teacher", "learn.Z"], lines
    assert all(f"{bad}: " in ln for ln in lines)


@pytest.mark.parametrize("changes, key", [
    ({"speed = 0.5": 'speed = "fast"\nmin_speed = 0.8'}, "robot.speed"),  # min_speed ≤ speed not judged
    ({"start = [1.0, 1.0]": "start = [11.0, 1.0]"}, "robot.start"),  # outside: not also "near the wall"
    ({"size = [10.0, 8.0]": "size = [10.0]"}, "room.size"),  # nothing is judged against the room
    ({"[goal]\nposition = [9.0, 7.0]\ntolerance = 0.15": ""}, "goal"),  # no [goal]: not also goal.position
    ({'name = "t"': 'name = "t"\nrobot = 5',
      "[robot]\nstart = [1.0, 1.0]\nheading_deg = 0.0\nwheelbase = 0.5\nspeed = 0.5": ""}, "robot"),
    ({"center = [2.0, 6.0]": "centre = [2.0, 6.0]"}, "obstacle[1].centre"),  # a typo is not also "missing"
    ({"dt = 0.01": "dt = 1e-300"}, "sim.dt"),  # too small: the step count is not judged
])
def test_a_problem_that_others_depend_on_is_one_line(changes, key):
    with pytest.raises(SceneError) as exc:
        loads_scene(edited(changes), "x.toml")
    assert [p.key for p in exc.value.problems] == [key]

"""The [[walker]] and [space] tables: values, defaults, one-line errors naming the key."""

from __future__ import annotations

import pytest

from ispace_viz.scene import SceneError, loads_scene, scene_to_toml

BASE = """
[room]
size = [12.0, 4.0]
[robot]
start = [1.0, 2.0]
[goal]
position = [11.0, 2.0]
[[obstacle]]
center = [6.0, 3.2]
axes = [0.6, 0.4]
"""


def load(extra: str):
    return loads_scene(BASE + extra, "x.toml").scene


def test_walker_defaults_and_robot_radius():
    s = load('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\n')
    w = s.walkers[0]
    assert (w.speed, w.habit, w.axes, w.radius) == (0.6, "keep-left", (0.6, 0.4), 0.25)
    assert s.robot.radius == 0.3
    assert s.space.predict == "none" and s.space.horizon == 3.0
    assert load("").walkers == ()


def test_round_trip():
    s = load('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nhabit = "far"\nspeed = 0.7\n'
             '[space]\npredict = "default"\nhorizon = 2.5\n')
    back = loads_scene(scene_to_toml(s), "y.toml").scene
    assert back.walkers == s.walkers and back.space == s.space and back.robot.radius == s.robot.radius


@pytest.mark.parametrize("extra, key, words", [
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nhabit = "keep_left"\n', "walker[0].habit",
     "did you mean 'keep-left'"),
    ('[[walker]]\nstart = [6.0, 3.2]\ngoal = [1.0, 2.0]\n', "walker[0].start", "inside the security ellipse of obstacle[0]"),
    ('[[walker]]\nstart = [13.0, 2.0]\ngoal = [1.0, 2.0]\n', "walker[0].start", "outside the room"),
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 9.0]\n', "walker[0].goal", "outside the room"),
    ('[[walker]]\nstart = [1.2, 2.0]\ngoal = [5.0, 2.0]\n', "walker[0].start", "overlaps the robot"),
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nradius = 0.5\n', "walker[0].radius", "must fit inside"),
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nspeeed = 1\n', "walker[0].speeed", "did you mean 'speed'"),
    ('[[walker]]\ngoal = [1.0, 2.0]\n', "walker[0].start", "missing required key"),
    ('[space]\npredict = "habits"\n', "space.predict", "did you mean 'habit'"),
    ('[space]\nhorizon = -1\n', "space.horizon", "≥ 0"),
])
def test_bad_walker_tables_are_one_line_naming_the_key(extra, key, words):
    with pytest.raises(SceneError) as e:
        load(extra)
    msg = str(e.value)
    assert msg.startswith(f"x.toml: {key}: ") and words in msg and "\n" not in msg
    assert e.value.problems == (e.value,)


# ---- walkers from trajectories, waypoints, reactive = false -------------------------------------

def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def load_in(tmp_path, extra: str):
    scene_file = _write(tmp_path / "s.toml", BASE + extra)
    from ispace_viz.scene import load_scene

    return load_scene(scene_file).scene


def test_trajectory_walker_from_a_file_relative_to_the_scene(tmp_path):
    (tmp_path / "crowds").mkdir()
    _write(tmp_path / "crowds" / "w.csv", "t,x,y\n0,11,2\n2.5,8,2.2\n5,6,3.5\n")
    s = load_in(tmp_path, '[[walker]]\ntrajectory = "crowds/w.csv"\nradius = 0.2\naxes = [0.5, 0.3]\n')
    w = s.walkers[0]
    assert w.scripted and not w.reactive
    assert w.start == (11.0, 2.0) and w.goal == (6.0, 3.5)
    assert w.track.t == (0.0, 2.5, 5.0) and (w.radius, w.axes) == (0.2, (0.5, 0.3))
    length = ((3 ** 2 + 0.2 ** 2) ** 0.5 + (2 ** 2 + 1.3 ** 2) ** 0.5)
    assert w.speed == pytest.approx(length / 5.0)
    back = loads_scene(scene_to_toml(s), "y.toml").scene  # written back as the resolved file
    assert back.walkers == s.walkers


def test_trajectory_file_with_an_id_column_and_extra_columns(tmp_path):
    _write(tmp_path / "crowd.csv", "id,t,x,y,vx\n0,0,11,2,0\n1,0,11,1,0\n0,1,10,2,0\n1,1,10,1.2,0\n")
    s = load_in(tmp_path, '[[walker]]\ntrajectory = "crowd.csv"\nagent = 1\n'
                          '[[walker]]\ntrajectory = "crowd.csv"\nagent = "0"\n')
    assert s.walkers[0].track.y == (1.0, 1.2) and s.walkers[1].track.y == (2.0, 2.0)


def test_waypoints_and_reactive(tmp_path):
    s = load(' [[walker]]\nstart = [11.0, 2.0]\nwaypoints = [[8.0, 1.0], [4.0, 1.0], [1.0, 2.0]]\nreactive = false\n')
    w = s.walkers[0]
    assert w.goal == (1.0, 2.0) and w.via == ((8.0, 1.0), (4.0, 1.0)) and not w.reactive and not w.scripted
    assert w.route == ((8.0, 1.0), (4.0, 1.0), (1.0, 2.0))
    back = loads_scene(scene_to_toml(s), "y.toml").scene
    assert back.walkers == s.walkers


@pytest.mark.parametrize("csv, words", [
    ("t,x\n0,1\n", "missing column 'y'"),
    ("time,x,y\n0,1,2\n", "missing column 't'"),
    ("t,x,y\n0,11,2\n1,10,2\n1,9,2\n", "line 4: t = 1 s does not increase (after 1 s)"),
    ("t,x,y\n0,11,2\n1,nan,2\n", "line 3: x = nan is not a finite number"),
    ("t,x,y\n0,11,2\n1,ten,2\n", "line 3: x = 'ten' is not a number"),
    ("t,x,y\n0,11,2\n1,13,2\n", "sample 2 (t = 1 s) at (13, 2) is outside the room"),
    ("t,x,y\n", "no samples"),
    ("", "empty file"),
    ("id,t,x,y\n0,0,11,2\n", "has an id column: give the walker's agent (one of 0)"),
])
def test_bad_trajectory_files_are_one_line_naming_file_and_key(tmp_path, csv, words):
    _write(tmp_path / "bad.csv", csv)
    with pytest.raises(SceneError) as e:
        load_in(tmp_path, '[[walker]]\ntrajectory = "bad.csv"\n')
    msg = str(e.value)
    assert msg.startswith(f"{tmp_path / 's.toml'}: walker[0].trajectory: bad.csv: "), msg
    assert words in msg and "\n" not in msg


@pytest.mark.parametrize("extra, key, words", [
    ('[[walker]]\ntrajectory = "nofile.csv"\n', "walker[0].trajectory", "nofile.csv: no such file"),
    ('[[walker]]\ntrajectory = "ok.csv"\nspeed = 1.0\n', "walker[0].speed", "takes its path from the file"),
    ('[[walker]]\ntrajectory = "ok.csv"\nagent = 3\n', "walker[0].trajectory", "has no id column"),
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nwaypoints = [[5.0, 1.0]]\n', "walker[0].goal",
     "exactly one of goal and waypoints"),
    ('[[walker]]\nstart = [11.0, 2.0]\nwaypoints = [[5.0, 9.0], [1.0, 2.0]]\n', "walker[0].waypoints[0]", "outside the room"),
    ('[[walker]]\nstart = [11.0, 2.0]\nwaypoints = [5.0, 1.0]\n', "walker[0].waypoints", "list of points"),
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nreactive = "no"\n', "walker[0].reactive", "true or false"),
    ('[[walker]]\nstart = [11.0, 2.0]\ngoal = [1.0, 2.0]\nagent = 1\n', "walker[0].agent", "only with trajectory"),
    ('[[walker]]\nstart = [11.0, 2.0]\n', "walker[0].goal", "missing required key"),
])
def test_bad_file_walker_tables(tmp_path, extra, key, words):
    _write(tmp_path / "ok.csv", "t,x,y\n0,11,2\n1,10,2\n")
    with pytest.raises(SceneError) as e:
        load_in(tmp_path, extra)
    msg = str(e.value)
    assert f": {key}: " in msg and words in msg and "\n" not in msg, msg


def test_cli_check_names_the_bad_file(tmp_path):
    from tests.conftest import run_cli

    _write(tmp_path / "bad.csv", "t,x,y\n0,11,2\n0.5,inf,2\n")
    scene_file = _write(tmp_path / "s.toml", BASE + '[[walker]]\ntrajectory = "bad.csv"\n')
    r = run_cli("run", str(scene_file), "--json")
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "walker[0].trajectory: bad.csv: line 3: x = inf is not a finite number" in lines[0]

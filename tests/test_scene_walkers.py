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

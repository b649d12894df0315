"""Scene files: every validation rule gives one line naming the file and the key, exit code 2."""

from __future__ import annotations

import pytest

from ispace_viz.scene import SceneError, apply_overrides, load_scene, loads_scene, scene_to_toml
from tests.conftest import SCENES, run_cli

BASE = """
name = "t"
[room]
size = [10.0, 8.0]
[robot]
start = [1.0, 1.0]
heading_deg = 0.0
wheelbase = 0.5
speed = 0.5
[goal]
position = [9.0, 7.0]
tolerance = 0.15
[[obstacle]]
center = [5.0, 4.0]
axes = [1.2, 0.6]
angle_deg = 30.0
[[obstacle]]
center = [2.0, 6.0]
axes = [0.8, 0.5]
[field]
q = "auto"
boundary_layer = 0.3
[controller]
law = "saturated"
amplitude_deg = 90.0
epsilon = 0.05
[sim]
dt = 0.01
duration = 60.0
"""

# (replace this, with this) → expected "key: message" fragment
CASES = {
    "unknown_key": ("wheelbase = 0.5", "wheelbse = 0.5", "robot.wheelbse: unknown key (did you mean 'wheelbase'?)"),
    "unknown_table": ("[sim]", "[simulation]", "simulation: unknown key (did you mean 'sim'?)"),
    "wrong_type": ("speed = 0.5", 'speed = "fast"', "robot.speed: must be a number"),
    "nonpositive_size": ("size = [10.0, 8.0]", "size = [0.0, 8.0]", "room.size: must be two positive numbers"),
    "nonpositive_axes": ("axes = [0.8, 0.5]", "axes = [0.8, -0.5]", "obstacle[1].axes: must be two positive numbers"),
    "start_outside": ("start = [1.0, 1.0]", "start = [11.0, 1.0]", "robot.start: [11.0, 1.0] is outside the room"),
    "goal_outside": ("position = [9.0, 7.0]", "position = [9.0, -0.5]", "goal.position: [9.0, -0.5] is outside the room"),
    "start_in_zone": ("start = [1.0, 1.0]", "start = [5.1, 4.0]", "robot.start: [5.1, 4.0] is inside the security ellipse of obstacle[0]"),
    "goal_in_zone": ("position = [9.0, 7.0]", "position = [2.0, 6.1]", "goal.position: [2.0, 6.1] is inside the security ellipse of obstacle[1]"),
    "q_too_big": ('q = "auto"', "q = 1.5", 'field.q: must be "auto" or a number in (0, 1)'),
    "q_zero": ('q = "auto"', "q = 0", 'field.q: must be "auto" or a number in (0, 1)'),
    "dt_zero": ("dt = 0.01", "dt = 0.0", "sim.dt: must be positive"),
    "dt_negative": ("dt = 0.01", "dt = -0.01", "sim.dt: must be positive"),
    "missing_key": ("position = [9.0, 7.0]", "", "goal.position: missing required key"),
    "bad_law": ('law = "saturated"', 'law = "saturate"', "controller.law: must be one of saturated, paper (did you mean 'saturated'?)"),
    "bad_toml": ("[sim]", "[sim", "not valid TOML"),
    "min_speed_above_speed": ("speed = 0.5", "speed = 0.5\nmin_speed = 0.8", "robot.min_speed: must not exceed robot.speed"),
    "tolerance_covers_start": ("tolerance = 0.15", "tolerance = 1e300", "goal.tolerance: 1e+300 m: the start is already within it of the goal"),
    "zone_outside_room": ("center = [2.0, 6.0]", "center = [14.0, 6.0]", "obstacle[1].center: [14.0, 6.0]: the security ellipse lies outside the room"),
    "tiny_axes": ("axes = [0.8, 0.5]", "axes = [1e-300, 1e-300]", "obstacle[1].axes: must be at least 0.001 m each"),
    "tiny_wheelbase": ("wheelbase = 0.5", "wheelbase = 1e-300", "robot.wheelbase: must be at least 0.001"),
    "tiny_dt": ("dt = 0.01", "dt = 1e-300", "sim.dt: must be at least 1e-05"),
    "too_many_steps": ("duration = 60.0", "duration = 1e9", "sim.duration: 1e+09 s at dt 0.01 s is over 10,000,000 steps"),
    "dt_over_duration": ("duration = 60.0", "duration = 0.001", "sim.dt: must not exceed sim.duration"),
    "negative_delta": ("boundary_layer = 0.3", "boundary_layer = -1", "field.boundary_layer: must be ≥ 0"),
    "start_in_wall_margin": ("start = [1.0, 1.0]", "start = [0.2, 1.0]", "robot.start: [0.2, 1.0] is closer than room.wall_margin (0.25 m) to the left wall"),
    "goal_in_wall_margin": ("position = [9.0, 7.0]", "position = [9.0, 7.9]", "goal.position: [9.0, 7.9] is closer than room.wall_margin (0.25 m) to the top wall"),
    "walls_not_bool": ("size = [10.0, 8.0]", "size = [10.0, 8.0]\nwalls = 1", "room.walls: must be true or false (got 1)"),
    "negative_margin": ("size = [10.0, 8.0]", "size = [10.0, 8.0]\nwall_margin = -0.1", "room.wall_margin: must be ≥ 0"),
    "guard_not_bool": ("epsilon = 0.05", "epsilon = 0.05\nguard = \"yes\"", "controller.guard: must be true or false"),
}


def write_case(tmp_path, name):
    old, new, _ = CASES[name]
    assert old in BASE
    path = tmp_path / f"{name}.toml"
    path.write_text(BASE.replace(old, new, 1))
    return path


@pytest.mark.parametrize("name", CASES)
def test_validation_rule_in_process(tmp_path, name):
    path = write_case(tmp_path, name)
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: ")
    assert CASES[name][2] in msg
    assert "\n" not in msg
    assert exc.value.problems == (exc.value,)  # one mistake is one problem: no follow-on lines


@pytest.mark.parametrize("name", ["unknown_key", "nonpositive_axes", "start_in_zone", "q_too_big", "dt_zero", "bad_toml"])
@pytest.mark.slow
def test_validation_rule_cli_exit_2_one_line(tmp_path, name):
    path = write_case(tmp_path, name)
    for cmd in (["check", str(path)], ["run", str(path), "--json"]):
        res = run_cli(*cmd)
        assert res.returncode == 2
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and CASES[name][2] in lines[0] and str(path) in lines[0]
        assert "Traceback" not in res.stderr and res.stdout == ""


@pytest.mark.slow
def test_valid_base_and_overlapping_zones_refused(tmp_path):
    """Overlapping security zones break the no-entry guarantee (docs/maths.md §From every start):
    refused with one line naming both zones, by the loader and by `check` (exit 2)."""
    ok = loads_scene(BASE, "base.toml")
    assert ok.warnings == () and len(ok.scene.obstacles) == 2
    overlap = BASE.replace("center = [2.0, 6.0]", "center = [5.5, 4.2]")
    with pytest.raises(SceneError) as e:
        loads_scene(overlap, "overlap.toml")
    assert "obstacle[0]" in str(e.value) and "obstacle[1]" in str(e.value) and "overlap" in str(e.value)
    path = tmp_path / "overlap.toml"
    path.write_text(overlap)
    res = run_cli("check", str(path))
    assert res.returncode == 2 and "overlap" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_name_defaults_to_file_stem(tmp_path):
    path = tmp_path / "my_room.toml"
    path.write_text(BASE.replace('name = "t"', ""))
    assert load_scene(path).scene.name == "my_room"


def test_overrides_parse_toml_values_and_are_validated():
    data = {"field": {"q": "auto"}, "obstacle": [{"center": [1, 1], "axes": [1, 1]}]}
    out = apply_overrides(data, ["field.boundary_layer=0", "controller.law=paper", "obstacle.0.axes=[1.5,0.4]"])
    assert out["field"]["boundary_layer"] == 0 and out["controller"]["law"] == "paper"
    assert out["obstacle"][0]["axes"] == [1.5, 0.4] and data["obstacle"][0]["axes"] == [1, 1]
    with pytest.raises(SceneError, match="no element 5"):
        apply_overrides(data, ["obstacle.5.axes=[1,1]"])
    for bad in ("obstacle.-1.axes=[1,1]", "obstacle.x.axes=[1,1]"):
        with pytest.raises(SceneError, match="is not an index"):
            apply_overrides(data, [bad])
    with pytest.raises(SceneError, match="field.q"):
        loads_scene(BASE, "x.toml", ["field.q=2"])


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_shipped_scenes_are_valid_and_round_trip(path):
    loaded = load_scene(path)
    again = loads_scene(scene_to_toml(loaded.scene), "roundtrip.toml")
    assert len(again.scene.obstacles) == len(loaded.scene.obstacles)
    for a, b in zip(again.scene.obstacles, loaded.scene.obstacles, strict=True):
        assert a.center == b.center and (a.a, a.b, a.body_a, a.body_b) == (b.a, b.b, b.body_a, b.body_b)
        assert abs(a.angle - b.angle) < 1e-12
    assert again.scene.robot == loaded.scene.robot and again.scene.goal == loaded.scene.goal
    assert again.scene.field == loaded.scene.field and again.scene.sim == loaded.scene.sim
    assert again.scene.walls == loaded.scene.walls and again.scene.controller == loaded.scene.controller


def test_zone_crossing_a_wall_is_an_error_with_walls_and_a_warning_without():
    text = BASE.replace("center = [2.0, 6.0]", "center = [0.3, 6.0]")
    with pytest.raises(SceneError) as exc:
        loads_scene(text, "wall.toml")
    msg = str(exc.value)
    assert msg.startswith("wall.toml: obstacle[1].center: ") and "left wall's margin line" in msg and "\n" not in msg
    open_plane = text.replace("size = [10.0, 8.0]", "size = [10.0, 8.0]\nwalls = false")
    loaded = loads_scene(open_plane, "wall.toml")
    assert any("obstacle[1]: the security ellipse crosses a room wall" in w for w in loaded.warnings)


def test_wall_margin_rules():
    near = BASE.replace("center = [2.0, 6.0]", "center = [2.0, 7.05]")  # 0.45 m below the top wall
    assert loads_scene(near, "m.toml").scene.walls.margin == 0.25
    with pytest.raises(SceneError, match=r"obstacle\[1\].center: .*top wall's margin line \(room.wall_margin = 0.6 m\)"):
        loads_scene(near.replace("size = [10.0, 8.0]", "size = [10.0, 8.0]\nwall_margin = 0.6"), "m.toml")
    with pytest.raises(SceneError, match="room.wall_margin: 5 m leaves no floor"):
        loads_scene(BASE.replace("size = [10.0, 8.0]", "size = [10.0, 8.0]\nwall_margin = 5.0"), "m.toml")
    # the default margin keeps every start and goal ≥ 0.5 m from the walls valid
    for pos in ("[0.5, 0.5]", "[9.5, 7.5]"):
        assert loads_scene(BASE.replace("start = [1.0, 1.0]", f"start = {pos}"), "m.toml")
    off = BASE.replace("size = [10.0, 8.0]", "size = [10.0, 8.0]\nwalls = false")
    assert not loads_scene(off, "m.toml").scene.walls.enabled
    assert not loads_scene(off, "m.toml").scene.build_field().walls


@pytest.mark.slow
def test_check_validates_the_learn_table_values(tmp_path):
    path = tmp_path / "learn.toml"
    path.write_text(BASE + '\n[learn]\nteacher = "bogus"\n')
    res = run_cli("check", str(path))
    assert res.returncode == 2 and f"{path}: learn.teacher" in res.stderr and "Traceback" not in res.stderr

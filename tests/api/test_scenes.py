"""ispace_viz.api.scenes and the package's lazy names: load, change like --set, validate again."""

from __future__ import annotations

import subprocess
import sys

import pytest

import ispace_viz as iv
from ispace_viz import scene as scene_files
from ispace_viz.api import SceneFile, as_scene_file
from ispace_viz.scene import SceneError
from tests.conftest import ROOT, scene_path

PASSAGE = scene_path("two_ellipses_passage")


def test_a_change_is_the_same_scene_as_the_same_set_on_the_command_line():
    sf = iv.load_scene(PASSAGE)
    cli = scene_files.load_scene(PASSAGE, ["field.boundary_layer=0", "obstacle.0.axes=[1.5, 0.4]",
                                           "controller.law='paper'"])
    mapping = sf.with_({"field.boundary_layer": 0, "obstacle.0.axes": [1.5, 0.4], "controller.law": "paper"})
    strings = sf.with_("field.boundary_layer=0", "obstacle.0.axes=[1.5, 0.4]", "controller.law='paper'")
    assert mapping.scene == cli.scene == strings.scene
    assert mapping.scene.field.boundary_layer == 0 and mapping.scene.obstacles[0].a == 1.5
    assert iv.load_scene(PASSAGE, "field.boundary_layer=0").scene == scene_files.load_scene(
        PASSAGE, ["field.boundary_layer=0"]).scene


def test_a_change_leaves_the_original_and_is_validated_like_the_file():
    sf = iv.load_scene(PASSAGE)
    before = sf.scene
    sf.with_({"robot.speed": 0.8})
    assert sf.scene == before and sf.scene.robot.speed == 0.5
    with pytest.raises(SceneError) as e:
        sf.with_({"obstacle.0.axes": [-1, 0.4]})
    assert str(e.value).startswith(str(PASSAGE)) and "obstacle[0].axes" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(SceneError, match=r"^--set: obstacle\.7\.axes: no element 7"):
        sf.with_({"obstacle.7.axes": [1, 1]})
    with pytest.raises(SceneError, match="unknown key"):
        sf.with_({"field.bondary_layer": 0.1})
    with pytest.raises(SceneError, match="expected a mapping"):
        sf.with_(0.3)


def test_a_clamped_boundary_layer_warns_as_the_command_does():
    with pytest.warns(UserWarning, match="field.boundary_layer: 5 m clamped"):
        changed = iv.load_scene(PASSAGE).with_({"field.boundary_layer": 5.0})
    assert any("clamped" in w for w in changed.warnings)


def test_paths_and_loaded_scenes_are_accepted_and_a_bad_file_is_one_line(tmp_path):
    assert as_scene_file(str(PASSAGE)).scene == as_scene_file(scene_files.load_scene(PASSAGE)).scene
    assert isinstance(as_scene_file(PASSAGE), SceneFile) and as_scene_file(PASSAGE).name == "two_ellipses_passage"
    bad = tmp_path / "bad.toml"
    bad.write_text("[room]\nsize = [10, 8]\n[robot]\nstart = [1, 1]\n[goal]\nposition = [9, 7]\n"
                   "[[obstacle]]\ncenter = [5, 4]\naxes = [0, 1]\n")
    with pytest.raises(SceneError, match=r"bad\.toml: obstacle\[0\]\.axes"):
        iv.load_scene(bad)
    with pytest.raises(TypeError, match="expected a scene"):
        iv.run(42)


def test_a_walker_scene_keeps_its_trajectory_files_after_a_change():
    sf = iv.load_scene(scene_path("crowd_streams"))
    changed = sf.with_({"space.horizon": 2.0})
    assert changed.scene.space.horizon == 2.0 and len(changed.scene.walkers) == len(sf.scene.walkers) > 0


def test_to_toml_round_trips():
    sf = iv.load_scene(PASSAGE).with_({"field.boundary_layer": 0.2})
    again = scene_files.loads_scene(sf.to_toml(), "again.toml")
    assert again.scene.field.boundary_layer == 0.2
    for o, p in zip(again.scene.obstacles, sf.scene.obstacles, strict=True):  # angles pass through degrees
        assert o.center == p.center and (o.a, o.b) == (p.a, p.b) and o.angle == pytest.approx(p.angle, abs=1e-12)


def test_learn_is_the_learn_subpackage_and_calling_it_learns():
    import ispace_viz.learn.models as models

    assert callable(iv.learn) and iv.learn.models is models and iv.learn.LearnConfig().starts >= 1
    assert sys.modules["ispace_viz.learn"] is iv.learn
    assert {"load_scene", "run", "sweep", "learn"} <= set(dir(iv))
    with pytest.raises(SceneError, match="^Z: must be an integer"):
        iv.learn(PASSAGE, Z=1)
    with pytest.raises(AttributeError, match="cannot be replaced"):
        iv.learn = len
    assert callable(iv.learn) and iv.learn.__name__ == "ispace_viz.learn"
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        iv.no_such_name  # noqa: B018


@pytest.mark.slow  # a Python subprocess (rule 2)
def test_importing_the_package_imports_nothing_heavy():
    code = ("import sys, ispace_viz as iv; a = set(sys.modules); sc = iv.load_scene('scenes/single_ellipse.toml');"
            " b = set(sys.modules); print(sorted(m for m in a if m.startswith(('numpy', 'ispace_viz.')))); "
            "print(sorted(m for m in b if m.startswith(('matplotlib', 'viser', 'dask', 'ispace_viz.learn', "
            "'ispace_viz.app', 'numba'))))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    first, second = res.stdout.splitlines()
    assert first == "[]"  # `import ispace_viz` alone: not even numpy
    assert second == "[]"  # loading a scene: no plotting, learning, GUI, cluster or compiler

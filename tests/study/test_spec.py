"""Study files: every problem is one line naming the study (or scene) file and the key."""

from __future__ import annotations

import pytest

from ispace_viz.scene import SceneError
from ispace_viz.study.spec import loads_study
from ispace_viz.study.tasks import study_tasks
from tests.conftest import ROOT

FAMILY = """
[family]
count = 2
seed = 1
room = [8.0, 6.0]
zones = [1, 2]
"""
SCENES = '[scenes]\nfiles = ["scenes/single_ellipse.toml"]\n'

BAD = [
    ("sweeep = 1\n" + FAMILY, "sweeep", "unknown key (did you mean 'sweep'?)"),
    (FAMILY.replace("count", "cout"), "family.cout", "did you mean 'count'?"),
    (FAMILY.replace("count = 2\n", ""), "family.count", "missing required key"),
    (FAMILY + SCENES, "scenes", "either [family] or [scenes]"),
    ("name = 'x'\n", "family", "missing: give a [family]"),
    (FAMILY.replace("[1, 2]", "[5, 2]"), "family.zones", "0 ≤ min ≤ max"),
    (FAMILY.replace("[8.0, 6.0]", "[-8.0, 6.0]"), "family.room", "two positive numbers"),
    (FAMILY + "axes = [1.0, 0.5]\n", "family.axes", "min ≤ max"),
    (FAMILY + "[sweep]\ngrid = 0\n", "sweep.grid", "integer in 1..2000"),
    (FAMILY + "[sweep]\nheading = 4\n", "sweep.heading", "did you mean 'headings'?"),
    (FAMILY + '[vary]\n"field.boundary_layer" = 0.3\n', "vary.field.boundary_layer", "non-empty list"),
    (FAMILY + '[vary]\n"field.boundary_layer" = []\n', "vary.field.boundary_layer", "non-empty list"),
    (FAMILY + '[vary]\n"field.boundry_layer" = [0.1]\n', "vary.field.boundry_layer",
     "unknown key (did you mean 'boundary_layer'?)"),
    (FAMILY + '[vary]\n"feild.q" = [0.5]\n', "vary.feild.q", "did you mean 'field'?"),
    (FAMILY + '[vary]\n"field.boundary_layer" = [0.1, -1.0]\n', "vary.field.boundary_layer", "must be ≥ 0"),
    (FAMILY + '[vary]\n"controller.law" = ["saturated", "saturate"]\n', "vary.controller.law", "did you mean 'saturated'?"),
    (FAMILY + '[vary]\nfield.q = [0.5, 2.0]\n', "vary.field.q", 'must be "auto" or a number in (0, 1)'),
    (FAMILY + '[vary]\n"family.zones" = [1, [4, 2]]\n', "vary.family.zones", "0 ≤ min ≤ max"),
    (FAMILY + '[vary]\n"family.color" = [1]\n', "vary.family.color", "not a family key that can vary"),
    (SCENES + '[vary]\n"family.zones" = [1, 2]\n', "vary.family.zones", "only in a study with a [family]"),
    (FAMILY + '[set]\n"sim.dt" = -0.01\n', "set.sim.dt", "must be positive"),
    (FAMILY + '[set]\n"sim.duration" = "long"\n', "set.sim.duration", "must be a number"),
    (FAMILY.replace("[8.0, 6.0]", "[2.0, 2.0]").replace("[1, 2]", "[6, 6]"), "family",
     "found no valid scene with 6 zones"),
    ('[scenes]\nfiles = ["scenes/nothing_*.toml"]\n', "scenes.files[0]", "matches no file"),
    ('[scenes]\nfiles = "scenes/*.toml"\n', "scenes.files", "non-empty list"),
    (SCENES + '[vary]\n"obstacle.3.axes" = [[1.0, 1.0]]\n', "vary.obstacle.3.axes", "no element 3 here"),
    (SCENES + '[vary]\n"goal.position" = [[3.0, 3.0], [4.0, 4.0]]\n', "vary.goal.position",
     "inside the security ellipse of obstacle[0]"),
    ("[family\n", "", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "key", "message"), BAD, ids=[b[1] or "toml" for b in BAD])
def test_bad_study_is_one_line_naming_file_and_key(text, key, message):
    with pytest.raises(SceneError) as ei:
        study_tasks(loads_study(text, "bad_study.toml", base=ROOT))
    line = str(ei.value)
    assert "\n" not in line
    assert line.startswith(f"bad_study.toml: {key}: " if key else "bad_study.toml: "), line
    assert message in line, line


def test_a_bad_scene_file_is_named_itself(tmp_path):
    (tmp_path / "broken.toml").write_text("[room]\nsize = [4.0, -1.0]\n[robot]\nstart = [1.0, 1.0]\n"
                                          "[goal]\nposition = [3.0, 3.0]\n", encoding="utf-8")
    with pytest.raises(SceneError, match=r"broken\.toml: room\.size: must be two positive numbers"):
        study_tasks(loads_study('[scenes]\nfiles = ["*.toml"]\n', "s.toml", base=tmp_path))


def test_vary_is_the_cartesian_product_in_file_order():
    study = loads_study(FAMILY + '[vary]\nfield.boundary_layer = [0.0, 0.3]\n"controller.law" = ["saturated", "paper"]\n'
                        '"family.zones" = [1, 3]\n', "s.toml")
    built = study_tasks(study)
    assert built.params == [{"field.boundary_layer": d, "controller.law": law, "family.zones": z}
                            for d in (0.0, 0.3) for law in ("saturated", "paper") for z in (1, 3)]
    assert len(built.tasks) == 8 * 2 and built.scenes == 2 * 2  # 2 family variants × 2 scenes
    for t in built.tasks:
        ps = built.params[t.param_index]
        assert t.scene.field.boundary_layer == ps["field.boundary_layer"]
        assert t.scene.controller.law == ps["controller.law"]
        assert len(t.scene.obstacles) == ps["family.zones"]


def test_set_and_vary_use_the_run_set_machinery_on_scene_files():
    study = loads_study('[scenes]\nfiles = ["scenes/single_ellipse.toml", "scenes/corridor.toml"]\n'
                        '[set]\n"sim.duration" = 12.5\n[vary]\n"obstacle.0.axes" = [[1.0, 0.5], [1.5, 0.4]]\n',
                        "s.toml", base=ROOT)
    built = study_tasks(study)
    assert [t.scene.name for t in built.tasks] == ["single_ellipse", "corridor"] * 2
    assert all(t.scene.sim.duration == 12.5 for t in built.tasks)
    assert [(t.scene.obstacles[0].a, t.scene.obstacles[0].b) for t in built.tasks] == [(1.0, 0.5)] * 2 + [(1.5, 0.4)] * 2


@pytest.mark.parametrize("name", ["boundary_layer", "zone_counts"])
@pytest.mark.slow
def test_shipped_studies_build_valid_scenes_without_warnings(name):
    from ispace_viz.study.spec import load_study

    built = study_tasks(load_study(ROOT / "studies" / f"{name}.toml"))
    assert len(built.tasks) == 80 and built.warnings == []
    if name == "zone_counts":
        for t in built.tasks:
            assert len(t.scene.obstacles) == built.params[t.param_index]["family.zones"]

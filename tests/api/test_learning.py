"""ispace_viz.api.learn: settings in the command's order of precedence, and the command's numbers."""

from __future__ import annotations

import json

import pytest

import ispace_viz as iv
from ispace_viz.api.learning import learn_config
from ispace_viz.scene import SceneError
from tests.api.test_runs import _same
from tests.conftest import run_cli, scene_path


def test_settings_override_the_scene_table_which_overrides_the_defaults():
    sf = iv.load_scene(scene_path("symmetric_pair"))
    table = sf.raw["learn"]
    assert table  # the scene sets some learning defaults
    key, value = next(iter(table.items()))
    assert getattr(learn_config(sf.raw, sf.source, {}), key) == value
    cfg = learn_config(sf.raw, sf.source, {"starts": 3, "models": "pbg-shared,vfb"})
    assert cfg.starts == 3 and cfg.models == ("pbg-shared", "vfb")
    assert learn_config(sf.raw, sf.source, {"models": ["vfb"]}).models == ("vfb",)
    changed = sf.with_({"learn.starts": 5})
    assert learn_config(changed.raw, changed.source, {}).starts == 5


def test_bad_settings_are_one_line_named_as_the_caller_spells_them():
    sf = iv.load_scene(scene_path("symmetric_pair"))
    with pytest.raises(SceneError, match="^J: must be an integer ≥ 2"):
        learn_config(sf.raw, sf.source, {"J": 1})
    with pytest.raises(SceneError, match="^--r-max: must be a positive number"):
        learn_config(sf.raw, sf.source, {"r_max": -1.0}, name=lambda k: "--" + k.replace("_", "-"))
    with pytest.raises(SceneError, match="^models: unknown model 'xx'"):
        learn_config(sf.raw, sf.source, {"models": "pbg,xx"})
    with pytest.raises(SceneError, match="^startz: unknown learning setting"):
        iv.learn(sf, startz=3)


@pytest.mark.slow  # learning (seconds) and ispace-viz in a subprocess
def test_the_metrics_are_learn_json_and_vfb_follows_the_teacher(tmp_path):
    path = scene_path("paper_fig9")
    fit = iv.learn(path, starts=3)
    cli = run_cli("learn", str(path), "--starts", "3", "--json", "--quiet")
    assert cli.returncode == 0, cli.stderr
    a, b = json.loads(fit.to_json()), json.loads(cli.stdout)
    a.pop("timings"), b.pop("timings")
    for m in (a, b):
        for k in m["config"]["models"]:
            for key in ("fit_seconds", "replay_seconds"):
                m[k].pop(key, None)
    # equal to 1e-6, not bit for bit: in the full suite (not alone) the replays differed by ~5e-11 m
    # (heading_tv 2.120059616355722 vs 2.120059616303223) and a fit's training error by 5e-9 relative
    # (0.7321387311 vs 0.7321387277 deg); the models, end reasons and counts are exact
    _same(a, b, tol=1e-6)
    vfb = fit["vfb"]
    assert vfb["reached_goal"] and not vfb["entered_zone"] and vfb["mean_deviation"] < 0.05
    fit.save(str(tmp_path / "fit"))
    assert (tmp_path / "fit" / "summary.json").is_file()
    ax = fit.plot()
    assert len(ax.get_lines()) >= 2 + len(fit.result.config.models)  # room, teacher, one line per model
    assert "LearnRun(paper_fig9" in repr(fit)

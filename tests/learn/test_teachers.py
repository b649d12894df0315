"""The guiding styles of paper Fig 3 as teachers, and one description (VFB) learning each."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.commands.learn import format_styles
from ispace_viz.learn.metrics import path_deviation
from ispace_viz.learn.pipeline import compare_styles
from ispace_viz.learn.teachers import TEACHERS, GuidingStyle
from ispace_viz.scene import load_scene
from tests.conftest import scene_path
from tests.learn.conftest import learned


@pytest.fixture(scope="module")
def styles():
    return {t: learned("paper_fig9", t) for t in TEACHERS}


def test_every_style_teaches_safely(styles):
    for name, r in styles.items():
        t = r.metrics["teacher"]
        assert t["runs_reached_goal"] == r.config.starts, name
        assert t["runs_entered_zone"] == 0, name


def test_styles_are_different_strategies(styles):
    """Far keeps the most clearance, close the least; keep-right passes the zones on the other side."""
    clr = {n: r.metrics["teacher"]["min_clearance"] for n, r in styles.items()}
    assert clr["far"] > clr["sliding"] > clr["close"]
    assert clr["close"] == pytest.approx(GuidingStyle("close", styles["close"].scene).params.close_distance_m, abs=0.03)
    for a in TEACHERS:
        for b in TEACHERS:
            if a < b:
                assert path_deviation(styles[a].teacher, styles[b].teacher)[0] > 0.2, (a, b)


def test_each_style_is_learned(styles):
    """Its VFB replay stays closer to its own teacher than to any other style's teacher."""
    cmp = compare_styles(styles)
    for name, r in styles.items():
        row = cmp["cross_deviation"]["vfb"][name]
        own = row[name]
        assert own == path_deviation(r.vfb, r.teacher)[0]
        others = {o: v for o, v in row.items() if o != name}
        assert own < min(others.values()), (name, own, others)
        assert r.metrics["vfb"]["reached_goal"], name
    table = format_styles(cmp, "scenes/paper_fig9.toml")
    for name in TEACHERS:
        assert f"{cmp['cross_deviation']['vfb'][name][name]:.3f}*" in table


def test_style_fields_are_unit_and_finite():
    scene = load_scene(scene_path("paper_fig9")).scene
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 10, 500), rng.uniform(0, 8, 500)])
    for name in ("far", "close", "keep-right"):
        v = GuidingStyle(name, scene).vectors(pts)
        assert np.allclose(np.hypot(v[:, 0], v[:, 1]), 1.0)
    with pytest.raises(ValueError):
        GuidingStyle("sliding", scene)

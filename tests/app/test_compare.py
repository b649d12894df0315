"""Live A/B compare: the two scenes differ in exactly one parameter, the two robots run in lockstep,
Fig 8a vs 8b (δ = 0 vs δ = 0.3) shows in the switch counts, and Back loses nothing."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ispace_viz.app.lab.compare import COMPARE_PARAMS, PARAMS_BY_LABEL, default_b, scenes_ab
from ispace_viz.core.run.sim import run, switch_count
from ispace_viz.scene import load_scene
from tests.conftest import poll_until, scene_path


@pytest.mark.parametrize("param", COMPARE_PARAMS, ids=lambda p: p.key)
def test_b_differs_from_a_in_that_parameter_only(param):
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    a, b = scenes_ab(sc, param, default_b(param, sc))
    assert a == sc and param.get(b) != param.get(a)
    assert param.put(b, param.get(a)) == a or param.key == "q"  # q: B turns manual


def _switches(line: str) -> int:
    return int(re.search(r"· (\d+) switches", line).group(1))


@pytest.mark.slow
def test_fig8_delta_0_vs_03_in_lockstep(app):
    panel = app.lab.compare
    app.start()
    app.live.resume()
    assert poll_until(lambda: app.live.state.sim.t > 0.1, 10)
    app.live.panels.sliders["boundary_layer"].value = 0.3
    live_t = app.live.state.sim.t
    panel.pick.value = PARAMS_BY_LABEL["δ boundary layer (m)"].label
    panel.b_value.value = 0.0
    assert panel.compare()
    assert not app.live.playing and panel.showing
    app.live.time_scale = 10.0
    # lockstep: both robots have always taken the same number of steps
    assert poll_until(lambda: panel.sims["A"].t > 2.0, 20)
    with panel._lock:
        assert panel.sims["A"].t == pytest.approx(panel.sims["B"].t)
        a_start = panel.sims["A"].trajectory()
        b_start = panel.sims["B"].trajectory()
    assert (a_start.x[0], a_start.y[0]) == (b_start.x[0], b_start.y[0])
    assert poll_until(lambda: panel.sims["A"].done, 30), "A (δ = 0.3) never finished"
    panel.stop()
    # the rest of B's run at once (the lines report the same as a headless run of each scene)
    with panel._lock:
        panel.sims["B"].step(10**6)
    panel._lines()
    line_a, line_b = panel.line_a.content, panel.line_b.content
    ref_a, ref_b = (run(panel.sims[t].scene) for t in "AB")
    assert ref_a.end_reason == "goal" and ref_b.end_reason == "timeout"  # Fig 8b vs 8a, headless
    assert line_a.startswith(f"A: δ = 0.3 m — reached the goal at {ref_a.t[-1]:.2f} s")
    assert line_b.startswith("B: δ = 0 m — timeout")
    assert _switches(line_a) == switch_count(ref_a.sigma, panel.sims["A"].scene.controller)
    assert _switches(line_b) == switch_count(ref_b.sigma, panel.sims["B"].scene.controller)
    assert _switches(line_b) > 10 * _switches(line_a)  # the chattering of Fig 8a
    assert "min clearance" in line_a and "nan" not in (line_a + line_b).lower()

    panel.back()
    assert not panel.showing and app.live.playing
    assert app.live.state.sim.t >= live_t and app.live.scene.field.boundary_layer == pytest.approx(0.3)
    assert app.live.view.root.visible


def test_law_compare_and_a_refused_b_value(app):
    panel = app.lab.compare
    panel.pick.value = "Law"
    assert panel.b_law.visible and not panel.b_value.visible and panel.b_law.value == "paper"
    assert panel.compare()
    assert panel.sims["B"].scene.controller.law == "paper" and panel.sims["A"].scene.controller.law == "saturated"
    assert panel.line_b.content.startswith("B: law paper")
    panel.back()
    panel.pick.value = "L wheelbase (m)"
    panel.b_value.value = 0.0  # typed 0: clamped to the slider's 0.1
    assert panel.compare()
    assert panel.sims["B"].scene.robot.wheelbase == pytest.approx(0.1)
    assert np.isfinite(panel.sims["B"].x).all()
    panel.back()


@pytest.mark.slow
def test_the_replay_view_replaces_the_compare(app):
    from ispace_viz.learn.pipeline import LearnConfig, learn_scene

    panel = app.lab.compare
    assert panel.compare()
    result = learn_scene(app.live.scene, LearnConfig(starts=2))
    app.replay.install(result, "test")
    assert poll_until(lambda: not panel.showing, 10) and panel._root is None
    app.replay.back_to_live()
    assert app.live.view.root.visible

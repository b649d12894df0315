"""The input gate: pure verdicts, and every hostile value of issue 14 against a real session."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from ispace_viz.app.panels import params as P
from ispace_viz.app.support import gate
from tests.conftest import poll_until


def test_number_clamps_out_of_range_and_says_so():
    v = gate.number("a semi-axis (m)", 0.0, 0.1, 8.0)
    assert v.value == 0.1 and "outside 0.1–8" in v.note and "used 0.1" in v.note
    assert gate.number("x", -5, 0.1, 8.0).value == 0.1
    assert gate.number("x", 1e308, 0.1, 8.0).value == 8.0
    ok = gate.number("x", 2.5, 0.1, 8.0)
    assert ok.value == 2.5 and ok.note == ""
    assert gate.number("x", "0.5", 0.1, 8.0).value == 0.5  # numeric text from a text box
    assert gate.number("n", 37.4, 10, 80, integer=True).value == 37
    assert gate.number("n", 0, 10, 80, integer=True).value == 10


@pytest.mark.parametrize("raw", [math.nan, math.inf, -math.inf, "nan", "inf", "abc", "", None, True, [1.0], {"v": 1}])
def test_number_refuses_what_is_not_a_finite_number(raw):
    v = gate.number("dt step (s)", raw, 0.001, 0.05)
    assert v.refused and v.note.startswith("dt step (s): ") and "\n" not in v.note


def test_choice_and_flag():
    assert gate.choice("Law", "paper", ("saturated", "paper")).value == "paper"
    assert gate.choice("Law", "bang-bang", ("saturated", "paper")).refused
    assert gate.choice("Law", 3, ("saturated", "paper")).refused
    assert gate.flag("Show trail", False).value is False
    assert gate.flag("Show trail", "yes").refused


# ---- against a real session on a real viser server (port 0) ------------------------------

#: (control, how to find its handle, hostile value, the value the control must show afterwards)
HOSTILE = [
    # a < b turns the zone by 90° (a ≥ b): the a box then shows the old b; the used 0.1 is b now
    ("a semi-axis (m)", lambda a: a.live.panels.sliders["a"], 0.0, None),
    ("b semi-axis (m)", lambda a: a.live.panels.sliders["b"], 0.0, 0.1),
    ("a semi-axis (m)", lambda a: a.live.panels.sliders["a"], -3.0, None),
    ("a semi-axis (m)", lambda a: a.live.panels.sliders["a"], 1e9, 8.0),
    ("Time scale (×)", lambda a: a.live.panels.simulation.time_scale, 0.0, P.TIME_SCALE.lo),
    ("Time scale (×)", lambda a: a.live.panels.simulation.time_scale, -1.0, P.TIME_SCALE.lo),
    ("dt step (s)", lambda a: a.live.panels.sliders["dt"], 0.0, 0.001),
    ("dt step (s)", lambda a: a.live.panels.sliders["dt"], 1e6, 0.05),
    ("Arrow density (per side)", lambda a: a.live.panels.field.density, 0, P.ARROW_DENSITY.lo),
    ("Arrow density (per side)", lambda a: a.live.panels.field.density, 10**9, P.ARROW_DENSITY.hi),
    ("L wheelbase (m)", lambda a: a.live.panels.sliders["wheelbase"], 0.0, 0.1),
    ("L wheelbase (m)", lambda a: a.live.panels.sliders["wheelbase"], -0.5, 0.1),
    ("|v| speed (m/s)", lambda a: a.live.panels.sliders["speed"], -2.0, 0.05),
    ("ε sat. layer (rad)", lambda a: a.live.panels.sliders["epsilon"], 0.0, 0.005),
    ("δ boundary layer (m)", lambda a: a.live.panels.sliders["boundary_layer"], -1.0, 0.0),
]


def _robot_moves(app, timeout=10.0) -> bool:
    with app.live.state.lock:
        t0 = app.live.state.sim.t
    return poll_until(lambda: app.live.state.sim.t > t0 + 0.05, timeout, 0.02)


@pytest.mark.parametrize("label, find, raw, shown", HOSTILE, ids=lambda v: repr(v) if not callable(v) else "")
def test_hostile_value_is_clamped_while_playing(app, caplog, label, find, raw, shown):
    app.live.panels.obstacles.zone_pick.value = "zone 0"
    app.start()
    app.live.resume()
    assert _robot_moves(app), "robot not moving before the hostile value"
    h = find(app)
    with caplog.at_level(logging.WARNING):
        h.value = raw
        if shown is not None:
            assert float(h.value) == pytest.approx(shown), "the control shows the value used"
        else:
            assert app.live.scene.obstacles[0].b == pytest.approx(0.1)
        assert _robot_moves(app), f"{label} = {raw!r} stopped the robot"
        assert app.live.playing
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING], "a traceback was logged"
    assert "outside" in app.live.panels.scene_file.message.content and label in app.live.panels.scene_file.message.content
    sc = app.live.scene
    assert min(o.b for o in sc.obstacles) >= 0.1 and sc.sim.dt >= 0.001 and sc.robot.wheelbase >= 0.1
    assert 0.1 <= app.live.time_scale <= 10.0 and 10 <= app.live.view.arrow_density <= 80
    status = app.live.panels.status.content.lower()
    assert "error" not in status and "nan" not in status


@pytest.mark.parametrize("raw", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_refused_and_the_control_restored(app, caplog, raw):
    app.live.panels.obstacles.zone_pick.value = "zone 0"
    app.start()
    app.live.resume()
    before = app.live.scene
    with caplog.at_level(logging.WARNING):
        for key in ("a", "dt", "wheelbase", "boundary_layer"):
            h = app.live.panels.sliders[key]
            old = float(h.value)
            h.value = raw
            assert float(h.value) == pytest.approx(old), key
            assert "not a finite number" in app.live.panels.scene_file.message.content
        app.live.panels.simulation.time_scale.value = raw
        assert app.live.time_scale == 1.0 and app.live.panels.simulation.time_scale.value == 1.0
        assert _robot_moves(app)
    assert app.live.scene.obstacles == before.obstacles and app.live.scene.sim.dt == before.sim.dt
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert np.isfinite(app.live.view.arrows.points).all()


def test_a_choice_not_offered_is_refused(app):
    app.live.panels.robot.law.value = "bang-bang"
    assert app.live.panels.robot.law.value == app.live.scene.controller.law == "saturated"
    assert "not one of the choices" in app.live.panels.scene_file.message.content


def test_upload_size_limit():
    assert gate.upload_size("room.toml", 3000).value == 3000
    v = gate.upload_size("big.toml", 5 * 1024 * 1024)
    assert v.refused and v.note == "big.toml is 5120 kB; a scene file may be at most 1024 kB — not loaded"
    assert gate.upload_size("x.toml", -1).refused and gate.upload_size("x.toml", "12").refused


def test_an_oversized_upload_is_refused_and_the_scene_kept(app):
    import viser

    name = app.live.scene.name
    app.live.panels.scene_file.upload._impl.value = viser.UploadedFile("big.toml", b"#" * (gate.MAX_UPLOAD_BYTES + 1))
    app.live.panels.scene_file._uploaded()
    assert "big.toml is 1025 kB; a scene file may be at most 1024 kB — not loaded" in app.live.panels.scene_file.message.content
    assert app.live.scene.name == name


def test_learn_settings_pass_the_gate(app):
    from ispace_viz.learn.pipeline import LearnConfig

    lp = app.replay.learn
    lp.sliders["starts"].value = 0
    lp.sliders["Z"].value = 10**6
    lp.sliders["r_max"].value = math.nan
    lp.ridge.value = -1.0
    cfg = lp.config()
    assert cfg.starts == 1 and cfg.Z == 64 and cfg.r_max == LearnConfig().r_max and cfg.ridge == 0.0

"""The guarantee at every setting the GUI or a scene file accepts (issue 19 part 2, docs/maths.md
"Discrete time"): one test per cause found at the sliders' ends.

Causes: (1) |v| 2 m/s with dt 0.05 s (and ε at its minimum): the discrete law 2-cycles on σ and
stalls — fixed by integration substeps h with θ₀|v|h/L ≤ ε/2; (2) θ₀ ≤ 45°: the barrier turned
toward sign(θ_law), which flips between steps at d ≈ 0 — it now turns the motion away from the
boundary; (3) a step crosses a boundary the first-order barrier did not see (the arc, the second
boundary) — the exact step is checked against every boundary within reach; (4) γ·dt ≥ 1 voids
the barrier's bound — γh ≤ ½; (5) overlapping zones break the clamp — refused.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.control.guard import barrier_steering, verify_step
from ispace_viz.core.control.law import ControllerParams, integration_substeps
from ispace_viz.core.rules import LEFT_ROOM
from ispace_viz.core.run.batch import rollout
from ispace_viz.core.run.sim import run, substeps_of, summarize
from ispace_viz.scene import SceneError, load_scene
from tests.conftest import SCENES, scene_path
from tests.core.hard_starts import hard_starts, random_scene


def settings(sc, **kw):
    r = {k: kw.pop(k) for k in ("speed", "wheelbase") if k in kw}
    sim = {k: kw.pop(k) for k in ("dt",) if k in kw}
    return replace(sc, robot=replace(sc.robot, **r), sim=replace(sc.sim, **sim),
                   controller=replace(sc.controller, **kw))


def check_all_arrive(sc, grid=3, headings=2):
    field = sc.build_field()
    res = rollout(sc, hard_starts(sc, field, grid, headings, small=True), field)
    assert len(res) > 20
    assert not res.entered_zone.any(), res.starts[res.entered_zone][:3]
    assert not np.any(res.end_code == LEFT_ROOM)
    assert res.reached.mean() >= 0.98, (res.reached.mean(), res.starts[~res.reached][:3])
    return res


def test_defaults_integrate_with_the_step_itself():
    """At every shipped scene's own settings the integration step is dt (nothing changes there).
    (Among walkers the robot takes one step of dt: the walkers move once a step.)"""
    for path in SCENES:
        sc = load_scene(path).scene
        if not sc.walkers:
            assert substeps_of(sc) == 1, path.stem


def test_the_substeps_keep_the_discrete_law_in_its_continuous_regime():
    p = ControllerParams()
    n = integration_substeps(p, 2.0, 0.1, 0.05)
    h = 0.05 / n
    assert p.amplitude * 2.0 * h / 0.1 <= p.epsilon / 2 + 1e-12 and 2.0 * h <= 0.01 + 1e-12
    assert integration_substeps(replace(p, barrier_rate=40.0), 0.05, 1.5, 0.05) >= 4  # γh ≤ ½
    assert integration_substeps(replace(p, law="paper"), 0.5, 0.5, 0.01) == 1


@pytest.mark.slow
@pytest.mark.parametrize("kw", [dict(speed=2.0, dt=0.05, wheelbase=0.1), dict(speed=2.0, dt=0.05, wheelbase=1.5),
                                dict(epsilon=0.005), dict(speed=2.0, dt=0.05, epsilon=0.005)],
                         ids=["v2-dt05-L01", "v2-dt05-L15", "eps-min", "v2-dt05-eps-min"])
def test_cause_1_fast_robot_and_large_step_arrive(kw):
    """Before: 0–8% of starts arrived at |v| 2 m/s, dt 0.05 s; 19% at ε = 0.005 rad."""
    check_all_arrive(settings(random_scene(3), **kw))


@pytest.mark.slow
@pytest.mark.parametrize("deg", [5.0, 45.0])
def test_cause_2_small_amplitude_does_not_stall_on_the_switching_line(deg):
    check_all_arrive(settings(random_scene(12), amplitude=np.radians(deg)))


@pytest.mark.slow
def test_cause_2_the_traced_cluttered_room_start_arrives():
    """θ₀ = 45° from (8.25, 6.875) heading 0 on cluttered_room moved 3 mm in 80 s before: the
    barrier's side, sign(θ_law), flipped every step and the robot pivoted on the spot."""
    sc = load_scene(scene_path("cluttered_room"), ["controller.amplitude_deg=45", "robot.start=[8.25, 6.875]",
                                                   "robot.heading_deg=0"]).scene
    s = summarize(run(sc), sc)
    assert s["reached_goal"] and not s["entered_zone"] and s["path_length"] > 3.5


def test_the_barrier_turns_the_motion_away_from_the_boundary():
    """Heading straight at a wall line (normal +y) slightly to its left: whatever the law's side,
    the barrier turns so that the heading swings away from the line (sin θ ⟨n, e_φ⊥⟩ > 0), forward
    and backward alike."""
    phi = np.array([-np.pi / 2 + 0.1, -np.pi / 2 + 0.1, np.pi / 2 + 0.1])
    v = np.array([0.5, 0.5, -0.5])
    n = np.array([[0.0, 1.0]] * 3)
    theta = barrier_steering(np.array([-0.2, 0.2, 0.2]), np.full(3, 0.01), n, phi, v, 2.0)
    eperp = np.stack([-np.sin(phi), np.cos(phi)], -1)
    assert np.all(np.sin(theta) * np.sum(n * eperp, axis=1) > 0)
    assert np.all(np.cos(theta) * v * np.sum(n * np.stack([np.cos(phi), np.sin(phi)], -1), axis=1) >= -2.0 * 0.01 - 1e-12)


def test_cause_3_the_integrated_step_is_checked_exactly():
    """A robot 1 mm from a line, moving along it at 2 m/s while its arc curves into it (L 0.1 m,
    h 0.05 s): the first-order condition holds at the start heading (ḋ = 0), the exact arc ends
    past the line; the step check turns it in place instead."""
    d0 = 0.001
    x, y, phi, v = np.array([0.0]), np.array([d0]), np.array([0.0]), np.array([2.0])
    theta = np.array([-0.3])  # turning right: toward the line y = 0 (its normal +y)
    normal = np.array([[0.0, 1.0]])

    def dist(p):
        return p[:, 1:2]

    assert barrier_steering(theta, np.array([d0]), normal, phi, v, 2.0)[0] == theta[0]
    out = verify_step(theta, x, y, phi, v, 0.1, 0.05, 2.0, np.array([d0]), normal, dist)
    assert abs(out[0]) == pytest.approx(np.pi / 2) and out[0] > 0  # turns left, away from the line


@pytest.mark.slow
def test_cause_3_and_4_large_barrier_rate_and_step_never_enter():
    """γ = 40 /s with dt = 0.05 s (γ·dt = 2: 80 of 244 starts entered before); the barrier runs
    with γh ≤ ½ and the exact step check."""
    res = check_all_arrive(settings(random_scene(4), barrier_rate=40.0, dt=0.05, speed=2.0))
    assert res.min_clearance.min() > 0


def test_cause_5_overlapping_zones_are_refused_with_both_named(tmp_path):
    text = scene_path("two_ellipses_passage").read_text()
    data = load_scene(scene_path("two_ellipses_passage")).scene
    a, b = data.obstacles[:2]
    # move zone 1 onto zone 0
    bad = text.replace(f"center = [{b.center[0]:g}, {b.center[1]:g}]", f"center = [{a.center[0]:g}, {a.center[1] + 0.3:g}]")
    assert bad != text
    f = tmp_path / "overlap.toml"
    f.write_text(bad)
    with pytest.raises(SceneError) as e:
        load_scene(f)
    msg = str(e.value)
    assert "overlap.toml" in msg and "obstacle[0]" in msg and "obstacle[1]" in msg and "\n" not in msg

"""The status line: every quantity shown, no NaN ever printed, warnings for invalid configurations."""

from __future__ import annotations

import dataclasses
import math

from ispace_viz.app.live.status import Snapshot, format_status, reaching_line, take_snapshot
from ispace_viz.app.support.jobs import Coalescer
from ispace_viz.core.run.sim import Simulation
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def test_status_of_a_real_run_has_every_field():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sim = Simulation(sc)
    sim.step(300)
    text = format_status(take_snapshot(sim, sim.trajectory(), True, "", 1.0))
    for part in ("**running**", "t **3.00 s**", "σ", "β 1 (forward)", "active zone: k₁ =", "clearance **",
                 "reaching: none", "already on the sliding surface", "q (auto): zone 0 =", "Glossary in docs/app.md"):
        assert part in text, part


def test_the_reaching_line_says_when_its_bound_applies():
    """0 s means the start was on the surface; a reaching phase by one zone's field is within its
    bound; a run over its bound says the bound does not apply, and why."""
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sim = Simulation(sc.with_start(*sc.robot.start, math.radians(90)))  # heading across the field
    sim.step(400)
    snap = take_snapshot(sim, sim.trajectory(), True, "", 1.0)
    assert snap.reaching_time is not None and 0 < snap.reaching_time <= snap.reaching_bound
    assert not snap.reaching_switched
    line = reaching_line(snap)
    assert f"took {snap.reaching_time:.3f} s, within its bound {snap.reaching_bound:.3f} s" in line
    over = dataclasses.replace(snap, reaching_time=snap.reaching_bound + 0.5)
    assert "does **not apply**" in reaching_line(over) and "barrier" in reaching_line(over)
    mixed = dataclasses.replace(over, reaching_switched=True)
    assert "does **not apply**" in reaching_line(mixed) and "blended" in reaching_line(mixed)
    assert "not yet" in reaching_line(dataclasses.replace(snap, reaching_time=None))


def test_status_never_prints_nan_and_warns():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sim = Simulation(sc)
    snap = take_snapshot(sim, sim.trajectory(), False, "", 1.0)
    nan = float("nan")
    bad = dataclasses.replace(snap, sigma=nan, theta=nan, v=nan, beta=nan, clearance=-0.2, k1=1, reaching_bound=nan,
                              goal_inside=(0,), start_inside=(1,), overlapping=((0, 1),), clamped=True,
                              delta_requested=2.0, delta_used=0.9, min_gap=0.95)
    text = format_status(bad)
    assert "nan" not in text.lower()
    assert "goal is inside zone 0" in text and "robot is inside zone 1" in text
    assert "start pose is inside zone 1" in text and "zones 0 and 1 overlap" in text
    assert "δ clamped: 2.00 m requested, **0.900 m** used" in text
    err = format_status(dataclasses.replace(snap, error="RuntimeError: boom"))
    assert err.startswith("**error** RuntimeError: boom") and "Reset" in err
    assert isinstance(bad, Snapshot) and math.isnan(bad.sigma)


def test_coalescer_runs_only_the_newest_pending_job():
    ran = []
    c = Coalescer()

    def first():
        ran.append(1)
        for k in (2, 3, 4):  # arrive while job 1 runs: only the last one is kept
            c.submit(lambda k=k: ran.append(k))

    c.submit(first)
    assert ran == [1, 4]


def test_status_names_the_active_wall():
    """With walls in the field (SPEC §8) the status says which wall is the active boundary."""
    sc = load_scene(scene_path("two_ellipses_passage")).scene  # start 0.75 m from the left wall's line
    sim = Simulation(sc)
    sim.step(2)
    snap = take_snapshot(sim, sim.trajectory(), True, "", 1.0)
    text = format_status(snap)
    assert snap.n_zones == 2 and snap.k1 == 2
    assert "active zone: k₁ = left wall" in text and "walls: margin lines 0.25 m inside the walls" in text
    blended = format_status(dataclasses.replace(snap, k1=0, k2=5, lam=0.3))
    assert "k₁ = zone 0 blended with k₂ = top wall (λ = 0.30)" in blended
    past = format_status(dataclasses.replace(snap, clearance=-0.05, k1=4))
    assert "robot is past the bottom wall's margin line" in past
    crossing = format_status(dataclasses.replace(snap, wall_overlaps=((1, 3),)))
    assert "zone 1 reaches past the top wall's margin line" in crossing
    open_plane = dataclasses.replace(sc, walls=dataclasses.replace(sc.walls, enabled=False))
    sim = Simulation(open_plane)
    sim.step(2)
    text = format_status(take_snapshot(sim, sim.trajectory(), True, "", 1.0))
    assert "wall" not in text


def test_walker_zones_are_named_walkers_in_the_status():
    from ispace_viz.app.live.status import boundary_label

    # two static zones, one walker zone after them, then the four wall lines
    assert [boundary_label(k, 3, 1) for k in range(5)] == ["zone 0", "zone 1", "walker 0", "left wall", "right wall"]
    assert boundary_label(1, 3) == "zone 1"  # without walkers, as before

"""Whole runs: the Fig 8 boundary-layer claim, the paper's ideal law stalling, reaching time vs its
bound, and the per-step record."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.run.sim import Simulation, Trajectory, run, summarize
from ispace_viz.core.world import FieldConfig, RobotConfig, Scene, SimConfig, WallConfig
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def passage(walls: bool = True, guard: bool = True, **field):
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    return replace(sc, field=replace(sc.field, **field), walls=WallConfig(enabled=walls),
                   controller=replace(sc.controller, guard=guard))


WALLS_GUARD = pytest.mark.parametrize("walls,guard", [(True, True), (True, False), (False, True), (False, False)],
                                      ids=["walls-guard", "walls-plain", "open-guard", "open-plain"])


@WALLS_GUARD
def test_boundary_layer_removes_chattering_in_the_passage(walls, guard):
    """Paper Fig 8: δ = 0 zigzags (or stalls) on the equidistant line, δ > 0 slides along it.

    With the plain law the robot chatters across the line (a sign flip nearly every step); with
    the guard's θ clamp it stalls on the line turning in place (θ = ±π/2) with few sign changes
    — a stall either way, and the boundary layer removes it either way."""
    hard_sc = replace(passage(walls, guard, boundary_layer=0.0), sim=SimConfig(dt=0.01, duration=20.0))
    hard = summarize(run(hard_sc), hard_sc)
    for delta in (0.1, 0.3, 0.6):
        sc = passage(walls, guard, boundary_layer=delta)
        soft = summarize(run(sc), sc)
        assert soft["reached_goal"] and not soft["entered_zone"]
        if not guard:
            assert hard["switch_count"] > 20 * max(soft["switch_count"], 1)
        assert hard["heading_tv"] > 5 * soft["heading_tv"]
        assert soft["heading_tv"] < 2.0  # about the net turn of the path
        assert hard["path_length"] < 0.5 * soft["path_length"]  # the hard switch stalls on the line
    assert not hard["reached_goal"]


@pytest.mark.parametrize("walls", [True, False], ids=["walls", "open_plane"])
@pytest.mark.parametrize("guard", [False, True], ids=["plain", "guard"])
def test_paper_ideal_law_stalls_where_saturated_law_arrives(walls, guard):
    """SPEC §5: θ = φ̃ + (π/2) sign σ averages to zero speed; the saturated law drives on.

    The guard's clamp (SPEC §9) turns one of the two structures into turning in place and leaves
    the other a translation of |v| sin|φ̃|, so the clamped ideal law creeps (≈ ½|v| sin|φ̃| on
    average) instead of standing still: still a stall next to the saturated law."""
    base = passage(walls, guard)
    ten = SimConfig(dt=0.01, duration=10.0)
    ideal = replace(base, controller=replace(base.controller, law="paper"), sim=ten)
    sat = replace(base, sim=ten)
    start = np.array(base.robot.start)
    t_ideal, t_sat = run(ideal), run(sat)
    moved_ideal = np.hypot(t_ideal.x[-1] - start[0], t_ideal.y[-1] - start[1])
    moved_sat = np.hypot(t_sat.x[-1] - start[0], t_sat.y[-1] - start[1])
    assert moved_sat > 4.0
    assert moved_ideal < (0.2 if guard else 0.1) * moved_sat
    s = summarize(t_ideal, ideal)
    assert s["switch_count"] > 100  # the sign flips nearly every step


@pytest.mark.parametrize("walls", [True, False], ids=["walls", "open_plane"])
@pytest.mark.parametrize("heading_deg", [0, 60, 120, 170, -100, -160, 215])
def test_reaching_time_within_bound_without_direction_flips(heading_deg, walls):
    base = load_scene(scene_path("single_ellipse")).scene
    base = replace(base, walls=WallConfig(enabled=walls))
    sc = replace(base.with_start(*base.robot.start, np.deg2rad(heading_deg)), sim=SimConfig(dt=0.01, duration=4.0))
    traj = run(sc)
    s = summarize(traj, sc)
    assert s["reaching_time"] is not None
    assert s["reaching_time"] <= s["reaching_time_bound"]
    assert s["beta_flips"] == 0
    # β = −1 exactly when the start heading is more than a quarter turn from the field
    delta = np.angle(np.exp(1j * (traj.phi_rho[0] - traj.phi[0])))
    assert traj.beta[0] == (1.0 if abs(delta) <= np.pi / 2 else -1.0)


def test_reverse_start_drives_backwards_to_the_goal():
    sc = load_scene(scene_path("reverse_start")).scene
    traj = run(sc)
    s = summarize(traj, sc)
    assert s["reached_goal"] and s["beta_flips"] == 0
    assert np.all(traj.beta == -1) and np.all(traj.v[:-1] < 0)
    assert s["reaching_time"] <= s["reaching_time_bound"]


def test_live_simulation_continues_after_a_field_change():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sim = Simulation(sc)
    sim.step(300)
    x_before = float(sim.x[0])
    sim.set_scene(replace(sc, field=replace(sc.field, boundary_layer=0.1)))
    assert float(sim.x[0]) == x_before and sim.t == pytest.approx(3.0)
    sim.step(5000)
    assert sim.end_reason == "goal"
    traj = sim.trajectory()
    assert np.all(np.diff(traj.t) > 0)
    sim.reset()
    assert sim.t == 0.0 and float(sim.x[0]) == sc.robot.start[0]


def test_speed_slows_near_the_goal_and_stops_inside_the_tolerance():
    sc = load_scene(scene_path("corridor")).scene
    traj = run(sc)
    d = np.hypot(traj.x - sc.goal[0], traj.y - sc.goal[1])
    far = d > sc.robot.slowdown_radius + 0.05
    near = d < 0.5 * sc.robot.slowdown_radius
    assert np.allclose(np.abs(traj.v[far]), sc.robot.speed)
    assert np.all(np.abs(traj.v[near]) < sc.robot.speed) and np.all(np.abs(traj.v) >= sc.robot.min_speed - 1e-12)
    assert d[-1] <= sc.goal_tolerance and np.all(d[:-1] > sc.goal_tolerance)


@pytest.mark.parametrize("walls", [False, True], ids=["open_plane", "walls"])
def test_leaving_the_room_ends_the_run(walls):
    """A zone 0.3 m from the bottom wall (0.05 m from its margin line), start and goal below it.

    The open plane (room.walls = false) knows no walls: the path dips under the zone and out of
    the room, which ends the run. With the walls in the field it squeezes through the 5 cm
    between the zone and the margin line and arrives, entering neither."""
    sc = Scene("wall", (10.0, 8.0), RobotConfig(start=(1.0, 0.4), heading=0.0), (9.0, 0.5), 0.15,
               (SecurityEllipse.make((5.0, 1.2), (2.0, 0.9)),), FieldConfig(None, 0.3), sim=SimConfig(0.01, 30.0),
               walls=WallConfig(enabled=walls))
    traj = run(sc)
    s = summarize(traj, sc)
    if not walls:
        assert traj.end_reason == "left_room" and s["left_room"] and not s["reached_goal"]
        assert traj.y[-1] < 0 and np.all(traj.y[:-1] >= 0)
    else:
        assert s["reached_goal"] and not s["left_room"] and not s["entered_zone"]
        assert np.all(traj.y >= sc.walls.margin)  # never past the bottom wall's margin line


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_trajectory_save_and_load(tmp_path, suffix):
    sc = replace(load_scene(scene_path("corridor")).scene, sim=SimConfig(0.01, 2.0))
    traj = run(sc)
    path = tmp_path / f"run{suffix}"
    traj.save(str(path))
    if suffix == ".npz":
        back = Trajectory.load(str(path))
        for k in Trajectory.ARRAYS:
            assert np.array_equal(getattr(back, k), getattr(traj, k))
        assert back.end_reason == traj.end_reason
    else:
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        header = path.read_text().splitlines()[0].split(",")
        assert header == list(Trajectory.ARRAYS) and data.shape == (len(traj), len(header))
        assert np.allclose(data[:, header.index("x")], traj.x, rtol=1e-9)


def test_round_off_is_neither_switching_nor_clock_drift():
    """A symmetric run sits at |σ| ≈ 1e-16: that is not chattering; and t is k·dt, not a running sum."""
    sc = load_scene(scene_path("symmetric_pair")).scene
    traj = run(sc)
    s = summarize(traj, sc)
    assert np.max(np.abs(traj.sigma[len(traj) // 4 :])) < 1e-9
    assert s["switch_count"] == 0
    steps = len(traj) - 1
    assert s["time_to_goal"] == steps * sc.sim.dt
    assert np.array_equal(traj.t, np.arange(len(traj)) * sc.sim.dt)


def test_live_record_is_a_snapshot_that_later_steps_do_not_change():
    """The sandbox takes ``live_record`` under its lock and builds the record outside it: the
    snapshot must equal ``trajectory()`` at that moment and stay so while the run goes on (through
    the recorder growing its arrays)."""
    from ispace_viz.scene import load_scene
    from tests.conftest import scene_path

    sim = Simulation(load_scene(scene_path("two_ellipses_passage")).scene)
    sim.step(700)
    snap, now = sim.live_record(), sim.trajectory()
    sim.step(1500)  # past the recorder's first capacity (1024 rows): its arrays are replaced
    later = snap.trajectory()
    assert len(later) == len(now) == 701 and snap.end_reason == now.end_reason
    for k in Trajectory.ARRAYS:
        np.testing.assert_array_equal(getattr(later, k), getattr(now, k))
    assert len(sim.trajectory()) > len(now)

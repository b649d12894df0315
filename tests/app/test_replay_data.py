"""Replay numbers: poses on the shared timeline, distance to the teacher path, staleness."""

from __future__ import annotations

import dataclasses

import numpy as np

from ispace_viz.app.replay.data import (
    RUNS,
    changed_parts,
    deviation_curve,
    metrics_markdown,
    pose_at,
    scene_fingerprint,
)
from ispace_viz.core.run.sim import Trajectory
from ispace_viz.scene import loads_scene, scene_to_toml
from tests.app.replay_fixtures import three_runs


def test_pose_at_recorded_times_is_the_recorded_row():
    traj = three_runs().teacher
    k = np.arange(0, len(traj), 37)
    x, y, phi = pose_at(traj, traj.t[k])
    assert np.array_equal(x, traj.x[k]) and np.array_equal(y, traj.y[k]) and np.array_equal(phi, traj.phi[k])


def test_pose_at_interpolates_between_rows_and_holds_after_the_end():
    traj = three_runs().vfb
    k = len(traj) // 2
    tm = 0.25 * traj.t[k] + 0.75 * traj.t[k + 1]
    x, y, _ = pose_at(traj, tm)
    assert np.isclose(x[0], 0.25 * traj.x[k] + 0.75 * traj.x[k + 1])
    assert np.isclose(y[0], 0.25 * traj.y[k] + 0.75 * traj.y[k + 1])
    x, y, phi = pose_at(traj, [traj.t[-1] + 5.0, -1.0])
    assert (x[0], y[0], phi[0]) == (traj.x[-1], traj.y[-1], traj.phi[-1])
    assert (x[1], y[1]) == (traj.x[0], traj.y[0])


def test_heading_interpolates_along_the_short_arc_across_pi():
    cols = {k: np.zeros(2) for k in Trajectory.ARRAYS}
    cols["t"] = np.array([0.0, 1.0])
    cols["phi"] = np.array([np.pi - 0.1, -np.pi + 0.1])  # 0.2 rad apart through ±π
    traj = Trajectory.from_dict(cols, "goal")
    _, _, phi = pose_at(traj, [0.5, 0.25])
    assert np.isclose(abs(phi[0]), np.pi)
    assert np.isclose(phi[1], np.pi - 0.05)


def test_deviation_curve_agrees_with_the_metrics():
    r = three_runs()
    t, curves = deviation_curve(r, n_samples=2000)
    assert t[0] == 0 and np.isclose(t[-1], r.duration_s)
    for key in ("pbg", "vfb"):
        assert np.all(np.isfinite(curves[key])) and curves[key][0] < 1e-9  # same start
        assert np.isclose(curves[key].max(), r.metrics[key]["max_deviation"], rtol=0.05, atol=1e-3)


def test_fingerprint_flags_a_moved_zone_and_survives_the_scene_file():
    sc = three_runs().scene
    fp = scene_fingerprint(sc)
    again = loads_scene(scene_to_toml(sc), "roundtrip.toml").scene
    assert changed_parts(fp, scene_fingerprint(again)) == []
    z = sc.obstacles[0]
    moved = dataclasses.replace(sc, obstacles=(dataclasses.replace(z, center=(z.center[0] + 0.2, z.center[1])),
                                               *sc.obstacles[1:]))
    assert changed_parts(fp, scene_fingerprint(moved)) == ["zones"]
    goal = dataclasses.replace(sc, goal=(sc.goal[0], sc.goal[1] + 0.5), robot=dataclasses.replace(sc.robot, speed=0.3))
    assert changed_parts(fp, scene_fingerprint(goal)) == ["goal", "robot"]
    fewer = dataclasses.replace(sc, obstacles=sc.obstacles[:1])
    assert changed_parts(fp, scene_fingerprint(fewer)) == ["zones"]


def test_metrics_table_has_a_column_per_run_and_no_nan():
    r = three_runs()
    md = metrics_markdown(r.metrics)
    header = md.splitlines()[0]
    assert all(label in header for _, label in RUNS)
    assert f"{r.metrics['pbg']['mean_deviation']:.3g}" in md
    assert "nan" not in md.lower() and "inf" not in md.lower()
    assert "Angle error" not in md  # core runs have no fit: rows without any value are left out

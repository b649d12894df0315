"""One engine runs every robot: the live run, a batch, a sweep cell and the teacher give the same record."""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.rules import NO_ZONE_CLEARANCE, recorded_clearance, zone_clearance
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.core.run.engine import Cancelled, Episode, run_episodes
from ispace_viz.core.run.metrics import run_metrics, summarize
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.run.sim import Simulation, SlidingController, run
from ispace_viz.learn.metrics import REPLAY_RUN_KEYS, replay_metrics
from ispace_viz.learn.rollout import steer_to
from ispace_viz.learn.teachers import teacher_controller
from ispace_viz.scene import load_scene
from tests.conftest import PATH_ATOL, scene_path


def _live(scene, field) -> Trajectory:
    """A live Simulation stepped in uneven chunks, as the sandbox's real-time loop does."""
    sim = Simulation(scene, field)
    chunks = [1, 7, 50, 3, 200]
    i = 0
    while sim.step(chunks[i % len(chunks)]):
        i += 1
    return sim.trajectory()


@pytest.mark.parametrize("name", ["paper_fig9", "reverse_start", "cluttered_room"])
@pytest.mark.slow
def test_live_batch_sweep_cell_and_teacher_give_identical_records(name):
    scene = load_scene(scene_path(name)).scene
    field = scene.build_field()
    grid = start_grid(scene, 6, 2, field)
    cell = grid.starts[len(grid.starts) // 3]  # a sweep cell's start pose
    sc = scene.with_start(*cell)
    live = _live(sc, field)
    assert live.end_reason != "running" and len(live) > 100

    headless = run(sc, field)
    teacher = run_episodes(scene, teacher_controller(scene, "sliding", field=field), cell[None])[0]
    batch = rollout(scene, cell[None], field, record_paths=True)
    sweep_cell = rollout(scene, grid.starts[[len(grid.starts) // 3]], field, record_paths=True)
    for tr in (headless, teacher):
        assert tr.end_reason == live.end_reason
        for k in Trajectory.ARRAYS:
            np.testing.assert_array_equal(getattr(tr, k), getattr(live, k), err_msg=k)
    path = np.stack([live.x, live.y, live.phi], -1)
    s = summarize(live, sc, field)
    for res in (batch, sweep_cell):
        np.testing.assert_array_equal(res.paths[:, 0], path)
        assert res.end_reason == [live.end_reason] and res.steps[0] == len(live) - 1
        assert res.time[0] == live.t[-1] and res.min_clearance[0] == s["min_clearance"]
        np.testing.assert_array_equal(res.final[0], path[-1])

    # The same cell among all the sweep's robots runs on the vectorized twins: equal to round-off.
    full = rollout(scene, grid.starts, field, record_paths=True)
    i = len(grid.starts) // 3
    np.testing.assert_allclose(full.paths[: len(live), i], path, rtol=0, atol=PATH_ATOL)
    assert full.end_reason[i] == live.end_reason and full.steps[i] == len(live) - 1
    many = run_episodes(scene, SlidingController(scene, field), np.array([cell, cell]))
    for k in Trajectory.ARRAYS:
        np.testing.assert_allclose(getattr(many[1], k), getattr(live, k), rtol=0, atol=PATH_ATOL, err_msg=k)


def test_scene_change_mid_run_continues_the_clock_and_the_pose():
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sim = Simulation(sc)
    sim.step(150)
    x, t = float(sim.x[0]), sim.t
    finer = replace(sc, sim=replace(sc.sim, dt=0.005))
    sim.set_scene(finer)
    assert float(sim.x[0]) == x and sim.t == t
    sim.step(10)
    # a new dt starts a new stretch of t = t0 + k·dt (no running sum)
    assert sim.t == t + 10 * 0.005
    traj = sim.trajectory()
    np.testing.assert_allclose(np.diff(traj.t[150:]), 0.005, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.diff(traj.t[:151]), 0.01, rtol=0, atol=1e-12)


def test_cancel_and_progress_of_an_episode():
    scene = load_scene(scene_path("paper_fig9")).scene
    starts = np.array([[*scene.robot.start, scene.robot.heading]] * 3)
    ev = threading.Event()
    ev.set()
    with pytest.raises(Cancelled):
        Episode(scene, SlidingController(scene), starts, cancel=ev).advance(10)
    seen: list[tuple[float, int]] = []
    ev = threading.Event()

    def progress(frac: float, running: int) -> None:
        seen.append((frac, running))
        if len(seen) == 5:
            ev.set()

    ep = Episode(scene, SlidingController(scene), starts, cancel=ev, progress=progress, progress_every=20)
    with pytest.raises(Cancelled):
        ep.run()
    assert ep.steps_taken == 120  # checked every 20 steps: the check after the 5th progress call stops it
    fracs = [f for f, _ in seen]
    assert all(b > a for a, b in zip(fracs, fracs[1:], strict=False)) and all(r == 3 for _, r in seen)
    done: list[float] = []
    Episode(scene, SlidingController(scene), starts[:2], progress=lambda f, r: done.append(f)).run()
    assert done[-1] == 1.0 and len(done) > 10


def test_guided_episode_measures_clearance_from_the_zones():
    """A controller without a field sample (a direction field) gets its clearance from the scene's zones."""
    scene = load_scene(scene_path("single_ellipse")).scene
    field = scene.build_field()
    goal = np.array(scene.goal)

    def straight(points: np.ndarray) -> np.ndarray:  # head straight for the goal, through the zone
        return np.arctan2(goal[1] - points[:, 1], goal[0] - points[:, 0])

    starts = np.array([[*scene.robot.start, scene.robot.heading], [1.0, 1.0, 0.0]])
    trajs = run_episodes(scene, steer_to(scene, straight, 0.0), starts)
    for tr in trajs:
        d1 = field.evaluate(np.column_stack([tr.x, tr.y])).d1
        np.testing.assert_allclose(tr.clearance, d1, rtol=0, atol=1e-12)
    # an outcome-only episode tracks the same minimum step by step
    ep = Episode(scene, steer_to(scene, straight, 0.0), starts, record="outcome").run()
    np.testing.assert_allclose(ep.min_clearance(), [t.clearance.min() for t in trajs], rtol=0, atol=1e-12)


def test_no_zone_sentinel_is_encoded_and_decoded_in_one_place():
    assert zone_clearance(NO_ZONE_CLEARANCE) is None and zone_clearance(np.inf) is None
    assert zone_clearance(float("nan")) is None and zone_clearance(-0.25) == -0.25
    np.testing.assert_array_equal(recorded_clearance(np.array([0.5, np.inf])), [0.5, NO_ZONE_CLEARANCE])
    empty = replace(load_scene(scene_path("corridor")).scene, obstacles=())
    # the open plane (room.walls = false) without zones has no boundary at all: the sentinel
    open_room = replace(empty, walls=replace(empty.walls, enabled=False))
    traj = run(open_room)
    assert np.all(traj.clearance == NO_ZONE_CLEARANCE) and np.all(traj.zone1 == -1)
    # with walls the margin lines are the boundaries (indices 0..3 here): a finite clearance
    walled = run(empty)
    assert np.all(walled.clearance < 3.0) and np.all(walled.zone1 >= 0)
    assert summarize(traj, open_room)["min_clearance"] is None
    res = rollout(open_room, np.array([[*open_room.robot.start, open_room.robot.heading]] * 2))
    assert np.all(np.isinf(res.min_clearance)) and not res.entered_zone.any()


def test_one_metrics_function_behind_every_summary():
    scene = load_scene(scene_path("paper_fig9")).scene
    a = run(scene)
    b = run(scene.with_start(2.0, 2.0, 0.5))
    m = run_metrics(b)
    s = summarize(b, scene)
    assert all(s[k] == v for k, v in m.items())
    r = replay_metrics(b, a)
    assert all(r[k] == m[k] for k in REPLAY_RUN_KEYS)
    assert m["path_length"] == pytest.approx(float(np.sum(np.hypot(np.diff(b.x), np.diff(b.y)))), abs=1e-12)


class _VectorOnly:
    """The sliding law without its scalar twin: a one-robot episode then runs on the vector path."""

    def __init__(self, scene):
        self.law = SlidingController(scene)
        self.field = self.law.field

    def __call__(self, t, x, y, phi, beta):
        return self.law(t, x, y, phi, beta)


def test_a_live_run_on_the_vector_path_keeps_last_and_its_live_record():
    """Simulation with a controller without a scalar twin (walkers): .last, live_record and the
    trajectory are the vector episode's own, and agree with the scalar run to round-off."""
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    sim = Simulation(sc, controllers=lambda scene, field, prev: _VectorOnly(scene))
    assert not sim.episode.scalar and sim.last is None
    sim.step(300)
    rec = sim.live_record().trajectory()
    ref = sim.episode.trajectories()[0]
    for k in Trajectory.ARRAYS:
        np.testing.assert_array_equal(getattr(rec, k), getattr(ref, k), err_msg=k)
    assert sim.last is not None and sim.last.sample is not None and float(sim.last.theta[0]) == ref.theta[-2]
    scalar = Simulation(sc)
    scalar.step(300)
    np.testing.assert_allclose(rec.x, scalar.trajectory().x, atol=1e-9)
    np.testing.assert_allclose(rec.y, scalar.trajectory().y, atol=1e-9)


def test_row_recorder_keeps_every_row_across_blocks_growth_and_views():
    """The one robot's record: rows wait in blocks and the columns grow, but a view taken at any
    time shows exactly the rows appended so far, and earlier views are never written again."""
    from ispace_viz.core.run.record import RowRecorder

    rec = RowRecorder(capacity=100)
    rng = np.random.default_rng(0)
    rows = []
    views = []
    for i in range(3 * RowRecorder.BLOCK + 37):
        row = tuple(rng.normal(size=11)) + (int(rng.integers(-1, 6)), int(rng.integers(-1, 6)), float(rng.uniform()))
        rec.append_row(row)
        rows.append(row)
        if i % 97 == 0:
            views.append((len(rows), {k: v.copy() for k, v in rec.view().items()}, rec.view()))
    final = rec.view()
    want = {k: np.array([r[j] for r in rows]) for j, k in enumerate(Trajectory.ARRAYS)}
    for k in Trajectory.ARRAYS:
        assert np.array_equal(final[k], want[k]) and final[k].dtype == (int if k.startswith("zone") else float)
    for n, copied, live in views:
        for k in Trajectory.ARRAYS:
            assert np.array_equal(copied[k], want[k][:n]) and np.array_equal(live[k], want[k][:n])

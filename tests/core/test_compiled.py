"""The compiled step equals the numpy engine: per step from identical states, and over whole rollouts."""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.rules import RUNNING
from ispace_viz.core.run import compiled
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.core.run.engine import Cancelled, Episode
from ispace_viz.core.run.sim import SlidingController, control_step
from ispace_viz.core.run.steppers import VectorStepper
from ispace_viz.core.world import WallConfig
from ispace_viz.scene import load_scene
from tests.conftest import PATH_ATOL, SCENES, scene_path
from tests.core.hard_starts import hard_starts, random_scene
from tests.core.test_fast import _close, _poses

pytestmark = pytest.mark.skipif(not kernels.enabled(), reason="compiled kernels off (numba missing or ISPACE_VIZ_KERNELS=numpy)")

#: Shipped scenes without walkers (a walker scene's robot steps among moving zones: numpy engine).
STATIC = [p for p in SCENES if not load_scene(p).scene.walkers]
RANDOM_SEEDS = (3, 4, 12, 21)


def _compiled_controls(scene, field, x, y, phi, beta):
    return compiled.controls(SlidingController(scene, field).compiled, x, y, phi, beta)


@pytest.mark.parametrize("walls,guard", [(True, True), (True, False), (False, True)],
                         ids=["walls-guard", "walls-plain", "open-guard"])
@pytest.mark.parametrize("path", STATIC, ids=[p.stem for p in STATIC])
def test_compiled_step_equals_control_step(path, walls, guard):
    """From the same states (random poses, every zone's band, inside, saddles, along the walls; both laws)
    the compiled controls and field sample are the numpy reference's to 1e-12, indices and flags exactly."""
    scene = load_scene(path).scene
    scene = replace(scene, walls=WallConfig(enabled=walls), controller=replace(scene.controller, guard=guard))
    for law in ("saturated", "paper"):
        sc = replace(scene, controller=replace(scene.controller, law=law))
        field = sc.build_field()
        x, y, phi, beta = _poses(sc, 300, seed=len(path.stem) + 1)
        got = _compiled_controls(sc, field, x, y, phi, beta)
        ref = control_step(sc, field, x, y, phi, beta)
        s = ref.sample
        for j, (name, want) in enumerate((("theta", ref.theta), ("v", ref.v), ("sigma", ref.sigma),
                                          ("beta", ref.beta), ("phi_rho", ref.phi_rho), ("S", ref.S))):
            _close(got[:, j], want, name)
        _close(got[:, 6:8], s.rho, "rho")
        _close(got[:, 8:12].reshape(-1, 2, 2), s.jac, "J")
        _close(got[:, 12], s.d1, "d1")
        _close(got[:, 13], s.d2, "d2")
        np.testing.assert_array_equal(got[:, 14], s.k1)
        np.testing.assert_array_equal(got[:, 15], s.k2)
        _close(got[:, 16], s.lam, "lambda")
        np.testing.assert_array_equal(got[:, 17].astype(bool), s.inside)
        _close(got[:, 18:20], s.normal1, "normal1")
        assert np.isfinite(got[:, :22][:, np.r_[0:12, 16:22]]).all()  # no NaN leaves the step (inside a zone too)
        if sc.obstacles:
            assert s.inside.any()  # the poses reach the push-out rule, where the zone's field divides by zero


def _assert_same_rollout(got, ref, what: str) -> None:
    np.testing.assert_array_equal(got.end_code, ref.end_code, err_msg=f"{what}: end codes")
    np.testing.assert_array_equal(got.steps, ref.steps, err_msg=f"{what}: steps")
    np.testing.assert_array_equal(got.time, ref.time, err_msg=f"{what}: time")
    assert got.robot_steps == ref.robot_steps
    np.testing.assert_allclose(got.paths, ref.paths, rtol=0, atol=PATH_ATOL, err_msg=f"{what}: paths")
    np.testing.assert_allclose(got.final, ref.final, rtol=0, atol=PATH_ATOL, err_msg=f"{what}: final")
    np.testing.assert_allclose(got.min_clearance, ref.min_clearance, rtol=0, atol=PATH_ATOL, err_msg=f"{what}: clearance")
    np.testing.assert_allclose(got.path_length, ref.path_length, rtol=0, atol=1e-6, err_msg=f"{what}: length")


def _rollouts(scene, starts):
    field = scene.build_field()
    got = rollout(scene, starts, field, record_paths=True)
    with kernels.numpy_only():
        ref = rollout(scene, starts, field, record_paths=True)
    return got, ref


def test_rollout_runs_on_the_compiled_stepper_and_numpy_only_on_the_reference():
    scene = load_scene(scene_path("two_ellipses_passage")).scene
    ctl = SlidingController(scene)
    starts = start_grid(scene, 4, 2).starts
    assert isinstance(Episode(scene, ctl, starts, "outcome")._stepper, compiled.CompiledStepper)
    assert isinstance(Episode(scene, ctl, starts, "trajectory")._stepper, compiled.CompiledStepper)
    assert isinstance(Episode(scene, lambda *a: ctl(*a), starts, "outcome")._stepper, VectorStepper)  # no twin
    with kernels.numpy_only():
        assert isinstance(Episode(scene, ctl, starts, "outcome")._stepper, VectorStepper)


@pytest.mark.parametrize("name", ["two_ellipses_passage", "cluttered_room"])
def test_compiled_rollout_equals_the_numpy_rollout(name):
    """Short runs from a grid (the numpy engine is slow at this size): same outcomes, paths within PATH_ATOL."""
    scene = load_scene(scene_path(name)).scene
    scene = replace(scene, sim=replace(scene.sim, duration=6.0))
    starts = start_grid(scene, 4, 2).starts
    got, ref = _rollouts(scene, starts)
    _assert_same_rollout(got, ref, name)
    assert {1, 2} <= set(got.end_code.tolist())  # some reached the goal within 6 s, some ran out of time


@pytest.mark.slow
@pytest.mark.parametrize("path", STATIC, ids=[p.stem for p in STATIC])
def test_compiled_rollout_equals_numpy_on_every_shipped_scene(path):
    """Whole runs from a 4×4 grid × 2 headings until each robot ends: the same end, step for step."""
    scene = load_scene(path).scene
    got, ref = _rollouts(scene, start_grid(scene, 4, 2).starts)
    _assert_same_rollout(got, ref, path.stem)


@pytest.mark.slow
@pytest.mark.parametrize("seed", RANDOM_SEEDS)
def test_compiled_rollout_equals_numpy_in_random_rooms(seed):
    scene = random_scene(seed)
    got, ref = _rollouts(scene, start_grid(scene, 4, 2).starts)
    _assert_same_rollout(got, ref, scene.name)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cluttered_room", "corridor", "random_12"])
def test_compiled_rollout_equals_the_scalar_twin_from_hard_starts(name):
    """From the hard starts (grazing zones, on saddle axes, facing walls) the compiled rollout is the live
    robot's scalar twin run start by start, bit for bit: the same functions, compiled. (Against the numpy
    engine some of these starts part by 1e-4 after a discrete choice taken either way at a near tie — the
    barrier, the exact-step check, β — where a last-bit difference decides; the scalar twin parts from numpy
    there just the same, which is why the numpy comparisons above use grid starts.)"""
    from ispace_viz.core.run.sim import run

    scene = random_scene(12) if name.startswith("random") else load_scene(scene_path(name)).scene
    field = scene.build_field()
    starts = hard_starts(scene, field, 0, 1, small=True)
    kernels.use_for(kernels.MIN_POINTS)
    got = rollout(scene, starts, field, record_paths=True)
    for i, (x, y, h) in enumerate(starts):
        tr = run(scene.with_start(x, y, h), field)
        assert got.steps[i] == len(tr) - 1 and got.end_reason[i] == tr.end_reason
        for j, col in enumerate((tr.x, tr.y, tr.phi)):
            np.testing.assert_array_equal(got.paths[: len(tr), i, j], col)
        assert got.time[i] == tr.t[-1]


def test_compiled_rollout_is_the_same_on_one_thread_and_two():
    scene = load_scene(scene_path("cluttered_room")).scene
    scene = replace(scene, sim=replace(scene.sim, duration=4.0))
    starts = start_grid(scene, 8, 3).starts
    field = scene.build_field()
    with parallel.threads(1):
        one = rollout(scene, starts, field, record_paths=True)
    with parallel.threads(2):
        two = rollout(scene, starts, field, record_paths=True)
    for name in ("final", "end_code", "time", "steps", "min_clearance", "path_length", "paths"):
        np.testing.assert_array_equal(getattr(two, name), getattr(one, name), err_msg=name)


def test_compiled_rollout_reports_progress_and_cancels():
    scene = load_scene(scene_path("two_ellipses_passage")).scene
    starts = start_grid(scene, 6, 2).starts
    calls = []
    rollout(scene, starts, progress=lambda frac, running: calls.append((frac, running)), progress_every=100)
    fracs = [f for f, _ in calls]
    assert len(calls) >= 5 and fracs == sorted(fracs) and calls[-1] == (1.0, 0)
    assert calls[0][1] == len(starts)  # none ends within its first 100 steps
    cancel = threading.Event()
    ep = Episode(scene, SlidingController(scene), starts, "outcome", cancel=cancel)
    assert ep.advance(120) == 120 and ep.running == len(starts)
    cancel.set()
    with pytest.raises(Cancelled):
        ep.advance(100)
    assert np.all(ep.end_code == RUNNING) and ep.steps_taken == 150  # stopped at the next check, every 50 steps


def test_compiled_trajectories_are_the_scalar_twins_records():
    """Several robots recording every column (the learner's sliding-mode teacher runs this way): each
    Trajectory is the one-robot scalar run's record, row for row and bit for bit, its final row too."""
    from ispace_viz.core.run.engine import run_episodes
    from ispace_viz.core.run.record import Trajectory
    from ispace_viz.core.run.sim import run

    scene = load_scene(scene_path("cluttered_room")).scene
    scene = replace(scene, sim=replace(scene.sim, duration=8.0))
    field = scene.build_field()
    starts = start_grid(scene, 3, 2, field).starts
    kernels.use_for(kernels.MIN_POINTS)
    ctl = SlidingController(scene, field)
    assert isinstance(Episode(scene, ctl, starts, "trajectory")._stepper, compiled.CompiledStepper)
    got = run_episodes(scene, ctl, starts)
    for (x, y, h), tr in zip(starts, got, strict=True):
        want = run(scene.with_start(x, y, h), field)
        assert tr.end_reason == want.end_reason and len(tr) == len(want)
        for k in Trajectory.ARRAYS:
            np.testing.assert_array_equal(getattr(tr, k), getattr(want, k), err_msg=k)
    assert {t.end_reason for t in got} == {"goal", "timeout"}
    with kernels.numpy_only():  # and the numpy engine's records agree with them
        ref = run_episodes(scene, ctl, starts)
    for tr, rt in zip(got, ref, strict=True):
        assert len(tr) == len(rt) and tr.end_reason == rt.end_reason
        for k in ("x", "y", "phi", "clearance"):
            np.testing.assert_allclose(getattr(tr, k), getattr(rt, k), rtol=0, atol=PATH_ATOL, err_msg=k)
        np.testing.assert_array_equal(tr.zone1, rt.zone1)


def _one_robot_run(scene, chunks: tuple[int, ...], warm: bool):
    """A Simulation stepped in chunks (cycling through ``chunks``) to its end, with the compiled
    one-robot path on (``warm``) or off; (trajectory, path length, min clearance, compiled steps)."""
    from ispace_viz.core.run.scalar_stepper import ScalarStepper
    from ispace_viz.core.run.sim import Simulation, max_steps_of

    on_compiled = []
    orig = ScalarStepper._advance_compiled

    def spy(self, mod, tables, n):
        got = orig(self, mod, tables, n)
        on_compiled.append(got)
        return got

    was = compiled._WARM.is_set()
    (compiled._WARM.set if warm else compiled._WARM.clear)()
    ScalarStepper._advance_compiled = spy
    try:
        sim = Simulation(scene)
        left, i = max_steps_of(scene), 0
        lasts = []  # the last step's controls after every call (Simulation.last, what the pose push reads)
        while not sim.done and left > 0:
            left -= max(sim.step(chunks[i % len(chunks)]), 1)
            i += 1
            steer, c = sim.last_steering, sim.last  # the cheap read first: it must not need the controls
            assert steer[0] == float(c.theta[0]) and (steer[1] < 0) == (c.sample.d1[0] < 0)
            assert steer[1] == float(c.sample.d1[0]) or not np.isfinite(c.sample.d1[0])
            lasts.append((float(c.theta[0]), float(c.v[0]), float(c.sigma[0]), float(c.beta[0]), float(c.phi_rho[0]),
                          float(c.S[0]), float(c.sample.d1[0]), float(c.sample.rho[0, 0]), float(c.sample.jac[0, 1, 0])))
        ep = sim.episode
        return sim.trajectory(), ep.path_length.copy(), ep._stepper.min_clearance(), sum(on_compiled), lasts
    finally:
        ScalarStepper._advance_compiled = orig
        (compiled._WARM.set if was else compiled._WARM.clear)()


@pytest.mark.parametrize("path", STATIC, ids=[p.stem for p in STATIC])
def test_the_one_robot_run_on_the_compiled_step_is_the_python_twins(path, monkeypatch):
    """Once the compiled rollout is loaded, a one-robot run (the live loop, `run`, a replay) steps on it:
    the record, path length, clearance, end and last controls (computed when asked, from the last
    step's starting state) are the Python twin's, bit for bit, stepped in the live loop's chunks, one
    step at a time, all at once, and all at once in blocks of 97 steps."""
    from ispace_viz.core.run import scalar_stepper
    from ispace_viz.core.run.record import Trajectory

    assert compiled.preload()
    scene = load_scene(path).scene
    want, plen, minc, none, last = _one_robot_run(scene, (3, 4), warm=False)
    assert none == 0
    for chunks, block in (((3, 4), scalar_stepper.COMPILED_BLOCK), ((1,), scalar_stepper.COMPILED_BLOCK),
                          ((10**9,), scalar_stepper.COMPILED_BLOCK), ((10**9,), 97)):
        monkeypatch.setattr(scalar_stepper, "COMPILED_BLOCK", block)  # "to the end" in one call, in blocks of 97 steps
        got, plen2, minc2, used, last2 = _one_robot_run(scene, chunks, warm=True)
        assert used >= len(want) - 1  # the compiled step took every step (the final row is not a step)
        assert got.end_reason == want.end_reason and len(got) == len(want)
        for k in Trajectory.ARRAYS:
            np.testing.assert_array_equal(getattr(got, k), getattr(want, k), err_msg=k)
        np.testing.assert_array_equal(plen2, plen)
        np.testing.assert_array_equal(minc2, minc)
        if chunks == (3, 4):
            assert last2 == last  # the last step's controls after every call, bit for bit
        else:
            assert last2[-1] == last[-1]


@pytest.mark.parametrize("name", ["cluttered_room", "corridor", "reverse_start"])
def test_the_one_robot_compiled_path_carries_beta_through_the_fold_hysteresis(name):
    """Starts whose heading is just past the fold (|φ_ρ − φ| = π/2 + half the refold margin): the robot
    backs off (β = −1) and holds it while |held| stays within the margin, where a fresh fold would
    pick β = +1 — so each call's last (Python) step must get the compiled block's β. Stepped in the
    live loop's chunks, every run is the Python twin's bit for bit."""
    from ispace_viz.core.run.record import Trajectory

    assert compiled.preload()
    scene = load_scene(scene_path(name)).scene
    field = scene.build_field()
    starts = start_grid(scene, 4, 1, field).starts
    phi_rho = control_step(scene, field, starts[:, 0], starts[:, 1], starts[:, 2], np.zeros(len(starts))).phi_rho
    reversed_runs = 0
    for (x, y, _), pr in zip(starts, phi_rho, strict=True):
        h = float(pr) + 0.5 * np.pi + 0.5 * scene.controller.refold_margin
        sc = replace(scene.with_start(x, y, h), sim=replace(scene.sim, duration=4.0))
        want, *_, want_last = _one_robot_run(sc, (1, 3, 4), warm=False)
        got, *_, got_last = _one_robot_run(sc, (1, 3, 4), warm=True)
        assert got_last == want_last
        reversed_runs += bool(want.beta[0] < 0)
        assert len(got) == len(want) and got.end_reason == want.end_reason
        for k in Trajectory.ARRAYS:
            np.testing.assert_array_equal(getattr(got, k), getattr(want, k), err_msg=k)
    assert reversed_runs >= len(starts) // 2  # most of them start backing off

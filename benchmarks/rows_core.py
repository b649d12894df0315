"""Rows on the navigation core: field evaluation, the single-robot step, batch rollouts."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from benchmarks import irsim_peer
from benchmarks.harness import Row, Stat, host_probe_ms, measure, measure_interleaved, not_available
from benchmarks.loop_baseline import loop_field, loop_zone_fields
from benchmarks.scenes import shipped, three_zone_scene
from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.control.robot import tricycle_step
from ispace_viz.core.run import compiled
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.core.run.sim import Simulation, control_step


def _scaled(s: Stat, factor: float) -> Stat:
    return Stat(s.median * factor, s.lo * factor, s.hi * factor, s.n, _scaled(s.other, factor) if s.other else None)


def grid_points(room: tuple[float, float], n: int) -> np.ndarray:
    xs = np.linspace(0.0, room[0], n)
    ys = np.linspace(0.0, room[1], n)
    X, Y = np.meshgrid(xs, ys)
    return np.stack([X.ravel(), Y.ravel()], -1)


def row_field(quick: bool) -> Row:
    """ρ + J of the blended field on an n×n grid of the 6-zone scene vs a per-point Python loop.

    Wall clock for both (ours runs on every core); the detail gives ours on one thread and the
    numpy path alone (no compiled kernels), measured in the same run.
    """
    from dataclasses import replace

    # the loop baseline blends the zones only: compare on the open plane (room.walls = false)
    scene = shipped("cluttered_room")
    scene = replace(scene, walls=replace(scene.walls, enabled=False))
    field = scene.build_field()
    K = len(field.ellipses)
    n = 60 if quick else 200
    pts = grid_points(scene.room, n)
    row = Row(f"field ρ + J, {n}×{n} grid × {K} ellipses",
              f"NavigationField.evaluate ({kernels_label()}, {parallel.workers()} threads)",
              "per-point Python loop (benchmarks/loop_baseline.py)", "≥ 100× and ≥ 10 M point·ellipse/s")
    reps = 3 if quick else 9

    def one_thread() -> None:
        with parallel.threads(1):
            field.evaluate(pts)

    def numpy_path() -> None:
        with parallel.threads(1), kernels.numpy_only():
            field.evaluate(pts)

    with parallel.threads(1), kernels.numpy_only():
        same = _same_sample(field.evaluate(pts), field.evaluate(pts))
    with kernels.numpy_only(), parallel.threads(1):
        ref = field.evaluate(pts)
    fast = field.evaluate(pts)
    rel = max(float((np.abs(fast.rho - ref.rho) / np.maximum(1.0, np.abs(ref.rho))).max()),
              float((np.abs(fast.jac - ref.jac) / np.maximum(1.0, np.abs(ref.jac))).max()))
    m = 150 if quick else 4000
    sub = pts[np.random.default_rng(0).choice(len(pts), m, replace=False)]
    rho, jac = loop_field(field, sub, scene.field.q)
    got = field.evaluate(sub)
    err = max(float(np.abs(rho - got.rho).max()), float(np.abs(jac - got.jac).max()))
    if not (err < 1e-8 and same):
        return not_available(row, f"loop baseline disagrees with evaluate by {err:.3g}")
    st = measure_interleaved({"ours": lambda: field.evaluate(pts), "one": one_thread, "numpy": numpy_path,
                              "loop": lambda: loop_field(field, sub, scene.field.q)}, repeats=reps, clock="wall")
    row.ours_stat, one, plain = st["ours"], st["one"], st["numpy"]
    row.baseline_stat = _scaled(st["loop"], len(pts) / m)
    rate = len(pts) * K / row.ours_stat.median
    row.met = bool(row.ratio >= 100 and rate >= 1e7)
    cpu_ours, cpu_loop = row.ours_stat.other.median, row.baseline_stat.other.median
    row.detail = (f"{rate / 1e6:.1f} M point·ellipse/s; wall clock; 1 thread {one.median * 1e3:.2f} ms "
                  f"(threads {one.median / row.ours_stat.median:.2f}×), numpy path alone {plain.median * 1e3:.2f} ms; "
                  f"ρ, J within {rel:.0e} (relative) of the numpy path; "
                  f"CPU time: ours {cpu_ours * 1e3:.2f} ms (all threads), loop {cpu_loop:.2f} s; "
                  f"loop timed on {m} points and scaled; agree to {err:.1e}")
    row.extra = {"point_ellipse_per_s": rate, "points": len(pts), "ellipses": K, "max_abs_diff": err,
                 "one_thread_s": one.median, "numpy_path_s": plain.median, "max_rel_diff_numpy_path": rel}
    return row


def kernels_label() -> str:
    return "compiled kernels" if kernels.enabled() else "numpy"


def _same_sample(a, b) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)


def row_zone_fields(quick: bool) -> Row:
    """Every zone's own ρ + J (Joukowski map, SPEC §3) at every grid point: the field maths alone."""
    from ispace_viz.core.field.navigation import _zone_derivatives, rho_and_jacobian

    scene = shipped("cluttered_room")
    field = scene.build_field()
    K = len(field.ellipses)
    n = 60 if quick else 200
    pts = grid_points(scene.room, n)
    z = (pts[:, 0] + 1j * pts[:, 1])[:, None]
    row = Row(f"zone fields ρ + J, {n}×{n} grid × {K} ellipses", "_zone_derivatives over all pairs (vectorized)",
              "per-point, per-zone Python loop", "- (informational)")

    def ours():
        F, dF, _, _ = _zone_derivatives(z, field.zones)
        return rho_and_jacobian(F, dF)

    m = 150 if quick else 3000
    idx = np.random.default_rng(1).choice(len(pts), m, replace=False)
    rho, jac = loop_zone_fields(field, pts[idx], scene.field.q)
    r_ours, j_ours = ours()
    ok = np.isfinite(rho).all(axis=-1)
    err = max(float(np.abs(rho - r_ours[idx])[ok].max()), float(np.abs(jac - j_ours[idx])[ok].max()))
    if not err < 1e-8:
        return not_available(row, f"loop baseline disagrees by {err:.3g}")
    st = measure_interleaved({"ours": ours, "loop": lambda: loop_zone_fields(field, pts[idx], scene.field.q)},
                             repeats=3 if quick else 7)
    row.ours_stat = st["ours"]
    row.baseline_stat = _scaled(st["loop"], len(pts) / m)
    rate = len(pts) * K / row.ours_stat.median
    row.detail = (f"{rate / 1e6:.1f} M point·ellipse/s; no closest-zone switching (compare the row above); "
                  f"loop timed on {m} points and scaled; agree to {err:.1e}")
    row.extra = {"point_ellipse_per_s": rate}
    return row


def _single_stepper(scene):
    sim = Simulation(scene)

    def step() -> None:
        if sim.step(1) == 0:
            sim.reset()
            sim.step(1)

    return step


def _python_twin_stepper(scene, number: int):
    """``number`` steps of Simulation.step(1) on the Python twin (the compiled rollout switched off
    for them, as in a process that has not loaded it)."""
    step = _single_stepper(scene)

    def steps() -> None:
        with kernels.numpy_only():
            for _ in range(number):
                step()

    return steps


def row_step(quick: bool) -> Row:
    """One controller + kinematics step with 3 zones: ours vs IR-SIM's acker env.step().

    Ours is ``Simulation.step(1)`` as the server and any process that has run a batch take it: on
    the compiled rollout (loaded first); the Python twin's step, what a fresh process takes until
    then, is timed in the same rounds and given in the detail."""
    scene = three_zone_scene()
    row = Row("one controller + kinematics step, 3 zones", "Simulation.step (compiled one-robot step)",
              "IR-SIM acker env.step(), 3 obstacles, display off", "≤ 1/5 of its time")
    reps, number = (3, 100) if quick else (9, 500)
    compiled.preload()
    reason = irsim_peer.available()
    if reason:
        row.ours_stat = measure(_single_stepper(scene), repeats=reps, number=number)
        return not_available(row, reason)
    _, step = irsim_peer.step_env()
    st = measure_interleaved({"ours": _single_stepper(scene), "twin": _python_twin_stepper(scene, number),
                              "irsim": step}, repeats=reps, number={"ours": number, "twin": 1, "irsim": number},
                             warmup=5)
    row.ours_stat, row.baseline_stat = st["ours"], st["irsim"]
    twin = _scaled(st["twin"], 1.0 / number)
    row.met = bool(row.ratio >= 5)
    row.detail = (f"ours {1 / row.ours_stat.median:,.0f} steps/s, IR-SIM {1 / row.baseline_stat.median:,.0f} steps/s; "
                  f"the Python twin (a process without the compiled rollout loaded) {1 / twin.median:,.0f} steps/s, "
                  f"{row.baseline_stat.median / twin.median:.1f}× IR-SIM")
    row.extra = {"python_twin_s": twin.median}
    return row


def row_fast_path(quick: bool) -> Row:
    """The single robot's step: the scalar fast path (the Python twin) vs the vectorized kernel called with N = 1."""
    scene = shipped("cluttered_room")
    field = scene.build_field()
    row = Row("single-robot step, 6 zones: fast path vs kernel", "Simulation.step (scalar fast path)",
              "control_step + tricycle_step, N = 1", "- (informational)")
    reps, number = (3, 100) if quick else (9, 500)
    r = scene.robot
    state = {"x": np.array([r.start[0]]), "y": np.array([r.start[1]]), "phi": np.array([r.heading]),
             "beta": np.zeros(1)}

    def kernel_step() -> None:
        res = control_step(scene, field, state["x"], state["y"], state["phi"], state["beta"])
        state["beta"] = res.beta
        state["x"], state["y"], state["phi"] = tricycle_step(state["x"], state["y"], state["phi"], res.v, res.theta,
                                                             r.wheelbase, scene.sim.dt)

    st = measure_interleaved({"ours": _python_twin_stepper(scene, number), "kernel": kernel_step}, repeats=reps,
                             number={"ours": 1, "kernel": number})
    row.ours_stat, row.baseline_stat = _scaled(st["ours"], 1.0 / number), st["kernel"]
    row.detail = (f"fast path {1 / row.ours_stat.median:,.0f} steps/s, kernel {1 / row.baseline_stat.median:,.0f} "
                  "steps/s")
    return row


#: Issue 23: a batch of 10,000 robots at ≥ 5 M robot-steps/s on the 2-core machine (issue 13 asked 1 M).
BATCH_RATE = 5e6
BATCH_GOAL = "≥ 5 M robot-steps/s"


def row_batch(quick: bool) -> Row:
    """10,000 robots at once (sweep engine) vs our single-robot loop run 10,000 times."""
    scene = shipped("cluttered_room")
    duration = 1.0 if quick else 5.0  # short enough that (almost) every robot runs the whole time
    scene = replace(scene, sim=replace(scene.sim, duration=duration))
    field = scene.build_field()
    grid = start_grid(scene, 12 if quick else 40, 4 if quick else 8, field)
    n = min(500 if quick else 10_000, len(grid.starts))
    starts = grid.starts[:n]
    row = Row(f"batch rollouts, {n:,} robots", "core.batch.rollout (sweep engine)",
              f"Simulation run × {n:,}", BATCH_GOAL)
    last = {}

    def batch() -> None:
        last["res"] = rollout(scene, starts, field)

    m = 3 if quick else 12
    sample = starts[np.linspace(0, n - 1, m).astype(int)]

    def singles() -> None:
        steps = 0
        for x, y, h in sample:
            sim = Simulation(scene.with_start(x, y, h), field)
            steps += sim.step(10**9)
        last["single_steps"] = steps

    def batch_one_thread() -> None:
        with parallel.threads(1):
            batch()

    # one untimed call of each first (the first batch in a process pays one-off costs a steady stream of
    # sweeps does not: allocator growth, the kernels' first calls), then interleaved repeats; the host's
    # speed probe on both sides (this row's goal is an absolute rate, and the host's speed moves it)
    probe = [host_probe_ms()]
    st = measure_interleaved({"ours": batch, "singles": singles}, repeats=1 if quick else 5, warmup=1,
                             clock="wall")
    one = measure(batch_one_thread, repeats=1, warmup=0, clock="wall")
    probe.append(host_probe_ms())
    robot_steps = last["res"].robot_steps
    row.ours_stat = st["ours"]
    row.baseline_stat = _scaled(st["singles"], robot_steps / last["single_steps"])
    rate = robot_steps / row.ours_stat.median
    row.met = bool(rate >= BATCH_RATE)
    cpu_ours, cpu_loop = row.ours_stat.other.median, row.baseline_stat.other.median
    row.detail = (f"{rate / 1e6:.2f} M robot-steps/s ({robot_steps:,} robot-steps, {duration:g} s simulated); "
                  f"wall clock, {parallel.workers()} threads; "
                  f"CPU time {cpu_ours:.2f} s (all threads), single loop {cpu_loop:.1f} s; 1 thread {one.median:.2f} s "
                  f"(threads {one.median / row.ours_stat.median:.2f}×); single loop timed on {m} starts and scaled; "
                  f"host speed probe {probe[0]:.1f} → {probe[1]:.1f} ms")
    row.extra = {"robot_steps": robot_steps, "robot_steps_per_s": rate, "robots": n, "one_thread_s": one.median,
                 "probe_ms": probe}
    return row


ROWS = [row_field, row_step, row_fast_path, row_batch, row_zone_fields]
for _fn, _name, _goal in [(row_field, "field ρ + J", "≥ 100× and ≥ 10 M point·ellipse/s"),
                          (row_zone_fields, "zone fields ρ + J", "-"),
                          (row_step, "one controller + kinematics step, 3 zones", "≤ 1/5 of its time"),
                          (row_fast_path, "single-robot step: fast path vs kernel", "-"),
                          (row_batch, "batch rollouts", BATCH_GOAL)]:
    _fn.row_name, _fn.row_goal = _name, _goal

"""Batch rollouts: many robots in one scene at once, the same maths as the single-robot run.

Every step evaluates :func:`ispace_viz.core.sim.control_step` and
:func:`ispace_viz.core.robot.tricycle_step` on the arrays of the robots still running, then ends
each robot by the same rules and in the same order as :class:`ispace_viz.core.sim.Simulation`
(goal within tolerance, then leaving the room, then the duration). The state arrays are kept
compact (only running robots), so a robot that stopped costs nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.field import NavigationField
from ispace_viz.core.robot import tricycle_step
from ispace_viz.core.sim import control_step
from ispace_viz.core.world import Scene

Array = np.ndarray

#: Per-robot end codes (index into this tuple), the names match ``Trajectory.end_reason``.
END_REASONS = ("running", "goal", "timeout", "left_room")
GOAL, TIMEOUT, LEFT_ROOM = 1, 2, 3


@dataclass
class BatchResult:
    """Outcome of each of N robots (all arrays of shape (N,) unless noted).

    Attributes:
        starts: (N, 3) start poses [x m, y m, heading rad].
        reached: goal reached within tolerance.
        end_code: index into :data:`END_REASONS`.
        time: time at the end of the robot's run, s (its time to goal where ``reached``).
        steps: steps taken.
        min_clearance: smallest signed distance to a security zone over every recorded state,
            including the final one, m (negative: a zone was entered; +inf without zones).
        entered_zone: min_clearance < 0.
        final: (N, 3) final poses.
        robot_steps: total robot-steps simulated.
        seconds: wall-clock time of the rollout, s.
        paths: (T+1, N, 3) poses per step when recorded (rows after a robot's end repeat its
            final pose), else None.
    """

    starts: Array
    reached: Array
    end_code: Array
    time: Array
    steps: Array
    min_clearance: Array
    entered_zone: Array
    final: Array
    robot_steps: int
    seconds: float
    paths: Array | None = None

    @property
    def end_reason(self) -> list[str]:
        return [END_REASONS[c] for c in self.end_code]

    def __len__(self) -> int:
        return int(self.starts.shape[0])


def max_steps_of(scene: Scene) -> int:
    """The step budget of one run, as in :func:`ispace_viz.core.sim.run`."""
    return int(np.ceil(scene.sim.duration / scene.sim.dt)) + 1


def rollout(
    scene: Scene,
    starts: Array,
    field: NavigationField | None = None,
    record_paths: bool = False,
    progress: Callable[[float, int], None] | None = None,
    progress_every: int = 50,
) -> BatchResult:
    """Simulate every start pose until its goal, its duration or it leaves the room.

    Args:
        scene: the scene (its robot start pose is ignored).
        starts: (N, 3) start poses [x, y, heading].
        field: the scene's field (built when None).
        record_paths: keep every pose of every robot (memory (T+1)·N·3 floats: small N only).
        progress: called every ``progress_every`` steps and at the end with (fraction done 0..1,
            robots still running).
        progress_every: steps between progress calls.

    Returns:
        A :class:`BatchResult`.
    """
    t_wall = time.perf_counter()
    field = field if field is not None else scene.build_field()
    st = np.array(starts, dtype=float).reshape(-1, 3)
    n = st.shape[0]
    dt, duration = scene.sim.dt, scene.sim.duration
    L = scene.robot.wheelbase
    gx, gy = scene.goal
    tol = scene.goal_tolerance
    W, D = scene.room
    max_steps = max_steps_of(scene)

    final = st.copy()
    end_code = np.zeros(n, dtype=np.int8)
    end_time = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    min_c = np.full(n, np.inf)
    paths = np.empty((max_steps + 1, n, 3)) if record_paths else None
    if paths is not None:
        paths[0] = st

    ids = np.arange(n)
    x, y, phi = st[:, 0].copy(), st[:, 1].copy(), st[:, 2].copy()
    beta = np.zeros(n)
    mc = min_c.copy()
    t = 0.0
    robot_steps = 0
    done_steps = 0
    for k in range(1, max_steps + 1):
        if ids.size == 0:
            break
        done_steps = k
        res = control_step(scene, field, x, y, phi, beta)
        np.minimum(mc, res.sample.d1, out=mc)
        beta = res.beta
        x, y, phi = tricycle_step(x, y, phi, res.v, res.theta, L, dt)
        t += dt
        robot_steps += ids.size
        if paths is not None:
            paths[k] = paths[k - 1]
            paths[k, ids] = np.stack([x, y, phi], -1)
        goal = np.hypot(x - gx, y - gy) <= tol
        left = ~goal & ~((x >= 0.0) & (x <= W) & (y >= 0.0) & (y <= D))
        timeout = ~goal & ~left & (t >= duration - 1e-9)
        end = goal | left | timeout
        if end.any():
            e = ids[end]
            end_code[e] = np.where(goal[end], GOAL, np.where(left[end], LEFT_ROOM, TIMEOUT))
            end_time[e] = t
            steps[e] = k
            final[e, 0], final[e, 1], final[e, 2] = x[end], y[end], phi[end]
            min_c[e] = mc[end]
            keep = ~end
            ids, x, y, phi, beta, mc = ids[keep], x[keep], y[keep], phi[keep], beta[keep], mc[keep]
        if progress is not None and k % progress_every == 0:
            progress(max(k / max_steps, 1.0 - ids.size / max(n, 1)), int(ids.size))
    if ids.size:  # only if max_steps ran out before the duration (never with run()'s budget)
        final[ids, 0], final[ids, 1], final[ids, 2] = x, y, phi
        min_c[ids] = mc
        steps[ids] = done_steps
        end_time[ids] = t
    if paths is not None:
        paths = paths[: done_steps + 1]
    # The single run also records the final state's clearance (its trajectory's last row).
    if n:
        np.minimum(min_c, field.evaluate(final[:, :2]).d1, out=min_c)
    if progress is not None:
        progress(1.0, 0)
    return BatchResult(
        starts=st, reached=end_code == GOAL, end_code=end_code, time=end_time, steps=steps,
        min_clearance=min_c, entered_zone=min_c < 0, final=final, robot_steps=int(robot_steps),
        seconds=time.perf_counter() - t_wall, paths=paths,
    )


@dataclass(frozen=True)
class StartGrid:
    """Start poses on an n×n grid of cell centres of the free floor × K headings.

    Attributes:
        xs, ys: (n,) cell-centre coordinates, m.
        headings: (K,) start headings, rad (2πk/K).
        free: (n, n) bool, [i, j] for (xs[i], ys[j]): outside every security zone and farther
            than the goal tolerance from the goal.
        index: (M, 3) int (i, j, k) of each start.
        starts: (M, 3) poses [x, y, heading].
    """

    xs: Array
    ys: Array
    headings: Array
    free: Array
    index: Array
    starts: Array


def start_grid(scene: Scene, n: int, k: int, field: NavigationField | None = None) -> StartGrid:
    """The sweep's start poses: every free cell centre of an n×n grid × k headings."""
    if n < 1 or k < 1:
        raise ValueError(f"grid size and headings must be ≥ 1 (got {n}, {k})")
    field = field if field is not None else scene.build_field()
    W, D = scene.room
    xs = (np.arange(n) + 0.5) * (W / n)
    ys = (np.arange(n) + 0.5) * (D / n)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel()], -1)
    free = np.hypot(pts[:, 0] - scene.goal[0], pts[:, 1] - scene.goal[1]) > scene.goal_tolerance
    if field.ellipses:
        free &= field.evaluate(pts).d1 > 0
    free = free.reshape(n, n)
    headings = 2 * np.pi * np.arange(k) / k
    ii, jj = np.nonzero(free)
    index = np.stack([np.repeat(ii, k), np.repeat(jj, k), np.tile(np.arange(k), ii.size)], -1)
    starts = np.stack([xs[index[:, 0]], ys[index[:, 1]], headings[index[:, 2]]], -1)
    return StartGrid(xs, ys, headings, free, index.astype(np.int64), starts)

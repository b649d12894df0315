"""Batch rollouts: many robots in one scene at once (the engine of ``ispace-viz sweep``).

:func:`rollout` is an :class:`~ispace_viz.core.run.engine.Episode` of N robots under the sliding-mode
law: the same run rules, time grid and maths as the single-robot run (one robot runs on the scalar
twins, exactly as :class:`~ispace_viz.core.run.sim.Simulation`). With numba the robots run on that
same step compiled (:mod:`ispace_viz.core.run.compiled`, both cores); without it (or in
``kernels.numpy_only()``) on the numpy engine, which keeps the state arrays compact (only running
robots), so a robot that stopped costs nothing on either.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from ispace_viz.core.backend import kernels, parallel
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.rules import END_REASONS, GOAL, max_steps_of
from ispace_viz.core.run.engine import Controls, Episode
from ispace_viz.core.run.metrics import detour
from ispace_viz.core.run.sim import SlidingController
from ispace_viz.core.world import Scene

Array = np.ndarray

__all__ = ["BatchResult", "END_REASONS", "StartGrid", "max_steps_of", "rollout", "start_grid"]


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
        path_length: m travelled by each robot (every integration step); None if not measured.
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
    path_length: Array | None = None

    def detour(self, scene: Scene) -> Array:
        """(N,) path length over the straight line from each start to the goal's tolerance circle
        (:func:`ispace_viz.core.run.metrics.detour`; NaN: not measured)."""
        if self.path_length is None:
            return np.full(len(self), np.nan)
        d = detour(self.path_length, self.starts[:, :2], scene.goal, scene.goal_tolerance)
        return np.asarray(d, dtype=float).reshape(-1)

    @property
    def end_reason(self) -> list[str]:
        return [END_REASONS[c] for c in self.end_code]

    def __len__(self) -> int:
        return int(self.starts.shape[0])


#: Robots per block of the batch's controller calls (each robot is independent; the blocks depend
#: only on the number of robots). Larger blocks mean fewer numpy calls per robot-step: 1 block of
#: 10,000 robots took 0.78–0.82 s of CPU per million robot-steps, 2 blocks 0.83 s, 4 blocks 0.94 s.
ROBOT_BLOCK = 16_384


class BlockedController:
    """A controller applied in fixed blocks of robots, one block after the other (same results, any threads).

    Both cores work inside each block: the compiled kernels split their points over the thread
    pool (:func:`ispace_viz.core.backend.kernels._launch`), while the numpy glue between them runs on this
    thread. Running whole blocks on two threads instead made the glue of the two contend for the
    GIL (a hand-off at nearly every numpy call): two threads took 1.5× the time of one.
    """

    def __init__(self, inner: SlidingController, block: int | None = None) -> None:
        self.inner, self.block = inner, int(block if block is not None else ROBOT_BLOCK)

    def __getattr__(self, name: str):  # the scalar twin and anything else the engine asks for
        return getattr(self.inner, name)

    def __call__(self, t, x: Array, y: Array, phi: Array, beta: Array) -> Controls:
        bounds = parallel.chunk_bounds(x.shape[0], self.block)
        if len(bounds) <= 1:
            return self.inner(t, x, y, phi, beta)
        per_robot = np.ndim(t) > 0
        parts = parallel.map_chunks(
            lambda i, j: self.inner(t[i:j] if per_robot else t, x[i:j], y[i:j], phi[i:j], beta[i:j]), bounds,
            threads=1)
        out = {f.name: np.concatenate([getattr(c, f.name) for c in parts]) for f in fields(Controls)
               if f.name != "sample"}
        samples = [c.sample for c in parts]
        if all(s is not None for s in samples):
            out["sample"] = type(samples[0])(**{f.name: np.concatenate([getattr(s, f.name) for s in samples])
                                                for f in fields(samples[0])})
        return Controls(**out)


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
    # A large batch loads the compiled kernels once, before its blocks (robots × steps of work).
    kernels.use_for(len(starts) * max_steps_of(scene))
    ep = Episode(scene, BlockedController(SlidingController(scene, field)), starts,
                 "paths" if record_paths else "outcome",
                 progress=progress, progress_every=progress_every).run()
    code = ep.end_code.copy()
    min_c = ep.min_clearance()
    return BatchResult(
        starts=ep.starts, reached=code == GOAL, end_code=code, time=ep.end_time.copy(), steps=ep.steps.copy(),
        min_clearance=min_c, entered_zone=min_c < 0, final=ep.pose(), robot_steps=int(ep.robot_steps),
        seconds=time.perf_counter() - t_wall, paths=ep.paths(), path_length=ep.path_length.copy(),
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

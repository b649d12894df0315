"""Many starts among walkers, each with its own walkers run (the outcome map and ``sweep`` of a walker scene).

:func:`walker_rollout` is :func:`ispace_viz.core.run.batch.rollout` for a scene with walkers: start k
gets world k, a copy of the scene's walkers that starts with it (they react to that robot only, or to
none), and every robot runs on the engine under the scene's own ``[space]`` navigation
(:func:`~ispace_viz.learn.crowd_nav.walker_controller_for`: the field rebuilt from the walkers' zones,
or the crowd navigation). The result is a :class:`WalkerBatch`: the batch's outcome per start plus
whether its robot's body touched a walker's.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.rules import GOAL
from ispace_viz.core.run.batch import BatchResult
from ispace_viz.core.run.engine import Episode
from ispace_viz.core.world import Scene
from ispace_viz.learn.crowd_nav import walker_controller_for
from ispace_viz.learn.prediction import HabitModel

Array = np.ndarray


@dataclass
class WalkerBatch(BatchResult):
    """A :class:`~ispace_viz.core.run.batch.BatchResult` among walkers.

    Attributes:
        collided: (N,) the robot's body overlapped a walker's body during its run.
        min_walker_distance: (N,) smallest body-to-body distance to its walkers, m (inf: none).
    """

    collided: Array | None = None
    min_walker_distance: Array | None = None


def habit_models(scene: Scene, seed: int = 0) -> list[HabitModel] | None:
    """The observation phase's models when the scene predicts by habit (None otherwise), with the seed
    ``ispace-viz run`` uses."""
    if not scene.walkers or scene.space.predict != "habit":
        return None
    from ispace_viz.learn.habits import observe

    return [o.model for o in observe(scene, seed=seed)]


def walker_rollout(scene: Scene, starts: Array, models: list[HabitModel] | None = None,
                   progress: Callable[[float, int], None] | None = None, progress_every: int = 50) -> WalkerBatch:
    """Run every start (N, 3) among its own copy of the scene's walkers (see the module docstring).

    Args:
        scene: a scene with walkers (its robot start pose is ignored).
        starts: (N, 3) start poses [x, y, heading].
        models: one learned habit model per walker for ``predict = "habit"`` (observed here if None).
        progress: as :func:`~ispace_viz.core.run.batch.rollout`'s (it may raise to cancel).
    """
    t_wall = time.perf_counter()
    starts = np.asarray(starts, dtype=float).reshape(-1, 3)
    k, nw = len(starts), len(scene.walkers)
    if scene.space.predict == "habit" and models is None:
        models = habit_models(scene)
    walkers = tuple(scene.walkers) * k
    world = np.repeat(np.arange(k), nw)
    ctrl = walker_controller_for(scene)(scene, None, None, None if models is None else list(models) * k,
                                        walkers=walkers, world=world, worlds=k)
    ep = Episode(scene, ctrl, starts, "outcome", progress=progress, progress_every=progress_every)
    ctrl.episode = ep
    ep.run()
    rec = ctrl.record.arrays()
    gaps, ts = rec["gap"], rec["t"]
    min_gap = np.full(k, np.inf)
    if gaps.size and nw:
        # rows while each robot ran (after its end its walkers may still move)
        alive = ts[:, None] <= ep.end_time[None, :] + 1e-9  # (T, K)
        g = np.where(alive[:, world], gaps, np.inf).min(axis=0)  # (W,)
        min_gap = g.reshape(k, nw).min(axis=1)
    code = ep.end_code.copy()
    min_c = ep.min_clearance()
    return WalkerBatch(starts=ep.starts, reached=code == GOAL, end_code=code, time=ep.end_time.copy(),
                       steps=ep.steps.copy(), min_clearance=min_c, entered_zone=min_c < 0, final=ep.pose(),
                       robot_steps=int(ep.robot_steps), seconds=time.perf_counter() - t_wall,
                       path_length=ep.path_length.copy(), collided=min_gap < 0, min_walker_distance=min_gap)


__all__ = ["WalkerBatch", "habit_models", "walker_rollout"]

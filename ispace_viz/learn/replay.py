"""Closed-loop replay of a learned guiding model (docs/learn.md, step 5 'Replay').

The replayed robot is the teacher's: same tricycle, same sliding-mode steering law (docs/maths.md
§Sliding-mode tracking), the target heading being the model's direction atan2(y) and S its rate
along the heading by central differences (or 0). Nothing keeps it out of the zones: if the model
steers into one, that is a result (``entered_zone`` in the metrics). An optional *safety layer* —
off unless asked for, and reported in the metrics — removes the inward normal component of the
model's direction within a margin of the nearest zone.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, signed_distances
from ispace_viz.core.run.engine import run_episodes
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.world import Scene
from ispace_viz.learn.models import GuidingModel
from ispace_viz.learn.rollout import DirectionField, steer_to

Array = np.ndarray

#: Within this distance of a zone the optional safety layer acts, m.
SAFETY_MARGIN_M = 0.1


def safety_layer(scene: Scene, direction: DirectionField, margin_m: float = SAFETY_MARGIN_M) -> DirectionField:
    """Wrap a direction field so it never points into the nearest zone within margin_m."""
    if not scene.obstacles:
        return direction
    ells = EllipseArrays.of(scene.obstacles)

    def safe(points: Array) -> Array:
        ang = direction(points)
        u = np.stack([np.cos(ang), np.sin(ang)], -1)
        d, n = signed_distances(points, ells)
        k = np.argmin(d, axis=1)
        rows = np.arange(len(k))
        nk, dk = n[rows, k], d[rows, k]
        inward = np.minimum(np.einsum("nc,nc->n", u, nk), 0.0)
        act = dk < margin_m
        u = np.where(act[:, None], u - inward[:, None] * nk, u)
        # Straight into the zone leaves nothing: slide along it (anticlockwise) instead.
        dead = act & (np.hypot(u[:, 0], u[:, 1]) < 1e-9)
        u = np.where(dead[:, None], np.stack([-nk[:, 1], nk[:, 0]], -1), u)
        return np.arctan2(u[:, 1], u[:, 0])

    return safe


def model_field(model: GuidingModel, scene: Scene) -> DirectionField:
    """The model's world-frame direction field on the scene's map."""
    return lambda points: model.direction(points, scene)


def replay(model: GuidingModel, scene: Scene, starts: Array | None = None, fd_step_m: float = 0.0,
           safety: bool = False, cancel: threading.Event | None = None,
           progress: Callable[[float], None] | None = None) -> list[Trajectory]:
    """Replay the model from start poses (N, 3) (default: the scene's start); one Trajectory each.

    Args:
        model: a fitted PBG or VFB.
        scene: the scene (map, robot, controller, goal).
        starts: start poses [x, y, heading]; None = the scene's own.
        fd_step_m: central-difference step for S, m (0, the default: S = 0; see LearnConfig.replay_fd_step).
        safety: enable the optional safety layer (off for fair comparisons).
        cancel: set to abort (raises :class:`ispace_viz.core.run.engine.Cancelled`).
        progress: called with the fraction of the scene's duration simulated so far.
    """
    if starts is None:
        r = scene.robot
        starts = np.array([[r.start[0], r.start[1], r.heading]])
    field = model_field(model, scene)
    if safety:
        field = safety_layer(scene, field)
    return run_episodes(scene, steer_to(scene, field, fd_step_m), starts, cancel, progress)

"""The run rules of an episode, written once: the step budget, the end conditions, the time grid.

A run ends after a step by the first rule that holds, in this order: the goal is within the
tolerance (``goal``), the pose left the floor [0, W] × [0, D] (``left_room``), the time reached the
duration (``timeout``). Time is t = t₀ + k·dt (never a running sum), and the duration counts as
reached :data:`DURATION_SLACK_S` early so that k·dt a rounding short of it still ends the run.
:func:`end_code` is the vectorized rule; :func:`ispace_viz.core.scalar.step.end_code_scalar` is its scalar
twin (tested equal in tests/core/test_fast.py). The record's "no zone" clearance sentinel is here
too (:data:`NO_ZONE_CLEARANCE`, decoded by :func:`zone_clearance`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.world import Scene

Array = np.ndarray

#: Per-robot end codes (index into this tuple); the names are ``Trajectory.end_reason``.
END_REASONS = ("running", "goal", "timeout", "left_room")
RUNNING, GOAL, TIMEOUT, LEFT_ROOM = 0, 1, 2, 3

#: The duration counts as reached this early, s (k·dt may round to just below it).
DURATION_SLACK_S = 1e-9

#: Clearance recorded where the scene has no zone (the field's +inf, kept finite for csv files).
NO_ZONE_CLEARANCE = 1e9
#: Recorded clearances at or above this are the sentinel (far above any room size), m.
_NO_ZONE_DECODE = 1e8


def max_steps_of(scene: Scene) -> int:
    """The step budget of one headless run: ⌈duration / dt⌉ + 1 steps."""
    return int(np.ceil(scene.sim.duration / scene.sim.dt)) + 1


def zone_clearance(clearance: float) -> float | None:
    """A recorded clearance, m, or None where it is the no-zone sentinel (or not finite)."""
    c = float(clearance)
    return c if math.isfinite(c) and c < _NO_ZONE_DECODE else None


def recorded_clearance(d1: Array) -> Array:
    """The record's clearance column from signed distances d₁ (+inf → :data:`NO_ZONE_CLEARANCE`)."""
    d1 = np.asarray(d1, dtype=float)
    return np.where(np.isfinite(d1), d1, NO_ZONE_CLEARANCE)


@dataclass(frozen=True)
class EpisodeRules:
    """The scene's constants the end rules use (floats, read once per run)."""

    goal_x: float
    goal_y: float
    tolerance: float
    width: float
    depth: float
    t_end: float  # duration − DURATION_SLACK_S
    dt: float
    max_steps: int

    @staticmethod
    def of(scene: Scene) -> EpisodeRules:
        return EpisodeRules(float(scene.goal[0]), float(scene.goal[1]), float(scene.goal_tolerance),
                            float(scene.room[0]), float(scene.room[1]), scene.sim.duration - DURATION_SLACK_S,
                            float(scene.sim.dt), max_steps_of(scene))


def end_code(rules: EpisodeRules, x: Array, y: Array, t: float) -> Array:
    """End code (N,) int8 of N robots after a step that brought them to (x, y) at time t.

    Scalar twin: :func:`ispace_viz.core.scalar.step.end_code_scalar`.
    """
    goal = np.hypot(x - rules.goal_x, y - rules.goal_y) <= rules.tolerance
    left = ~goal & ~((x >= 0.0) & (x <= rules.width) & (y >= 0.0) & (y <= rules.depth))
    code = np.where(goal, GOAL, np.where(left, LEFT_ROOM, RUNNING)).astype(np.int8)
    if t >= rules.t_end:
        code[code == RUNNING] = TIMEOUT
    return code

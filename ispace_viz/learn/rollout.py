"""Guides as engine controllers: the sliding-mode teacher and any direction field.

A *controller* (:class:`ispace_viz.core.run.engine.Controller`) maps time t and the state arrays
(x, y, φ, β) of N robots to their controls; :func:`ispace_viz.core.run.engine.run_episodes` runs it
with the core's tricycle, run rules and record. The sliding-mode teacher is the core's own law
(:class:`ispace_viz.core.run.sim.SlidingController`); every other guide (a teacher style, a learned
model) is a direction field turned into a controller by :func:`steer_to`, which applies the same
fold (eq 12), sliding surface (eq 13), steering law θ = φ̃ + θ₀ sat(σ/ε) and speed profile as the
core, with S taken from the direction field by central differences (the law: docs/maths.md
§Sliding-mode tracking).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ispace_viz.core.control.law import sliding_surface, speed_profile, steering_angle
from ispace_viz.core.control.robot import wrap
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.run.engine import Controller, Controls
from ispace_viz.core.run.sim import SlidingController
from ispace_viz.core.world import Scene

Array = np.ndarray

#: A direction field: world points (N, 2) → desired headings (N,), rad.
DirectionField = Callable[[Array], Array]

__all__ = ["Controller", "Controls", "DirectionField", "fd_curvature", "sliding_controller", "steer_to"]


def sliding_controller(scene: Scene, field: NavigationField | None = None) -> SlidingController:
    """The core's sliding-mode controller (eq 11–19) on the scene's harmonic field."""
    return SlidingController(scene, field)


def fd_curvature(direction: DirectionField, points: Array, phi: Array, step_m: float) -> tuple[Array, Array]:
    """Desired heading φ_d and S = ∂φ_d/∂s along the heading by central differences (eq 15).

    All 3N evaluations go through the field in one call.
    """
    n = points.shape[0]
    if step_m <= 0:
        return direction(points), np.zeros(n)
    e = np.stack([np.cos(phi), np.sin(phi)], -1) * step_m
    ang = direction(np.concatenate([points, points + e, points - e]))
    phi_d = ang[:n]
    S = wrap(ang[n:2 * n] - ang[2 * n:]) / (2 * step_m)
    return phi_d, S


def steer_to(scene: Scene, direction: DirectionField, fd_step_m: float = 0.05) -> Controller:
    """A controller that tracks a direction field with the core's sliding-mode steering law.

    Args:
        scene: robot, controller and goal parameters.
        direction: the field to follow (static: t is not used).
        fd_step_m: central-difference step for S, m; 0 sets S = 0 (no equivalent control).
    """
    r, c = scene.robot, scene.controller

    def ctrl(t: float | Array, x: Array, y: Array, phi: Array, beta: Array) -> Controls:
        phi_d, S = fd_curvature(direction, np.stack([x, y], -1), phi, fd_step_m)
        sigma, _, beta1 = sliding_surface(phi_d, phi, beta, c.refold_margin)
        theta = steering_angle(sigma, S, r.wheelbase, c)
        vmag = speed_profile(scene.goal_distance(x, y), r.speed, r.slowdown_radius, r.min_speed)
        return Controls(theta, beta1 * vmag, sigma, beta1, phi_d, S, np.zeros_like(x))

    return ctrl

"""Tricycle kinematics with a driven, steered front wheel (paper eq 7, Fig 2; docs/maths.md §Robot).

State (x, y, φ) of the rear-axle centre; inputs: signed front-wheel speed v and steering
angle θ; wheelbase L:

    x' = v cos θ cos φ,   y' = v cos θ sin φ,   φ' = (v / L) sin θ

Each step is integrated exactly as an arc of constant (v, θ), so no Euler drift accumulates.
Functions broadcast over arrays of robots.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray

#: Below this |ω dt| the arc is integrated as a straight segment (docs/maths.md §Robot).
STRAIGHT_EPS = 1e-9


def tricycle_rates(phi: Array, v: Array, theta: Array, wheelbase: float) -> tuple[Array, Array, Array]:
    """(x', y', φ') of eq 7."""
    u = v * np.cos(theta)
    return u * np.cos(phi), u * np.sin(phi), v * np.sin(theta) / wheelbase


def tricycle_step(
    x: Array, y: Array, phi: Array, v: Array, theta: Array, wheelbase: float, dt: float
) -> tuple[Array, Array, Array]:
    """Advance the pose by dt along the exact constant-(v, θ) arc (docs/maths.md §Robot)."""
    u = v * np.cos(theta)
    omega = v * np.sin(theta) / wheelbase
    dphi = omega * dt
    straight = np.abs(dphi) < STRAIGHT_EPS
    safe_w = np.where(straight, 1.0, omega)
    phi1 = phi + dphi
    x_arc = x + (u / safe_w) * (np.sin(phi1) - np.sin(phi))
    y_arc = y - (u / safe_w) * (np.cos(phi1) - np.cos(phi))
    x1 = np.where(straight, x + u * dt * np.cos(phi), x_arc)
    y1 = np.where(straight, y + u * dt * np.sin(phi), y_arc)
    return x1, y1, phi1


def wrap(angle: Array) -> Array:
    """Map angles to (−π, π]."""
    a = np.mod(np.asarray(angle) + np.pi, 2 * np.pi) - np.pi
    return np.where(a <= -np.pi, a + 2 * np.pi, a)

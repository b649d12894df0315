"""Tricycle kinematics (eq 7, SPEC §1): the exact arc step against a fine integration."""

from __future__ import annotations

import numpy as np

from ispace_viz.core.control.robot import tricycle_rates, tricycle_step, wrap


def fine_rk4(x, y, phi, v, theta, L, dt, n=2000):
    h = dt / n
    s = np.array([x, y, phi], dtype=float)
    f = lambda s: np.array(tricycle_rates(s[2], v, theta, L), dtype=float)  # noqa: E731
    for _ in range(n):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def test_arc_step_is_exact_for_constant_inputs():
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, y, phi = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-np.pi, np.pi)
        v, theta, L, dt = rng.uniform(-1, 1), rng.uniform(-1.4, 1.4), rng.uniform(0.2, 1.0), rng.uniform(0.01, 1.0)
        exact = np.array(tricycle_step(np.array(x), np.array(y), np.array(phi), np.array(v), np.array(theta), L, dt))
        assert np.allclose(exact, fine_rk4(x, y, phi, v, theta, L, dt), atol=1e-9)


def test_straight_and_turn_in_place():
    x, y, phi = tricycle_step(np.zeros(1), np.zeros(1), np.zeros(1), np.ones(1), np.zeros(1), 0.5, 2.0)
    assert np.allclose([x[0], y[0], phi[0]], [2.0, 0.0, 0.0])
    # θ = π/2: the front wheel is perpendicular, the rear axle centre turns in place
    x, y, phi = tricycle_step(np.zeros(1), np.zeros(1), np.zeros(1), np.ones(1), np.full(1, np.pi / 2), 0.5, 0.25)
    assert abs(x[0]) < 1e-12 and abs(y[0]) < 1e-12 and np.isclose(phi[0], 0.5)


def test_many_steps_on_a_circle_do_not_drift():
    """Constant steering traces a circle of radius L/tan θ; after full turns the pose repeats."""
    L, theta, v = 0.5, 0.3, 0.7
    omega = v * np.sin(theta) / L
    period = 2 * np.pi / omega
    n = 1000
    x, y, phi = np.zeros(1), np.zeros(1), np.zeros(1)
    for _ in range(3 * n):
        x, y, phi = tricycle_step(x, y, phi, np.full(1, v), np.full(1, theta), L, period / n)
    assert abs(x[0]) < 1e-9 and abs(y[0]) < 1e-9


def test_wrap_range():
    a = wrap(np.array([-np.pi, np.pi, 3 * np.pi, -3 * np.pi + 1e-3, 0.1]))
    assert np.all(a > -np.pi) and np.all(a <= np.pi)
    assert np.isclose(a[0], np.pi) and np.isclose(a[4], 0.1)

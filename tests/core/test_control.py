"""The sliding-mode law (eq 12–17, SPEC §5): fold, S, equivalent control, σ dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.control.law import (
    ControllerParams,
    equivalent_control,
    fold,
    path_curvature_term,
    reaching_time_bound,
    sliding_surface,
)
from ispace_viz.core.control.robot import tricycle_step, wrap
from ispace_viz.core.field.navigation import build_field, zone_field
from ispace_viz.core.geometry.ellipse import SecurityEllipse


def test_fold_keeps_error_within_a_quarter_turn():
    d = np.linspace(-np.pi, np.pi, 721)
    dphi, beta = fold(d)
    assert np.all(np.abs(dphi) <= np.pi / 2 + 1e-12)
    assert np.all(beta[np.abs(d) <= np.pi / 2] == 1) and np.all(beta[np.abs(d) > np.pi / 2] == -1)
    # the folded error is the error of the direction of motion (φ + π when reversing)
    assert np.allclose(wrap(d - dphi - np.where(beta < 0, np.pi, 0.0)), 0.0, atol=1e-12)


def test_beta_is_held_near_a_quarter_turn():
    phi = np.zeros(3)
    phi_rho = np.array([np.pi / 2 + 0.1, np.pi / 2 + 0.1, np.pi / 2 + 0.4])
    _, _, beta = sliding_surface(phi_rho, phi, np.array([1.0, 0.0, 1.0]), refold_margin=0.25)
    assert list(beta) == [1.0, -1.0, -1.0]  # held / fresh fold / beyond the margin: refold


def test_S_equals_the_analytic_form_for_one_field():
    """S = ∇φ_ρ·(cos φ, sin φ) = −Im((F'/F) e^{iφ}) for a single analytic field (SPEC §5)."""
    e = SecurityEllipse.make((0.0, 0.0), (2.0, 0.7), 0.5)
    f = build_field([e], (5.0, 3.0))
    rng = np.random.default_rng(0)
    p = rng.uniform(-5, 5, (500, 2))
    s = f.evaluate(p)
    p, rho, jac = p[~s.inside], s.rho[~s.inside], s.jac[~s.inside]
    phi = rng.uniform(-np.pi, np.pi, len(p))
    S = path_curvature_term(rho, jac, phi)
    F, dF, _ = zone_field(p[:, 0] + 1j * p[:, 1], f.zones.take(np.zeros(len(p), int)))
    assert np.allclose(S, -np.imag(dF / F * np.exp(1j * phi)), rtol=1e-9, atol=1e-12)
    # and S is the directional derivative of φ_ρ (finite differences along the heading)
    h = 1e-6
    u = np.stack([np.cos(phi), np.sin(phi)], -1)
    ang = lambda q: np.arctan2(f.evaluate(q).rho[:, 1], f.evaluate(q).rho[:, 0])  # noqa: E731
    S_fd = wrap(ang(p + h * u) - ang(p - h * u)) / (2 * h)
    assert np.allclose(S, S_fd, rtol=1e-5, atol=1e-6)


def test_equivalent_control_keeps_sigma_constant():
    """With θ = φ̃ = atan(S L), σ' = |v|(S cos θ − sin θ / L) = 0 (eq 14, 16)."""
    rng = np.random.default_rng(1)
    S = rng.uniform(-5, 5, 100)
    L = 0.5
    th = equivalent_control(S, L)
    assert np.allclose(S * np.cos(th) - np.sin(th) / L, 0.0, atol=1e-12)


def test_sigma_rate_matches_eq_14_along_a_step():
    """Measured dσ/dt over a tiny step equals |v|(S cos θ − sin θ/L) for β = ±1."""
    e = SecurityEllipse.make((0.0, 0.0), (2.0, 0.7), 0.5)
    f = build_field([e], (5.0, 3.0))
    rng = np.random.default_rng(2)
    for beta0 in (1.0, -1.0):
        for _ in range(10):
            p = rng.uniform(2, 4, 2)
            phi = rng.uniform(-np.pi, np.pi)
            theta = rng.uniform(-1.2, 1.2)
            L, vmag, dt = 0.5, 0.5, 1e-6

            def sig(x, y, ph, beta0=beta0):
                s = f.evaluate(np.array([[x, y]]))
                pr = np.arctan2(s.rho[:, 1], s.rho[:, 0])
                return sliding_surface(pr, np.array([ph]), np.array([beta0]), 10.0)[0][0], s

            s0, smp = sig(p[0], p[1], phi)
            S = path_curvature_term(smp.rho, smp.jac, np.array([phi]))[0]
            x1, y1, p1 = tricycle_step(p[0], p[1], phi, beta0 * vmag, theta, L, dt)
            s1, _ = sig(float(x1), float(y1), float(p1))
            assert (s1 - s0) / dt == pytest.approx(vmag * (S * np.cos(theta) - np.sin(theta) / L), rel=1e-4, abs=1e-4)


def test_reaching_bound_reduces_to_spec_formula_for_the_sign_law():
    p = ControllerParams(law="paper", amplitude=np.pi / 2)
    assert reaching_time_bound(1.2, 0.5, 0.5, p, 0.0175) == pytest.approx(1.2 * 0.5 / 0.5)
    sat = ControllerParams(law="saturated", amplitude=np.pi / 2, epsilon=0.05)
    b = reaching_time_bound(1.2, 0.5, 0.5, sat, np.deg2rad(1.0))
    assert b > (1.2 - 0.05) and b < 1.2 * 1.1


def test_overshoot_epsilon_is_theta0_v_dt_over_L_for_the_saturated_law_only():
    from ispace_viz.core.control.law import overshoot_epsilon

    sat = ControllerParams(law="saturated", amplitude=1.2, epsilon=0.05)
    assert overshoot_epsilon(sat, 0.5, 0.4, 0.01) == pytest.approx(1.2 * 0.5 * 0.01 / 0.4)
    assert overshoot_epsilon(ControllerParams(law="paper"), 0.5, 0.4, 0.01) == 0.0

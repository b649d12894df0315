"""No entry, no stall: the guards of the steering law (SPEC §9), vectorized over robots.

Three pieces, each optional through ``ControllerParams.guard`` (off = the plain law of SPEC §5):

- :func:`clamp_steering` — a steered front wheel stays within ±π/2 (at ±π/2 the tricycle turns
  in place). Without it θ = φ̃ + θ₀ sat(σ/ε) reaches ±π and cos θ < 0 drives the robot against
  its chosen direction β.
- :func:`barrier_steering` — a control-barrier condition on the signed distance d of the active
  boundary, ḋ = v cos θ ⟨n, e_φ⟩ ≥ −γ d: where the law would approach faster, |θ| grows toward
  π/2 (less translation, more turning) until the condition holds.
- :func:`saddle_escape` — the desired direction ρ_des = ρ + c·u near a stagnation point, with
  u = (n + s t)/√2 at a zone (n the outward normal of the closest boundary, t its tangent on
  the side s where ρ already turns, s = sign ρ·t, + on the axis) and u = n at a wall line;
  c = μ(r)/|p − g| with r = |ρ|·|p − g| and μ = smoothstep(1 − 2r/κ) (1 at a stagnation
  point, 0 for r ≥ κ). On every boundary ρ_des·n ≥ ρ·n ≥ 0 (no inflow is kept); near a zone
  |ρ_des·t| ≥ c/√2 > 0 where μ > 0, so ρ_des has no zero there. The Jacobian is exact (the
  normal turns with the boundary's curvature).
"""

from __future__ import annotations

import numpy as np

from ispace_viz.core.field import smoothstep

Array = np.ndarray

_HALF_PI = 0.5 * np.pi
_SQRT_HALF = np.sqrt(0.5)


def clamp_steering(theta: Array) -> Array:
    """θ clipped to the wheel's range [−π/2, π/2] (SPEC §9)."""
    return np.clip(theta, -_HALF_PI, _HALF_PI)


def barrier_steering(theta: Array, d: Array, normal: Array, phi: Array, v: Array, rate: float) -> Array:
    """Enforce ḋ = v cos θ ⟨n, e_φ⟩ ≥ −γ d by turning θ toward ±π/2 (SPEC §9).

    Args:
        theta: (N,) steering in [−π/2, π/2].
        d: (N,) signed distance to the active boundary, m (≤ 0: already at or past it).
        normal: (N, 2) ∇d (outward normal of a zone, inward normal of a wall line).
        phi: (N,) heading, rad.
        v: (N,) signed speed, m/s.
        rate: γ, 1/s.

    Returns:
        θ with the smallest change of |θ| that satisfies the condition, keeping the law's turning
        side (at θ = 0 the side that turns the motion away from the boundary).
    """
    ex, ey = np.cos(phi), np.sin(phi)
    approach = -v * (normal[:, 0] * ex + normal[:, 1] * ey)  # −ḋ at cos θ = 1
    allowed = rate * np.maximum(d, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        cmax = np.where(approach > 0, allowed / np.where(approach > 0, approach, 1.0), np.inf)
    need = np.cos(theta) > cmax
    if not np.any(need):
        return theta
    away = np.where(normal[:, 1] * ex - normal[:, 0] * ey >= 0, 1.0, -1.0)  # sign ⟨n, rot90 e_φ⟩
    side = np.where(theta != 0, np.sign(theta), away)
    turned = side * np.arccos(np.clip(cmax, 0.0, 1.0))
    return np.where(need, turned, theta)


def saddle_escape(rho: Array, jac: Array, points: Array, goal: tuple[float, float], normal: Array,
                  curvature: Array, sideways: Array, ratio: float) -> tuple[Array, Array, Array]:
    """The desired direction field near stagnation points, and its Jacobian (SPEC §9).

    Args:
        rho: (N, 2) ρ of the navigation field; jac: (N, 2, 2) its Jacobian.
        points: (N, 2) positions, m.
        goal: the goal, m.
        normal: (N, 2) outward normal of the closest boundary (``FieldSample.normal1``).
        curvature: (N,) rate at which that normal turns per metre of tangential motion,
            κ/(1 + κ d) for a zone, 0 for a wall (``NavigationField.normal_turn_rate``).
        sideways: (N,) bool, escape along the boundary (a zone's saddle, whose stable manifold is
            a ray from outside) or, where False, straight off it (a wall's stagnation point at the
            goal's foot on ℓ, whose stable manifold is ℓ itself and whose unstable one already
            points into the room: u = n, no side to choose).
        ratio: κ of the module docstring: where |ρ|·|p − g| < ratio the escape acts.

    Returns:
        (rho_des (N, 2), jac_des (N, 2, 2), mu (N,)); equal to (rho, jac, 0) where μ = 0.
    """
    diff = points - np.asarray(goal, float)
    rg = np.hypot(diff[:, 0], diff[:, 1])
    mag = np.hypot(rho[:, 0], rho[:, 1])
    r = mag * rg
    mu_all, _ = smoothstep(1.0 - 2.0 * r / ratio)
    act = np.flatnonzero((mu_all > 0) & (rg > 0))
    if act.size == 0:
        return rho, jac, np.zeros(rho.shape[0])
    rho_out, jac_out = rho.copy(), jac.copy()
    mu_out = np.zeros(rho.shape[0])
    rh, J, n, dp, g = rho[act], jac[act], normal[act], diff[act], rg[act]
    m, kc = mag[act], curvature[act]
    mu, dmu = smoothstep(1.0 - 2.0 * r[act] / ratio)
    t = np.stack([-n[:, 1], n[:, 0]], -1)
    side = sideways[act]
    s = np.where(np.sum(rh * t, axis=1) >= 0, 1.0, -1.0)
    a_n = np.where(side, _SQRT_HALF, 1.0)
    a_t = np.where(side, _SQRT_HALF * s, 0.0)
    u = a_n[:, None] * n + a_t[:, None] * t
    inv = 1.0 / g
    c = mu * inv
    grad_mag = np.einsum("nij,ni->nj", J, rh) / np.where(m > 0, m, np.inf)[:, None]
    grad_r = g[:, None] * grad_mag + (m * inv)[:, None] * dp
    grad_c = (dmu * (-2.0 / ratio) * inv)[:, None] * grad_r - (mu * inv**3)[:, None] * dp
    # ∇n = k t tᵀ and ∇t = −k n tᵀ (k = normal_turn_rate): ∇u = k (a_n t − a_t n) tᵀ
    grad_u = kc[:, None, None] * (a_n[:, None] * t - a_t[:, None] * n)[:, :, None] * t[:, None, :]
    rho_out[act] = rh + c[:, None] * u
    jac_out[act] = J + u[:, :, None] * grad_c[:, None, :] + c[:, None, None] * grad_u
    mu_out[act] = mu
    return rho_out, jac_out, mu_out

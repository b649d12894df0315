"""Sliding-mode gradient tracking (paper eq 11–19, corrected in docs/maths.md §Sliding-mode tracking).

The robot tracks the direction φ_ρ of the field ρ. The heading error is folded so the robot may
drive backwards (eq 12, β = −1), the sliding surface is σ = β Δφ (eq 13), S is the rate of change
of φ_ρ along the heading (eq 15), the equivalent control is φ̃ = atan(S L) (eq 16), and the
steering law is θ = φ̃ + θ₀ sat(σ/ε) ("saturated") or the paper's ideal θ = φ̃ + θ₀ sign σ
("paper"). Everything broadcasts over arrays of robots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.control.guard import barrier_steering, clamp_steering, escape_frame, saddle_escape_at, verify_step
from ispace_viz.core.control.robot import wrap
from ispace_viz.core.field.navigation import FieldSample, NavigationField, heading_gradient

Array = np.ndarray

LAWS = ("saturated", "paper")


@dataclass(frozen=True)
class ControllerParams:
    """Steering-law parameters.

    Attributes:
        law: "saturated" (θ₀·sat(σ/ε)) or "paper" (θ₀·sign σ, the ideal law of eq 17).
        amplitude: θ₀, rad, in (0, π/2].
        epsilon: ε, rad, width of the saturation boundary layer on σ.
        refold_margin: β is held while |Δφ| ≤ π/2 + this margin (rad); only a larger error
            refolds (so a robot never flips direction back and forth at |Δ| = π/2).
        guard: the no-entry / no-stall guards of docs/maths.md §From every start
            (:mod:`ispace_viz.core.control.guard`): θ kept
            in [−π/2, π/2], the barrier condition ḋ ≥ −γ d on the active boundary, and the
            saddle escape of the desired direction. False: the plain law (docs/maths.md
            §Sliding-mode tracking).
        barrier_rate: γ of the barrier condition, 1/s.
        escape_ratio: κ of the saddle escape (where |ρ|·|p − g| < κ), dimensionless.
    """

    law: str = "saturated"
    amplitude: float = np.pi / 2
    epsilon: float = 0.05
    refold_margin: float = 0.25
    guard: bool = True
    barrier_rate: float = 2.0
    escape_ratio: float = 0.3


def fold(delta: Array) -> tuple[Array, Array]:
    """Eq 12: fold the heading error Δ into (−π/2, π/2] and pick the direction β = ±1."""
    forward = np.abs(delta) <= np.pi / 2
    dphi = np.where(forward, delta, delta - np.pi * np.sign(delta))
    return dphi, np.where(forward, 1.0, -1.0)


def sliding_surface(phi_rho: Array, phi: Array, beta_prev: Array, refold_margin: float) -> tuple[Array, Array, Array]:
    """Eq 13: σ = β Δφ with β held from the previous step where possible.

    Args:
        phi_rho: field direction, rad.
        phi: robot heading, rad.
        beta_prev: previous β (±1), or 0 where none was chosen yet (then eq 12 decides).
        refold_margin: see :class:`ControllerParams`.

    Returns:
        (sigma, dphi, beta).
    """
    delta = wrap(phi_rho - phi)
    dphi_f, beta_f = fold(delta)
    held = np.where(beta_prev < 0, wrap(delta - np.pi), delta)
    keep = (beta_prev != 0) & (np.abs(held) <= np.pi / 2 + refold_margin)
    beta = np.where(keep, beta_prev, beta_f)
    dphi = np.where(keep, held, dphi_f)
    return beta * dphi, dphi, beta


def path_curvature_term(rho: Array, jac: Array, phi: Array) -> Array:
    """Eq 15: S = ∇φ_ρ · (cos φ, sin φ), (N,)."""
    g = heading_gradient(rho, jac)
    return g[:, 0] * np.cos(phi) + g[:, 1] * np.sin(phi)


def equivalent_control(S: Array, wheelbase: float) -> Array:
    """Eq 16: φ̃ = atan(S L), the steering that keeps σ' = 0 (Ackermann: tan θ = L·curvature)."""
    return np.arctan(S * wheelbase)


def switching_term(sigma: Array, params: ControllerParams) -> Array:
    """sat(σ/ε) for the saturated law, sign σ for the paper's ideal law."""
    if params.law == "paper":
        return np.sign(sigma)
    return np.clip(sigma / params.epsilon, -1.0, 1.0)


def steering_angle(sigma: Array, S: Array, wheelbase: float, params: ControllerParams) -> Array:
    """Eq 17 (corrected): θ = φ̃ + θ₀ · switching_term(σ)."""
    return equivalent_control(S, wheelbase) + params.amplitude * switching_term(sigma, params)


@dataclass(frozen=True)
class LawOutput:
    """Controls of N robots from the field at their poses (all arrays (N,))."""

    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_rho: Array  # direction tracked: of ρ, or of ρ_des where the saddle escape acts
    S: Array


def sliding_mode_law(field: NavigationField, sample: FieldSample, points: Array, phi: Array, beta_prev: Array,
                     wheelbase: float, vmag: Array, params: ControllerParams, h: float | None = None) -> LawOutput:
    """Eq 12–17 with the guards of docs/maths.md "No entry, no stall" (when ``params.guard``) for N robots.

    Args:
        field: the navigation field the sample came from.
        sample: ``field.evaluate(points)``.
        points: (N, 2) positions; phi: (N,) headings; beta_prev: (N,) previous β (0: none).
        wheelbase: L, m; vmag: (N,) |v| from :func:`speed_profile`, m/s.
        params: the law.
        h: the integration step the controls will be held for, s; with the guard on, the step is
            checked exactly (:func:`~ispace_viz.core.control.guard.verify_step`). None: no such check.
    """
    rho, jac = sample.rho, sample.jac
    if params.guard:
        rho, jac, _ = saddle_escape_at(rho, jac, points, field.goal,
                                       lambda rows: escape_frame(sample, field.saddle_points, rows),
                                       params.escape_ratio)
    phi_rho = np.arctan2(rho[:, 1], rho[:, 0])
    sigma, _, beta = sliding_surface(phi_rho, phi, beta_prev, params.refold_margin)
    S = path_curvature_term(rho, jac, phi)
    theta = steering_angle(sigma, S, wheelbase, params)
    v = beta * vmag
    if params.guard:
        theta = clamp_steering(theta)
        if field.n_boundaries:
            rate = barrier_rate_for(params, h)
            d, n = sample.d1, sample.normal1
            if sample.normal2 is not None and field.n_boundaries >= 2:
                d, n = np.stack([sample.d1, sample.d2], -1), np.stack([sample.normal1, sample.normal2], 1)
            theta = barrier_steering(theta, d, n, phi, v, rate)
            if h is not None:
                theta = verify_step(theta, points[:, 0], points[:, 1], phi, v, wheelbase, h, rate, sample.d1,
                                    sample.normal1, field.boundary_distances)
    return LawOutput(theta, v, sigma, beta, phi_rho, S)


#: The largest γ·h the barrier is used with: its discrete bound d_{k+1} ≥ (1 − γh)·d_k keeps d > 0 only
#: for γh < 1; at ½ a step may at most halve the distance to a boundary.
MAX_RATE_STEP = 0.5

#: The integration step's distance budget, m: |v|·h at most this (the first-order barrier's error,
#: of order v²h²/L, stays far below every clearance the validator accepts).
MAX_STEP_DISTANCE_M = 0.01

#: Margin of the sliding law's discrete condition: θ₀|v|h/L ≤ ε / this.
EPSILON_MARGIN = 2.0


def barrier_rate_for(params: ControllerParams, h: float | None) -> float:
    """γ as the barrier applies it: the scene's γ, capped so that γh ≤ :data:`MAX_RATE_STEP`."""
    if h is None or h <= 0:
        return params.barrier_rate
    return min(params.barrier_rate, MAX_RATE_STEP / h)


def integration_substeps(params: ControllerParams, speed: float, wheelbase: float, dt: float) -> int:
    """How many integration steps h = dt/n each step of dt is taken in (docs/maths.md, "Discrete time").

    The continuous-time guarantees need a small step; the user's dt is the loop's and the record's
    step, whatever its value. n is the smallest integer with
    - θ₀|v|h/L ≤ ε/2 (the saturated law's discrete loop factor 1 − θ₀G h/ε stays positive with
      margin: no step-to-step 2-cycle on σ, which stalls robots at |v| 2 m/s, dt 0.05 s),
    - |v|h ≤ 1 cm (the exact-step check and the first-order barrier agree closely),
    - γh ≤ ½ with the guard on (the barrier's discrete bound).
    At the defaults (|v| 0.5, L 0.5, dt 0.01, ε 0.05, γ 2) n = 1: the step is dt itself.
    """
    need = [abs(speed) * dt / MAX_STEP_DISTANCE_M]
    if params.law == "saturated" and params.epsilon > 0:
        need.append(EPSILON_MARGIN * params.amplitude * abs(speed) * dt / (wheelbase * params.epsilon))
    if params.guard:
        need.append(params.barrier_rate * dt / MAX_RATE_STEP)
    return max(1, int(np.ceil(max(need) - 1e-9)))


def speed_profile(dist_to_goal: Array, speed: float, slowdown_radius: float, min_speed: float) -> Array:
    """|v|: full speed far from the goal, linear slow-down inside the radius, never below v_min."""
    if slowdown_radius <= 0:
        return np.full_like(np.asarray(dist_to_goal, dtype=float), speed)
    frac = np.clip(np.asarray(dist_to_goal) / slowdown_radius, 0.0, 1.0)
    return np.maximum(speed * frac, min(min_speed, speed))


def reaching_time_bound(sigma0: float, wheelbase: float, v_min: float, params: ControllerParams,
                        sigma_reached: float) -> float:
    """Upper bound on the time for |σ| to fall from |σ₀| to sigma_reached (eq 20–22; docs/maths.md
    §Sliding-mode tracking).

    With G = |v|√(S² + 1/L²) ≥ v_min/L, outside the boundary layer |σ|' ≤ −(v_min/L) sin θ₀, which
    gives the bound |σ₀| L/(v_min sin θ₀) (docs/maths.md §Sliding-mode tracking). Inside the layer
    of the saturated law |σ|' ≤
    −(v_min/L) sin(θ₀|σ|/ε); integrating that to sigma_reached adds (L/v_min)(ε/θ₀)·ln of the
    ratio of tan(θ₀|σ|/(2ε)) at the two ends. For the ideal sign law ε → 0 and only the first
    term remains.
    """
    s0 = abs(sigma0)
    if s0 <= sigma_reached:
        return 0.0
    th0 = params.amplitude
    lv = wheelbase / v_min
    if params.law == "paper":
        return s0 * lv / np.sin(th0)
    eps = params.epsilon
    outside = max(s0 - eps, 0.0) * lv / np.sin(th0)
    top = min(s0, eps)
    if top <= sigma_reached:
        return float(outside)
    inner = lv * (eps / th0) * (np.log(np.tan(th0 * top / (2 * eps))) - np.log(np.tan(th0 * sigma_reached / (2 * eps))))
    return float(outside + inner)


def overshoot_epsilon(params: ControllerParams, speed: float, wheelbase: float, dt: float) -> float:
    """The smallest ε of the saturated law whose discrete loop does not overshoot: θ₀|v|dt/L
    (docs/maths.md §Sliding-mode tracking).

    Below it one step of dt can carry σ across the whole layer (the loop factor 1 − θ₀G dt/ε turns
    negative) and the law chatters. 0 for the paper's ideal sign law, which has no layer.
    """
    if params.law != "saturated":
        return 0.0
    return params.amplitude * speed / wheelbase * dt

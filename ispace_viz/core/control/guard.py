"""No entry, no stall: the guards of the steering law (docs/maths.md §From every start), vectorized over robots.

Three pieces, each optional through ``ControllerParams.guard`` (off = the plain law of
docs/maths.md §Sliding-mode tracking):

- :func:`clamp_steering` — a steered front wheel stays within ±π/2 (at ±π/2 the tricycle turns
  in place). Without it θ = φ̃ + θ₀ sat(σ/ε) reaches ±π and cos θ < 0 drives the robot against
  its chosen direction β.
- :func:`barrier_steering` — a control-barrier condition on the signed distances d of the two
  closest boundaries, ḋ = v cos θ ⟨n, e_φ⟩ ≥ −γ d: where the law would approach faster, |θ| grows
  toward π/2 (less translation, more turning) on the side that turns the motion away from the
  boundary, until the condition holds.
- :func:`verify_step` — the same condition for the step actually integrated (the exact arc over
  the integration step h, every boundary within reach): where it fails, the robot turns in place.
- :func:`saddle_escape` — the desired direction ρ_des = ρ + c·u near a stagnation point, with
  u = (n + τ s t)/√(1 + τ²): n the normal of the nearby boundary (into free space), t its
  tangent on the side s of the robot's offset from the zone's saddle axis, τ = 1 at a zone
  and 0 at a wall line; c = μ(r)/|p − g| with r = |ρ|·|p − g| and μ = smoothstep(1 − 2r/κ)
  (1 at a stagnation point, 0 for r ≥ κ). On every boundary ρ_des·n ≥ ρ·n ≥ 0 (no inflow is
  kept); near a zone |ρ_des·t| ≥ c/√2 > 0 where μ > 0, so ρ_des has no zero there.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ispace_viz.core.control.robot import tricycle_step
from ispace_viz.core.field.junction import smoothstep

Array = np.ndarray

_HALF_PI = 0.5 * np.pi
_SQRT_HALF = np.sqrt(0.5)


def clamp_steering(theta: Array) -> Array:
    """θ clipped to the wheel's range [−π/2, π/2] (docs/maths.md §From every start)."""
    return np.clip(theta, -_HALF_PI, _HALF_PI)


def barrier_steering(theta: Array, d: Array, normal: Array, phi: Array, v: Array, rate: float) -> Array:
    """Enforce ḋ_j = v cos θ ⟨n_j, e_φ⟩ ≥ −γ d_j for each boundary j given, by turning θ toward ±π/2.

    Args:
        theta: (N,) steering in [−π/2, π/2].
        d: (N,) or (N, M) signed distances to the boundaries checked, m (≤ 0: at or past one).
        normal: (N, 2) or (N, M, 2) ∇d_j (outward normal of a zone, inward normal of a wall line).
        phi: (N,) heading, rad.
        v: (N,) signed speed, m/s.
        rate: γ, 1/s.

    Returns:
        θ with the smallest |θ| that satisfies every condition (cos θ ≤ min_j of its bound), turned
        to the side that turns the *motion* away from the most restrictive boundary:
        d/dt ⟨n, v e_φ⟩ = (v²/L) sin θ ⟨n, e_φ⊥⟩, so the side is sign ⟨n, e_φ⊥⟩ whatever β. (The
        law's own side, sign θ, follows φ̃ and can flip between steps at d ≈ 0: the robot then
        pivots ±π/2 on alternate steps and stalls — seen at θ₀ ≤ 45°.)
    """
    d = np.asarray(d, dtype=float)
    normal = np.asarray(normal, dtype=float)
    if d.ndim == 1:
        d, normal = d[:, None], normal[:, None, :]
    ex, ey = np.cos(phi)[:, None], np.sin(phi)[:, None]
    approach = -v[:, None] * (normal[..., 0] * ex + normal[..., 1] * ey)  # −ḋ_j at cos θ = 1
    allowed = rate * np.maximum(d, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(approach > 0, allowed / np.where(approach > 0, approach, 1.0), np.inf)
    j = np.argmin(bound, axis=1)
    rows = np.arange(d.shape[0])
    cmax = bound[rows, j]
    need = np.cos(theta) > cmax
    if not np.any(need):
        return theta
    n = normal[rows, j]
    away = np.where(n[:, 1] * ex[:, 0] - n[:, 0] * ey[:, 0] >= 0, 1.0, -1.0)  # sign ⟨n, e_φ⊥⟩
    turned = away * np.arccos(np.clip(cmax, 0.0, 1.0))
    return np.where(need, turned, theta)


def verify_step(theta: Array, x: Array, y: Array, phi: Array, v: Array, wheelbase: float, h: float, rate: float,
                d: Array, normal: Array, distances: Callable[[Array], Array]) -> Array:
    """The barrier for the step actually integrated: the exact arc of (v, θ) over h must keep
    d_j(end) ≥ (1 − γh)·d_j(start) for every boundary j within reach (d_j(start) < |v|h); where it
    does not, θ = ±π/2 (the tricycle turns in place: no translation, every d_j unchanged), on the
    side that turns the motion away from the closest boundary.

    Args:
        theta, x, y, phi, v: (N,) steering, pose and signed speed.
        wheelbase: L, m. h: the integration step, s (γh ≤ ½, see ``law.integration_substeps``).
        rate: γ, 1/s.
        d: (N,) d₁, the closest boundary's signed distance; normal: (N, 2) its gradient.
        distances: (M, 2) points → (M, B) signed distances to every boundary (``field.boundary_distances``).

    Returns:
        θ, changed only on the rows whose step would break the condition. Since a signed distance
        is 1-Lipschitz, a boundary farther than |v|h cannot be reached in the step, so with this
        check no step crosses any boundary: d stays > 0 for the integrated motion, not only for
        its first-order model.
    """
    reach = np.abs(v) * h
    cand = np.flatnonzero(d < reach)
    if cand.size == 0:
        return theta
    x1, y1, _ = tricycle_step(x[cand], y[cand], phi[cand], v[cand], theta[cand], wheelbase, h)
    start = distances(np.stack([x[cand], y[cand]], -1))
    end = distances(np.stack([x1, y1], -1))
    near = start < reach[cand][:, None]
    bad = np.any(near & (end < (1.0 - rate * h) * start), axis=1)
    if not bad.any():
        return theta
    rows = cand[bad]
    n = normal[rows]
    ex, ey = np.cos(phi[rows]), np.sin(phi[rows])
    away = np.where(n[:, 1] * ex - n[:, 0] * ey >= 0, 1.0, -1.0)
    out = theta.copy()
    out[rows] = away * _HALF_PI
    return out


def saddle_escape(rho: Array, jac: Array, points: Array, goal: tuple[float, float], normal: Array,
                  tangent: Array, sideways: Array, saddle: Array, ratio: float) -> tuple[Array, Array, Array]:
    """The desired direction field near stagnation points, and its Jacobian (docs/maths.md §From every start).

    Args:
        rho: (N, 2) ρ of the navigation field; jac: (N, 2, 2) its Jacobian.
        points: (N, 2) positions, m.
        goal: the goal, m.
        normal: (N, 2) the boundary normal n̄ (|n̄| ≤ 1, unit on a boundary): the normals of the
            two closest boundaries blended by the field's λ, continuous across the switching line.
        tangent: (N, 2) the tangent line t̄ (unit, either orientation): the blend of the two
            boundaries' tangent lines (continuous also in a channel, where n̄ vanishes).
        sideways: (N,) weight τ ∈ [0, 1] of the tangential part, blended the same way from 1 at
            a zone (its saddle's stable manifold is a ray from outside: the robot must pick a
            side) and 0 at a wall line (its stagnation point at the goal's foot has ℓ itself as
            stable manifold and its unstable one already points into the room).
        saddle: (N, 2) the stagnation point of the zone whose saddle is near (k₁, else k₂): the
            side is s = sign((p − z*)·t̄), the robot's offset from the saddle's axis, + on it.
            The escape pushes along s t̄, away from the axis, so the side never flips on the way
            out. (A side taken from ρ alone, sign ρ·t̄, flips where ρ·t̄ = 0 — in a channel
            between a zone and a wall that line attracts, and the robot chatters on it; a side
            taken from the heading flips while the robot turns in place across the channel.)
        ratio: κ of the module docstring: where |ρ|·|p − g| < ratio the escape acts.

    Returns:
        (rho_des (N, 2), jac_des (N, 2, 2), mu (N,)); equal to (rho, jac, 0) where μ = 0. In the
        Jacobian the direction u is held locally constant (its turning with the boundary is left
        to the switching term); c's gradient is exact.
    """
    frame = (normal, tangent, sideways, saddle)
    return saddle_escape_at(rho, jac, points, goal, lambda rows: tuple(a[rows] for a in frame), ratio)


def saddle_escape_at(rho: Array, jac: Array, points: Array, goal: tuple[float, float],
                     frame: Callable[[Array], tuple[Array, Array, Array, Array]], ratio: float
                     ) -> tuple[Array, Array, Array]:
    """:func:`saddle_escape` with its frame (n̄, t̄, τ, z*) asked for only at the rows where the escape
    acts: ``frame(rows)`` (e.g. :func:`escape_frame` with ``rows``; most robots are far from any
    stagnation point, so the batch skips the frame's complex arithmetic for them)."""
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
    n, t, tau, sd = frame(act)
    rh, J, dp, g = rho[act], jac[act], diff[act], rg[act]
    m = mag[act]
    mu, dmu = smoothstep(1.0 - 2.0 * r[act] / ratio)
    along = np.sum((points[act] - sd) * t, axis=1)
    s = np.where(along >= 0, 1.0, -1.0)
    u = (n + (tau * s)[:, None] * t) / np.sqrt(1.0 + tau * tau)[:, None]
    inv = 1.0 / g
    c = mu * inv
    grad_mag = np.einsum("nij,ni->nj", J, rh) / np.where(m > 0, m, np.inf)[:, None]
    grad_r = g[:, None] * grad_mag + (m * inv)[:, None] * dp
    grad_c = (dmu * (-2.0 / ratio) * inv)[:, None] * grad_r - (mu * inv**3)[:, None] * dp
    rho_out[act] = rh + c[:, None] * u
    jac_out[act] = J + u[:, :, None] * grad_c[:, None, :]
    mu_out[act] = mu
    return rho_out, jac_out, mu_out


def escape_frame(sample, saddles: Array, rows: Array | None = None) -> tuple[Array, Array, Array, Array]:
    """(n̄ (N, 2), t̄ (N, 2), τ (N,), z* (N, 2)) for :func:`saddle_escape` from a ``FieldSample``
    and the (K, 2) saddles of the field's zones (at the sample's ``rows`` only, when given).

    The two closest boundaries blended by λ: normals as vectors (|n̄| ≤ 1, = 1 on a boundary),
    tangent lines as axes (doubled angles: t̄² ∝ (1 − λ) t₁² + λ t₂² in complex numbers, so
    opposite normals in a channel give the channel's direction), zone/wall weights 1/0.
    """
    sel = slice(None) if rows is None else rows
    lam = sample.lam[sel]
    n1 = sample.normal1[sel]
    n2 = sample.normal2[sel] if sample.normal2 is not None else np.zeros_like(n1)
    k1, k2 = sample.k1[sel], sample.k2[sel]
    # not normalised: in a channel (opposite normals) n̄ → 0 continuously instead of flipping
    nb = (1.0 - lam)[:, None] * n1 + lam[:, None] * n2
    c1 = n1[:, 0] + 1j * n1[:, 1]
    c2 = n2[:, 0] + 1j * n2[:, 1]
    axis = np.sqrt(-((1.0 - lam) * c1 * c1 + lam * c2 * c2))  # ±t̄, up to length
    alen = np.abs(axis)
    axis = axis / np.where(alen > 1e-12, alen, 1.0)
    tb = np.stack([axis.real, axis.imag], -1)
    K = saddles.shape[0]
    is1 = (k1 >= 0) & (k1 < K)
    is2 = (k2 >= 0) & (k2 < K)
    kz = np.where(is1, k1, np.where(is2, k2, 0))
    ref = saddles[kz] if K else np.zeros_like(n1)
    return nb, tb, (1.0 - lam) * is1 + lam * is2, ref

"""One elliptical zone's harmonic field (paper eq 8–10; docs/maths.md §One zone's field): the
Joukowski map and its derivatives.

The conformal map sends the outside of the ellipse onto the outside of the circle |ζ| = r₀; there a
unit sink at the goal's image ζ_g and a source of strength q at ζ = 0 give the complex potential
W = log(ζ − ζ_g) − q log ζ. Equivalent point placement q = r₀/(r₀ + |ζ_g|) puts the only
stagnation point on the boundary, so no gradient line enters. Vectorized over points and zones;
the scene's switching and blending of these fields is :mod:`ispace_viz.core.field.junction`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.backend import kernels
from ispace_viz.core.geometry.ellipse import SecurityEllipse

Array = np.ndarray


def joukowski_zeta(w: Array, c: Array) -> tuple[Array, Array]:
    """Outside-branch inverse of w = ζ + c²/(4ζ): returns (ζ, s), s = √(w−c)·√(w+c)
    (docs/maths.md §One zone's field)."""
    s = np.sqrt(w - c) * np.sqrt(w + c)
    return 0.5 * (w + s), s


def equivalent_point_q(r0: Array, zeta_goal: Array) -> Array:
    """Equivalent point placement in the ζ-plane, elementwise: q = r₀ / (r₀ + |ζ_g|)
    (docs/maths.md §One zone's field)."""
    return r0 / (r0 + np.abs(zeta_goal))


@dataclass(frozen=True)
class ZoneParams:
    """Per-zone constants of the field, as arrays over the K zones (struct of arrays)."""

    center: Array  # complex, o
    rot: Array  # complex, e^{−iγ}
    c: Array  # focal half-distance
    r0: Array
    zeta_goal: Array  # complex, ζ(g)
    q: Array

    def take(self, k: Array) -> ZoneParams:
        return ZoneParams(*(getattr(self, f)[k] for f in ("center", "rot", "c", "r0", "zeta_goal", "q")))


def zone_params(ellipses: tuple[SecurityEllipse, ...], goal: tuple[float, float], q: float | None) -> ZoneParams:
    """Constants of each zone's field; q=None means equivalent point placement per zone.

    A manual q below a zone's equivalent-point value is raised to it for that zone: below it the
    field flows into the zone on its far side (docs/maths.md §One zone's field), where no steering
    can both follow the field and stay out — robots stalled there at q = 0.01 (22% of hard starts).
    Above it the saddle leaves the boundary and the zone only repels more. :func:`raised_q` names
    the zones where this happened.
    """
    center = np.array([complex(*e.center) for e in ellipses], dtype=complex)
    rot = np.exp(-1j * np.array([e.angle for e in ellipses], dtype=float))
    c = np.array([e.focal_c for e in ellipses], dtype=float)
    r0 = np.array([e.r0 for e in ellipses], dtype=float)
    w_goal = rot * (complex(*goal) - center)
    zeta_goal, _ = joukowski_zeta(w_goal, c)
    q_eq = equivalent_point_q(r0, zeta_goal)
    qs = q_eq if q is None else np.maximum(float(q), q_eq)
    return ZoneParams(center, rot, c, r0, zeta_goal, qs)


def raised_q(zp: ZoneParams, q: float | None) -> tuple[int, ...]:
    """The zones whose manual q was raised to their equivalent-point value (() for q = None)."""
    if q is None:
        return ()
    return tuple(int(k) for k in np.flatnonzero(zp.q > float(q)))


def zone_field(z: Array, zp: ZoneParams) -> tuple[Array, Array, Array]:
    """ρ = −∇Ψ and F, F' of one zone's field at complex points z (zp broadcast against z).

    Returns:
        (F, dF, W): F = −dW/dz so ρ_x + iρ_y = conj(F); dF = F'; W the complex potential
        (Re W = Ψ). J = [[Re F', −Im F'], [−Im F', −Re F']].
    """
    F, dF, zeta, u = _zone_derivatives(z, zp)
    W = np.log(u) - zp.q * np.log(zeta)
    return F, dF, W


def _zone_derivatives(z: Array, zp: ZoneParams) -> tuple[Array, Array, Array, Array]:
    """F, F' (and ζ, ζ − ζ_g) of a zone's field: the part of :func:`zone_field` ρ and J need.

    Only points inside a zone (its centre, its focal segment) or at the goal can divide by
    zero here; the callers replace those values (push-out normal, goal guard), so the
    floating-point warnings are silenced rather than printed into a live sandbox's log.
    Large inputs go to the compiled twin (:func:`ispace_viz.core.backend.kernels.zone_derivatives`).
    """
    if kernels.use_for(math.prod(np.broadcast_shapes(np.shape(z), np.shape(zp.q)))):
        return kernels.zone_derivatives(z, zp.center, zp.rot, zp.c, zp.zeta_goal, zp.q)
    return _zone_derivatives_numpy(z, zp)


def _zone_derivatives_numpy(z: Array, zp: ZoneParams) -> tuple[Array, Array, Array, Array]:
    """:func:`_zone_derivatives` in numpy complex arithmetic (the reference of the compiled twin).

    numpy's complex operations (SIMD products, the C library's complex square root) are not the
    operation-by-operation sequence of Python's ``complex``; the compiled twin follows Python's
    (it equals the scalar fast path bit for bit), so the two agree to ~1e-15 relative.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        w = zp.rot * (z - zp.center)
        zeta, s = joukowski_zeta(w, zp.c)
        inv_s = 1.0 / s
        zeta_z = zp.rot * zeta * inv_s
        zeta_zz = -(zp.rot * zp.rot) * zp.c * zp.c * (0.5 * inv_s * inv_s * inv_s)
        u = zeta - zp.zeta_goal
        inv_u = 1.0 / u
        inv_zeta = 1.0 / zeta
        h = inv_u - zp.q * inv_zeta
        dh = zp.q * inv_zeta * inv_zeta - inv_u * inv_u
        F = -zeta_z * h
        dF = -(zeta_zz * h + zeta_z * zeta_z * dh)
    return F, dF, zeta, u


def rho_and_jacobian(F: Array, dF: Array) -> tuple[Array, Array]:
    """(…,2) ρ and (…,2,2) J from F, F', written in place (7× faster than stacking; docs/maths.md
    §One zone's field)."""
    rho = np.empty(np.shape(F) + (2,))
    rho[..., 0] = F.real
    np.negative(F.imag, out=rho[..., 1])
    jac = np.empty(np.shape(dF) + (2, 2))
    jac[..., 0, 0] = dF.real
    np.negative(dF.imag, out=jac[..., 0, 1])
    jac[..., 1, 0] = jac[..., 0, 1]
    np.negative(dF.real, out=jac[..., 1, 1])
    return rho, jac


def zone_saddle(zp: ZoneParams, k: int) -> tuple[float, float]:
    """Stagnation point of zone k's field: ζ* = −q ζ_g/(1 − q), mapped back to the floor."""
    zeta_star = -zp.q[k] * zp.zeta_goal[k] / (1.0 - zp.q[k])
    w = zeta_star + zp.c[k] ** 2 / (4.0 * zeta_star)
    z = zp.center[k] + w / zp.rot[k]
    return float(z.real), float(z.imag)

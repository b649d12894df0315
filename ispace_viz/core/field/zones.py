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
from ispace_viz.core.geometry.eberly import signed_distance_local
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


#: Share of the free space behind a zone that a manual q may give its saddle: above it the zone's
#: backward flow reaches a neighbour's cell and the blend has stable zeros (cluttered_room at
#: q = 0.99: 4 stable nodes, 56% of starts arrived). See docs/maths.md §One zone's field.
SADDLE_SHARE = 0.5


def zone_params(ellipses: tuple[SecurityEllipse, ...], goal: tuple[float, float], q: float | None,
                room_gap: Array | None = None) -> ZoneParams:
    """Constants of each zone's field; q=None means equivalent point placement per zone.

    A manual q is kept between two per-zone bounds (docs/maths.md §One zone's field):
    - below a zone's equivalent-point value it is raised to it: below it the field flows into the
      zone on its far side, where no steering can both follow the field and stay out — robots
      stalled there at q = 0.01 (22% of hard starts);
    - above it the saddle leaves the boundary into the free space behind the zone, and is kept
      within :data:`SADDLE_SHARE` of the gap from the zone's back point to the nearest other
      boundary (``room_gap``, (K,) m, see :func:`back_gaps`; None: no upper bound): further out the
      zone's flow away from the goal meets a neighbour's field in their blend and traps robots.

    :func:`q_bound_notes` names the zones where a bound acted.
    """
    center = np.array([complex(*e.center) for e in ellipses], dtype=complex)
    rot = np.exp(-1j * np.array([e.angle for e in ellipses], dtype=float))
    c = np.array([e.focal_c for e in ellipses], dtype=float)
    r0 = np.array([e.r0 for e in ellipses], dtype=float)
    w_goal = rot * (complex(*goal) - center)
    zeta_goal, _ = joukowski_zeta(w_goal, c)
    q_eq = equivalent_point_q(r0, zeta_goal)
    if q is None:
        qs = q_eq
    else:
        qs = np.maximum(float(q), q_eq)
        if room_gap is not None:
            a = np.array([e.a for e in ellipses], dtype=float)
            b = np.array([e.b for e in ellipses], dtype=float)
            gap = np.asarray(room_gap, float)
            finite = np.isfinite(gap)
            cap = np.ones_like(qs)
            cap[finite] = saddle_q(zeta_goal[finite], c[finite], r0[finite], a[finite], b[finite],
                                   SADDLE_SHARE * gap[finite])
            qs = np.minimum(qs, cap)
    return ZoneParams(center, rot, c, r0, zeta_goal, qs)


#: Grid points per bracketing pass of :func:`saddle_q`.
_SADDLE_GRID = 128


def saddle_q(zeta_goal: Array, c: Array, r0: Array, a: Array, b: Array, clearance: Array) -> Array:
    """Per zone, the q whose saddle lies ``clearance`` m outside the zone (≥ the equivalent-point q).

    The saddle ζ* = −q ζ_g/(1 − q) runs out along the ray opposite ζ_g as q grows; at |ζ*| = t its
    distance from the ellipse grows with t. The root t lies in [r₀, r₀ + a + clearance]
    (|w| ≥ t − c²/4t ≥ t − r₀ bounds the distance from below); it is bracketed on a grid of that
    interval, the bracket gridded again and the root interpolated linearly (two vectorized
    distance calls: ~1e-9 m), and q = t/(t + |ζ_g|).
    """
    u = (-zeta_goal / np.abs(zeta_goal))[:, None]
    target = np.maximum(np.asarray(clearance, float), 0.0)[:, None]
    lo, hi = r0.astype(float)[:, None], (r0 + a + target[:, 0])[:, None]
    steps = np.linspace(0.0, 1.0, _SADDLE_GRID)[None, :]
    K = np.arange(len(r0))
    for _ in range(2):
        t = lo + (hi - lo) * steps
        zeta = t * u
        w = zeta + (c * c)[:, None] / (4.0 * zeta)
        d, _ = signed_distance_local(np.stack([w.real, w.imag], -1), a[:, None], b[:, None])
        d -= target
        i = np.clip((d <= 0).sum(axis=1) - 1, 0, _SADDLE_GRID - 2)  # d grows with t: last point below
        d0, d1 = d[K, i], d[K, i + 1]
        t0, t1 = t[K, i], t[K, i + 1]
        lo, hi = t0[:, None], t1[:, None]
    frac = np.where(d1 > d0, -d0 / np.where(d1 > d0, d1 - d0, 1.0), 0.0)
    root = t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)
    return root / (root + np.abs(zeta_goal))


def q_bound_notes(q_used: Array, q: float | None) -> list[tuple[str, tuple[int, ...], str]]:
    """(verb, zones, why) for each bound of :func:`zone_params` that acted on a manual q, from the
    (K,) q the zones use (the loader's warning and the GUI's status say the same)."""
    if q is None:
        return []
    q_used = np.asarray(q_used, dtype=float)
    notes = [("raised", tuple(int(k) for k in np.flatnonzero(q_used > q)),
              "its equivalent-point value; below it the field flows into the zone"),
             ("lowered", tuple(int(k) for k in np.flatnonzero(q_used < q)),
              "higher, its saddle leaves the near half of the free space behind the zone and traps robots")]
    return [n for n in notes if n[1]]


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

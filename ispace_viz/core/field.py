"""Harmonic navigation fields of elliptical security zones (SPEC §2–4, paper eq 8–10, Fig 8).

One zone: the conformal (Joukowski) map sends the outside of the ellipse onto the outside of the
circle |ζ| = r₀; there a unit sink at the goal's image ζ_g and a source of strength q at ζ = 0
give the complex potential W = log(ζ − ζ_g) − q log ζ. Equivalent point placement
q = r₀/(r₀ + |ζ_g|) puts the only stagnation point on the boundary, so no gradient line enters.

Several zones: closest-zone switching on σ_eq = d₁ − d₂ with a boundary-layer blend of width δ.
All evaluations are vectorized over arrays of points.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ispace_viz.core.geometry import EllipseArrays, SecurityEllipse, ellipse_gap, signed_distances

Array = np.ndarray

#: Points closer than this to the goal get ρ = 0, J = 0 (ρ is singular there; never evaluated).
GOAL_GUARD_M = 1e-9


def joukowski_zeta(w: Array, c: Array) -> tuple[Array, Array]:
    """Outside-branch inverse of w = ζ + c²/(4ζ): returns (ζ, s), s = √(w−c)·√(w+c) (SPEC §3)."""
    s = np.sqrt(w - c) * np.sqrt(w + c)
    return 0.5 * (w + s), s


def equivalent_point_q(r0: float, zeta_goal: complex) -> float:
    """Equivalent point placement in the ζ-plane: q = r₀ / (r₀ + |ζ_g|) (SPEC §2–3)."""
    return float(r0 / (r0 + abs(zeta_goal)))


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
    """Constants of each zone's field; q=None means equivalent point placement per zone."""
    center = np.array([complex(*e.center) for e in ellipses], dtype=complex)
    rot = np.exp(-1j * np.array([e.angle for e in ellipses], dtype=float))
    c = np.array([e.focal_c for e in ellipses], dtype=float)
    r0 = np.array([e.r0 for e in ellipses], dtype=float)
    w_goal = rot * (complex(*goal) - center)
    zeta_goal, _ = joukowski_zeta(w_goal, c)
    if q is None:
        qs = r0 / (r0 + np.abs(zeta_goal))
    else:
        qs = np.full(len(ellipses), float(q))
    return ZoneParams(center, rot, c, r0, zeta_goal, qs)


def zone_field(z: Array, zp: ZoneParams) -> tuple[Array, Array, Array]:
    """ρ = −∇Ψ and F, F' of one zone's field at complex points z (zp broadcast against z).

    Returns:
        (F, dF, W): F = −dW/dz so ρ_x + iρ_y = conj(F); dF = F'; W the complex potential
        (Re W = Ψ). J = [[Re F', −Im F'], [−Im F', −Re F']].
    """
    w = zp.rot * (z - zp.center)
    zeta, s = joukowski_zeta(w, zp.c)
    zeta_z = zp.rot * zeta / s
    zeta_zz = -(zp.rot * zp.rot) * zp.c * zp.c / (2.0 * s * s * s)
    u = zeta - zp.zeta_goal
    h = 1.0 / u - zp.q / zeta
    dh = -1.0 / (u * u) + zp.q / (zeta * zeta)
    F = -zeta_z * h
    dF = -(zeta_zz * h + zeta_z * zeta_z * dh)
    W = np.log(u) - zp.q * np.log(zeta)
    return F, dF, W


def rho_and_jacobian(F: Array, dF: Array) -> tuple[Array, Array]:
    """(…,2) ρ and (…,2,2) J from F, F' (SPEC §3)."""
    rho = np.stack([F.real, -F.imag], axis=-1)
    jac = np.stack(
        [np.stack([dF.real, -dF.imag], -1), np.stack([-dF.imag, -dF.real], -1)],
        axis=-2,
    )
    return rho, jac


def zone_saddle(zp: ZoneParams, k: int) -> tuple[float, float]:
    """Stagnation point of zone k's field: ζ* = −q ζ_g/(1 − q), mapped back to the floor."""
    zeta_star = -zp.q[k] * zp.zeta_goal[k] / (1.0 - zp.q[k])
    w = zeta_star + zp.c[k] ** 2 / (4.0 * zeta_star)
    z = zp.center[k] + w / zp.rot[k]
    return float(z.real), float(z.imag)


def smoothstep(u: Array) -> tuple[Array, Array]:
    """s(u) = ½ + (3u − u³)/4 on |u| ≤ 1 (0 below, 1 above) and s'(u) (SPEC §4)."""
    uc = np.clip(u, -1.0, 1.0)
    s = 0.5 + (3.0 * uc - uc**3) / 4.0
    ds = np.where(np.abs(u) < 1.0, 0.75 * (1.0 - uc * uc), 0.0)
    return s, ds


@dataclass(frozen=True)
class FieldSample:
    """The blended field at N points, with what the controller, recorder and GUI need.

    Attributes:
        rho: (N, 2) ρ.
        jac: (N, 2, 2) ∂ρ/∂(x, y).
        d1, d2: (N,) signed distances to the closest and second closest zone (d2 = +inf if K < 2).
        k1, k2: (N,) indices of those zones (−1 if absent).
        lam: (N,) blend weight λ of zone k2 (0 outside the boundary layer).
        inside: (N,) point inside a security ellipse (ρ is then the outward normal of k1, J = 0).
        normal1: (N, 2) outward normal of zone k1 at the closest boundary point.
    """

    rho: Array
    jac: Array
    d1: Array
    d2: Array
    k1: Array
    k2: Array
    lam: Array
    inside: Array
    normal1: Array

    @property
    def clearance(self) -> Array:
        return self.d1


def _goal_only(z: Array, goal: complex) -> tuple[Array, Array]:
    u = z - goal
    F = -1.0 / u
    dF = 1.0 / (u * u)
    return F, dF


@dataclass(frozen=True)
class NavigationField:
    """The field of a whole scene: K zones around one goal, switched and blended (SPEC §4).

    Build with :func:`build_field`. Immutable: a parameter change builds a new one (cheap).
    """

    ellipses: tuple[SecurityEllipse, ...]
    goal: tuple[float, float]
    zones: ZoneParams
    arrays: EllipseArrays
    boundary_layer: float  # δ actually used, m
    boundary_layer_requested: float
    min_gap: float  # smallest gap between non-overlapping zones (inf if < 2 zones)
    overlapping: tuple[tuple[int, int], ...]

    @property
    def q(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.zones.q)

    @property
    def clamped(self) -> bool:
        return self.boundary_layer < self.boundary_layer_requested

    def saddles(self) -> list[tuple[float, float]]:
        return [zone_saddle(self.zones, k) for k in range(len(self.ellipses))]

    def evaluate(self, points: Array, distances: tuple[Array, Array] | None = None) -> FieldSample:
        """Blended ρ, J and switching data at (N, 2) points.

        Args:
            points: (N, 2) floor points, m.
            distances: optional ``signed_distances(points, self.arrays)`` computed earlier for the
                same points and zones (a fixed display grid reuses it while only q or δ change).
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        n = p.shape[0]
        z = p[:, 0] + 1j * p[:, 1]
        goal = complex(*self.goal)
        K = len(self.ellipses)
        if K == 0:
            F, dF = _goal_only(z, goal)
            rho, jac = rho_and_jacobian(F, dF)
            inf = np.full(n, np.inf)
            return _guard_goal(
                FieldSample(rho, jac, inf, inf, -np.ones(n, int), -np.ones(n, int), np.zeros(n),
                            np.zeros(n, bool), np.zeros((n, 2))), z, goal)
        d, normals = distances if distances is not None else signed_distances(p, self.arrays)
        if K == 1:
            k1 = np.zeros(n, dtype=int)
            k2 = -np.ones(n, dtype=int)
            d1 = d[:, 0]
            d2 = np.full(n, np.inf)
        else:
            order = np.argpartition(d, 1, axis=1)[:, :2]
            dd = np.take_along_axis(d, order, axis=1)
            swap = dd[:, 1] < dd[:, 0]
            k1 = np.where(swap, order[:, 1], order[:, 0])
            k2 = np.where(swap, order[:, 0], order[:, 1])
            d1 = np.take_along_axis(d, k1[:, None], 1)[:, 0]
            d2 = np.take_along_axis(d, k2[:, None], 1)[:, 0]
        rows = np.arange(n)
        n1 = normals[rows, k1]
        F1, dF1, _ = zone_field(z, self.zones.take(k1))
        rho, jac = rho_and_jacobian(F1, dF1)
        lam = np.zeros(n)
        if K >= 2 and self.boundary_layer > 0:
            u = (d1 - d2) / self.boundary_layer
            band = u > -1.0
            if np.any(band):
                idx = np.nonzero(band)[0]
                lam_b, dlam_b = smoothstep(u[idx])
                F2, dF2, _ = zone_field(z[idx], self.zones.take(k2[idx]))
                rho2, jac2 = rho_and_jacobian(F2, dF2)
                n2 = normals[idx, k2[idx]]
                grad_lam = (dlam_b / self.boundary_layer)[:, None] * (n1[idx] - n2)
                r1 = rho[idx]
                lb = lam_b[:, None]
                rho[idx] = (1.0 - lb) * r1 + lb * rho2
                blend = (1.0 - lb[..., None]) * jac[idx] + lb[..., None] * jac2
                jac[idx] = blend + (rho2 - r1)[:, :, None] * grad_lam[:, None, :]
                lam[idx] = lam_b
        ins = d1 < 0
        if np.any(ins):
            rho[ins] = n1[ins]
            jac[ins] = 0.0
            lam[ins] = 0.0
        return _guard_goal(FieldSample(rho, jac, d1, d2, k1, k2, lam, ins, n1), z, goal)

    def single_zone(self, k: int, points: Array) -> tuple[Array, Array]:
        """ρ and J of zone k's own field alone (no switching), at (N, 2) points."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        F, dF, _ = zone_field(p[:, 0] + 1j * p[:, 1], self.zones.take(np.array([k])))
        return rho_and_jacobian(F, dF)

    def potential(self, k: int, points: Array) -> Array:
        """Ψ = Re W of zone k's field at (N, 2) points."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        _, _, W = zone_field(p[:, 0] + 1j * p[:, 1], self.zones.take(np.array([k])))
        return W.real


def _guard_goal(fs: FieldSample, z: Array, goal: complex) -> FieldSample:
    at_goal = np.abs(z - goal) < GOAL_GUARD_M
    if np.any(at_goal):
        fs.rho[at_goal] = 0.0
        fs.jac[at_goal] = 0.0
    return fs


@lru_cache(maxsize=4096)
def _pair_gap(e1: SecurityEllipse, e2: SecurityEllipse) -> float:
    """Gap between two zones (both directions), memoised: a slider or a drag keeps most pairs."""
    return float(min(ellipse_gap(e1, e2), ellipse_gap(e2, e1)))


def build_field(
    ellipses: tuple[SecurityEllipse, ...] | list[SecurityEllipse],
    goal: tuple[float, float],
    q: float | None = None,
    boundary_layer: float = 0.0,
) -> NavigationField:
    """Assemble the scene field; δ is clamped to 95% of the smallest gap between zones."""
    ellipses = tuple(ellipses)
    zp = zone_params(ellipses, goal, q)
    min_gap = np.inf
    overlapping: list[tuple[int, int]] = []
    for i in range(len(ellipses)):
        for j in range(i + 1, len(ellipses)):
            g = _pair_gap(ellipses[i], ellipses[j])
            if g <= 0:
                overlapping.append((i, j))
            else:
                min_gap = min(min_gap, g)
    delta = max(0.0, float(boundary_layer))
    used = min(delta, 0.95 * min_gap) if np.isfinite(min_gap) else delta
    return NavigationField(ellipses, (float(goal[0]), float(goal[1])), zp, EllipseArrays.of(ellipses),
                           float(used), delta, float(min_gap), tuple(overlapping))


def heading_gradient(rho: Array, jac: Array) -> Array:
    """∇φ_ρ = (ρ_x ∇ρ_y − ρ_y ∇ρ_x)/|ρ|² (eq 15), (N, 2); zero where ρ = 0."""
    r2 = rho[:, 0] ** 2 + rho[:, 1] ** 2
    num = rho[:, 0:1] * jac[:, 1, :] - rho[:, 1:2] * jac[:, 0, :]
    return num / np.where(r2 > 0, r2, np.inf)[:, None]


def streamlines(
    field: NavigationField,
    seeds: Array,
    step_m: float = 0.02,
    max_steps: int = 4000,
    goal_radius_m: float = 0.05,
) -> tuple[Array, Array, Array]:
    """Gradient lines dp/ds = ρ/|ρ| from seeds by RK4, vectorized over seeds (paper Fig 8).

    Returns:
        (paths, lengths, reached): paths (S, max_steps+1, 2) with rows after a line's end
        repeating its last point; lengths (S,) number of valid points; reached (S,) bool.
    """
    p = np.asarray(seeds, dtype=float).reshape(-1, 2).copy()
    S = p.shape[0]
    goal = np.array(field.goal)
    paths = np.empty((S, max_steps + 1, 2))
    paths[:, 0] = p
    alive = np.ones(S, bool)
    reached = np.zeros(S, bool)
    lengths = np.ones(S, int)

    def direction(x: Array) -> Array:
        r = field.evaluate(x).rho
        nrm = np.hypot(r[:, 0], r[:, 1])
        return r / np.where(nrm > 0, nrm, 1.0)[:, None]

    for i in range(1, max_steps + 1):
        if not alive.any():
            paths[:, i:] = paths[:, i - 1 : i]
            break
        idx = np.nonzero(alive)[0]
        x = p[idx]
        k1 = direction(x)
        k2 = direction(x + 0.5 * step_m * k1)
        k3 = direction(x + 0.5 * step_m * k2)
        k4 = direction(x + step_m * k3)
        x = x + step_m / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        p[idx] = x
        paths[:, i] = p
        lengths[idx] += 1
        done = np.hypot(*(x - goal).T) < goal_radius_m
        reached[idx[done]] = True
        alive[idx[done]] = False
    return paths, lengths, reached

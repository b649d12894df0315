"""Harmonic navigation fields of elliptical security zones (SPEC §2–4, paper eq 8–10, Fig 8).

One zone: the conformal (Joukowski) map sends the outside of the ellipse onto the outside of the
circle |ζ| = r₀; there a unit sink at the goal's image ζ_g and a source of strength q at ζ = 0
give the complex potential W = log(ζ − ζ_g) − q log ζ. Equivalent point placement
q = r₀/(r₀ + |ζ_g|) puts the only stagnation point on the boundary, so no gradient line enters.

Several zones: closest-zone switching on σ_eq = d₁ − d₂ with a boundary-layer blend of width δ.
All evaluations are vectorized over arrays of points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import fields as dataclass_fields
from functools import cached_property

import numpy as np

from ispace_viz.core import kernels, parallel
from ispace_viz.core.gaps import zone_gaps
from ispace_viz.core.geometry import (
    EllipseArrays,
    SecurityEllipse,
    signed_distance_local,
    signed_distances,
    two_closest,
    two_closest_of,
)
from ispace_viz.core.walls import WALL_NAMES, RoomWalls, ellipse_line_gaps, room_walls, wall_field

Array = np.ndarray

#: Points per block of :meth:`NavigationField.evaluate` (keeps the (N, K) temporaries in cache).
EVAL_BLOCK = 8192

#: Points closer than this to the goal get ρ = 0, J = 0 (ρ is singular there; never evaluated).
GOAL_GUARD_M = 1e-9


def joukowski_zeta(w: Array, c: Array) -> tuple[Array, Array]:
    """Outside-branch inverse of w = ζ + c²/(4ζ): returns (ζ, s), s = √(w−c)·√(w+c) (SPEC §3)."""
    s = np.sqrt(w - c) * np.sqrt(w + c)
    return 0.5 * (w + s), s


def equivalent_point_q(r0: Array, zeta_goal: Array) -> Array:
    """Equivalent point placement in the ζ-plane: q = r₀ / (r₀ + |ζ_g|) (SPEC §2–3), elementwise."""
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
    """Constants of each zone's field; q=None means equivalent point placement per zone."""
    center = np.array([complex(*e.center) for e in ellipses], dtype=complex)
    rot = np.exp(-1j * np.array([e.angle for e in ellipses], dtype=float))
    c = np.array([e.focal_c for e in ellipses], dtype=float)
    r0 = np.array([e.r0 for e in ellipses], dtype=float)
    w_goal = rot * (complex(*goal) - center)
    zeta_goal, _ = joukowski_zeta(w_goal, c)
    if q is None:
        qs = equivalent_point_q(r0, zeta_goal)
    else:
        qs = np.full(len(ellipses), float(q))
    return ZoneParams(center, rot, c, r0, zeta_goal, qs)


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
    Large inputs go to the compiled twin (:func:`ispace_viz.core.kernels.zone_derivatives`).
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
    """(…,2) ρ and (…,2,2) J from F, F' (SPEC §3), written in place (7× faster than stacking)."""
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
        normal1: (N, 2) outward normal of zone k1 at the closest boundary point (for a wall: its
            normal into the room).
        normal2: (N, 2) the same for k2 (zero where there is no k2), or None.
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
    normal2: Array | None = None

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
    min_gap: float  # smallest gap between non-overlapping boundaries (zones, margin lines; inf if none)
    overlapping: tuple[tuple[int, int], ...]
    walls: RoomWalls | None = None  # the room's margin lines as boundaries (SPEC §8); None: open plane
    wall_overlaps: tuple[tuple[int, int], ...] = ()  # (zone, wall) pairs whose gap is ≤ 0

    @property
    def n_boundaries(self) -> int:
        """Zones of the closest-zone switching: K ellipses, then the 4 walls (if any)."""
        return len(self.ellipses) + (0 if self.walls is None else len(self.walls))

    def boundary_name(self, k: int) -> str:
        """``zone k`` for a security ellipse, ``left wall`` … for boundary K + i, ``none`` for −1."""
        K = len(self.ellipses)
        if k < 0:
            return "none"
        return f"zone {k}" if k < K else f"{WALL_NAMES[k - K]} wall"

    @property
    def q(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.zones.q)

    @property
    def clamped(self) -> bool:
        return self.boundary_layer < self.boundary_layer_requested

    def boundary_distances(self, points: Array) -> Array:
        """(N, K + 4) signed distances to every boundary: the zones, then the wall lines (if any)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        parts = []
        if self.ellipses:
            with np.errstate(invalid="ignore", divide="ignore"):
                parts.append(signed_distances(p, self.arrays)[0])
        if self.walls is not None:
            parts.append(self.walls.distances(p))
        return np.concatenate(parts, axis=1) if parts else np.zeros((p.shape[0], 0))

    @cached_property
    def saddle_points(self) -> Array:
        """(K, 2) the zones' stagnation points (read-only; :meth:`saddles` as an array)."""
        a = np.array(self.saddles(), dtype=float).reshape(-1, 2)
        a.setflags(write=False)
        return a

    def saddles(self) -> list[tuple[float, float]]:
        return [zone_saddle(self.zones, k) for k in range(len(self.ellipses))]

    def evaluate(self, points: Array, distances: tuple[Array, Array] | None = None) -> FieldSample:
        """Blended ρ, J and switching data at (N, 2) points.

        Args:
            points: (N, 2) floor points, m.
            distances: optional ``signed_distances(points, self.arrays)`` computed earlier for the
                same points and zones (a fixed display grid reuses it while only q or δ change).

        Large inputs are evaluated in near-equal blocks of at most EVAL_BLOCK points, which keeps
        the (N, K) work arrays in the CPU cache (measured ~20% faster on a 200×200 grid) and runs
        the blocks on both cores (:func:`ispace_viz.core.parallel.map_chunks`). The blocks depend
        only on N, so the result does not depend on the number of threads.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        if p.shape[0] > EVAL_BLOCK:
            kernels.use_for(p.shape[0])  # large work loads the compiled kernels for its blocks

            def block(i: int, j: int) -> FieldSample:
                return self._evaluate(p[i:j], None if distances is None else tuple(x[i:j] for x in distances))

            parts = parallel.map_chunks(block, parallel.chunk_bounds(p.shape[0], EVAL_BLOCK))
            return FieldSample(*(np.concatenate([getattr(s, f.name) for s in parts])
                                 for f in dataclass_fields(FieldSample)))
        return self._evaluate(p, distances)

    def _evaluate(self, p: Array, distances: tuple[Array, Array] | None = None) -> FieldSample:
        n = p.shape[0]
        z = p[:, 0] + 1j * p[:, 1]
        goal = complex(*self.goal)
        K = len(self.ellipses)
        walls = self.walls
        if K == 0 and walls is None:
            F, dF = _goal_only(z, goal)
            rho, jac = rho_and_jacobian(F, dF)
            inf = np.full(n, np.inf)
            return _guard_goal(
                FieldSample(rho, jac, inf, inf, -np.ones(n, int), -np.ones(n, int), np.zeros(n),
                            np.zeros(n, bool), np.zeros((n, 2))), z, goal)
        if K == 0:
            inf = np.full(n, np.inf)
            d1, d2, k1, k2, n1, n2 = inf, inf, -np.ones(n, int), -np.ones(n, int), np.zeros((n, 2)), np.zeros((n, 2))
        elif distances is not None:
            d1, d2, k1, k2, n1, n2 = two_closest_of(*distances)
        else:
            d1, d2, k1, k2, n1, n2 = two_closest(p, self.arrays)
        third = None
        if walls is not None:
            ke = (k1, k2)
            d1, d2, k1, k2, n1, n2, third = _merge_walls(walls.distances(p), walls, K, d1, d2, k1, k2, n1, n2)
            third = (*third, *ke)
        F1, dF1 = self._boundary_derivatives(z, k1)
        rho, jac = rho_and_jacobian(F1, dF1)
        lam = np.zeros(n)
        delta = self.boundary_layer
        nb = self.n_boundaries
        if nb >= 2 and delta > 0:
            u = d1 - d2
            u /= delta
            idx = np.flatnonzero(u > -1.0)
            if idx.size:
                lam_b, dlam_b = smoothstep(u[idx])
                F2, dF2 = self._boundary_derivatives(z[idx], k2[idx])
                rho2, jac2 = rho_and_jacobian(F2, dF2)
                dlam_b /= delta
                grad_lam = dlam_b[:, None] * (n1[idx] - n2[idx])
                r1 = rho[idx]
                lb = lam_b[:, None]
                om = 1.0 - lb
                drho = rho2 - r1
                rho[idx] = om * r1 + lb * rho2
                blend = om[..., None] * jac[idx] + lb[..., None] * jac2
                blend += drho[:, :, None] * grad_lam[:, None, :]
                jac[idx] = blend
                lam[idx] = lam_b
                if nb >= 3:
                    self._third_zone(p, z, idx, d1, d2, k1, k2, n1, n2, rho, jac, lam, third)
        ins = d1 < 0
        if np.any(ins):
            rho[ins] = n1[ins]
            jac[ins] = 0.0
            lam[ins] = 0.0
        return _guard_goal(FieldSample(rho, jac, d1, d2, k1, k2, lam, ins, n1, n2), z, goal)

    def _boundary_derivatives(self, z: Array, k: Array) -> tuple[Array, Array]:
        """F, F' of boundary k's own field at z: zone k < K (SPEC §3) or wall k − K (SPEC §8)."""
        K = len(self.ellipses)
        if self.walls is None:
            return _zone_derivatives(z, self.zones.take(k))[:2]
        is_zone = k < K
        if is_zone.all():
            return _zone_derivatives(z, self.zones.take(k))[:2]
        goal = complex(*self.goal)
        if not is_zone.any():
            return wall_field(z, goal, self.walls.image[k - K])
        F = np.empty(z.shape, complex)
        dF = np.empty(z.shape, complex)
        F[is_zone], dF[is_zone] = _zone_derivatives(z[is_zone], self.zones.take(k[is_zone]))[:2]
        w = ~is_zone
        F[w], dF[w] = wall_field(z[w], goal, self.walls.image[k[w] - K])
        return F, dF

    def _third_zone(self, p: Array, z: Array, idx: Array, d1: Array, d2: Array, k1: Array, k2: Array,
                    n1: Array, n2: Array, rho: Array, jac: Array, lam: Array, third: tuple | None) -> None:
        """Where a third boundary is within δ of the second, blend all three (in place).

        The two-closest blend alone switches its partner zone abruptly where d₂ = d₃ inside the
        boundary layer (a jump of ρ at triple junctions that stalls a robot there). The weights
        w_k = Π_{j≠k} s((d_j − d_k)/δ), normalised, are symmetric in the zones, hence continuous
        everywhere; they equal (1 − λ, λ) of SPEC §4 wherever the third zone is δ farther than
        the second, so only these points change. A wall is a boundary like any zone here (a zone
        near a corner meets two walls).

        ``third``: with walls, (d3, k3, n3, k1e, k2e) per point — the third closest among the two
        closest zones and the four walls, and those two zones (any farther zone is searched here).
        """
        delta = self.boundary_layer
        m = idx.size
        if third is None:
            d3, k3, n3 = np.full(m, np.inf), np.full(m, -1), np.zeros((m, 2))
            excl = (k1[idx], k2[idx])
        else:
            d3, k3, n3 = third[0][idx].copy(), third[1][idx].copy(), third[2][idx].copy()
            excl = (third[3][idx], third[4][idx])
        if len(self.ellipses) >= 3 or third is None:
            self._third_ellipse(p, idx, d2, excl, delta, d3, k3, n3)
        near = (k3 >= 0) & (d3 - d2[idx] < delta)
        if near.any():
            self._junction_blend(p[idx[near]], z, idx[near], rho, jac, lam, k2)

    def _junction_blend(self, p: Array, z: Array, sel: Array, rho: Array, jac: Array, lam: Array, k2: Array) -> None:
        """The symmetric blend over every boundary at junction points (in place).

        w_k = Π_{j≠k} s((d_j − d_k)/δ), normalised: a factor differs from 1 only for boundaries
        within δ of each other and w_k = 0 unless d_k < d₁ + δ, so at a point whose third
        closest boundary is δ beyond the second this is the two-zone blend, and wherever three,
        four (a zone near a corner next to another zone) or more meet it stays continuous.
        """
        delta = self.boundary_layer
        K = len(self.ellipses)
        ds, ns = [], []
        if K:
            d, nrm = signed_distances(p, self.arrays)
            ds += [d[:, k] for k in range(K)]
            ns += [nrm[:, k] for k in range(K)]
        if self.walls is not None:
            dw = self.walls.distances(p)
            ds += [dw[:, i] for i in range(4)]
            ns += [np.broadcast_to(self.walls.normal[i], p.shape) for i in range(4)]
        nb, m = len(ds), sel.size
        dmin = np.min(np.stack(ds, -1), axis=1)
        w, grad = [], []
        for k in range(nb):
            wk = np.ones(m)
            gk = np.zeros((m, 2))
            live = ds[k] < dmin + delta
            for j in range(nb):
                if j == k:
                    continue
                sj, dsj = smoothstep((ds[j] - ds[k]) / delta)
                gk = gk * sj[:, None] + (wk * dsj / delta)[:, None] * (ns[j] - ns[k])
                wk = wk * sj
            w.append(np.where(live, wk, 0.0))
            grad.append(np.where(live[:, None], gk, 0.0))
        W = np.sum(w, axis=0)
        gW = np.sum(grad, axis=0)
        r_new = np.zeros((m, 2))
        j_new = np.zeros((m, 2, 2))
        for k in range(nb):
            on = np.flatnonzero(w[k] > 0)
            if on.size == 0:
                continue
            wt = w[k][on] / W[on]
            gwt = (grad[k][on] - wt[:, None] * gW[on]) / W[on, None]
            rk, jk = rho_and_jacobian(*self._boundary_derivatives(z[sel[on]], np.full(on.size, k)))
            r_new[on] += wt[:, None] * rk
            j_new[on] += wt[:, None, None] * jk + rk[:, :, None] * gwt[:, None, :]
        rho[sel] = r_new
        jac[sel] = j_new
        kk2 = k2[sel]
        lam[sel] = np.stack(w, -1)[np.arange(m), kk2] / W

    def _third_ellipse(self, p: Array, idx: Array, d2: Array, excl: tuple[Array, Array], delta: float,
                       d3: Array, k3: Array, n3: Array) -> None:
        """A security ellipse other than ``excl`` closer than d3 and within δ of d₂: into d3/k3/n3."""
        ea = self.arrays
        K = len(self.ellipses)
        # Candidates by the bound d ≥ |p − o| − a (no Eberly iteration for zones that cannot be
        # within δ of the second): most band points have none.
        dx = p[idx, 0:1] - ea.cx
        dy = p[idx, 1:2] - ea.cy
        lower = np.hypot(dx, dy) - ea.a
        rows = np.arange(idx.size)
        for kk in excl:
            is_zone = (kk >= 0) & (kk < K)
            lower[rows[is_zone], kk[is_zone]] = np.inf
        lower[lower >= d3[:, None]] = np.inf
        bi, kk = np.nonzero(lower < (d2[idx] + delta)[:, None])
        if bi.size == 0:
            return
        cx, sx = ea.cos[kk], ea.sin[kk]
        lx = cx * dx[bi, kk] + sx * dy[bi, kk]
        ly = -sx * dx[bi, kk] + cx * dy[bi, kk]
        dk, nl = signed_distance_local(np.stack([lx, ly], -1), ea.a[kk], ea.b[kk])
        order = np.lexsort((dk, bi))  # per point, its closest candidate first
        first = order[np.unique(bi[order], return_index=True)[1]]
        bi, kk, dk, nl, cx, sx = bi[first], kk[first], dk[first], nl[first], cx[first], sx[first]
        better = dk < d3[bi]
        bi, kk, dk, nl, cx, sx = bi[better], kk[better], dk[better], nl[better], cx[better], sx[better]
        d3[bi], k3[bi] = dk, kk
        n3[bi] = np.stack([cx * nl[:, 0] - sx * nl[:, 1], sx * nl[:, 0] + cx * nl[:, 1]], -1)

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


def _merge_walls(wall_d: Array, walls: RoomWalls, K: int, d1: Array, d2: Array, k1: Array, k2: Array,
                 n1: Array, n2: Array) -> tuple:
    """The two closest boundaries among the two closest zones and the four walls (ties: zones first),
    and the third closest of those six as (d3, k3, n3) for the triple-junction blend."""
    n = wall_d.shape[0]
    cand_d = np.concatenate([d1[:, None], d2[:, None], wall_d], axis=1)
    order = np.argsort(cand_d, axis=1, kind="stable")[:, :3]
    rows = np.arange(n)
    cand_k = np.concatenate([k1[:, None], k2[:, None], np.broadcast_to(K + np.arange(4), (n, 4))], axis=1)
    cand_n = np.concatenate([n1[:, None], n2[:, None], np.broadcast_to(walls.normal, (n, 4, 2))], axis=1)
    a, b, c = order[:, 0], order[:, 1], order[:, 2]
    return (cand_d[rows, a], cand_d[rows, b], cand_k[rows, a], cand_k[rows, b],
            cand_n[rows, a], cand_n[rows, b], (cand_d[rows, c], cand_k[rows, c], cand_n[rows, c]))


def _guard_goal(fs: FieldSample, z: Array, goal: complex) -> FieldSample:
    at_goal = np.abs(z - goal) < GOAL_GUARD_M
    if np.any(at_goal):
        fs.rho[at_goal] = 0.0
        fs.jac[at_goal] = 0.0
    return fs


def build_field(
    ellipses: tuple[SecurityEllipse, ...] | list[SecurityEllipse],
    goal: tuple[float, float],
    q: float | None = None,
    boundary_layer: float = 0.0,
    room: tuple[float, float] | None = None,
    wall_margin: float = 0.0,
) -> NavigationField:
    """Assemble the scene field; δ is clamped to 95% of the smallest gap between boundaries.

    Args:
        ellipses, goal, q, boundary_layer: the zones, the goal, q (None: equivalent point
            placement per zone) and the requested δ, m.
        room: (W, D) to bound the field by the room's walls (SPEC §8); None: the open plane.
        wall_margin: m, the walls' security distance (their boundary lines are this far inside).

    The gaps that clamp δ are zone–zone, zone–wall line and between opposite wall lines; two
    adjacent walls meet at a corner, where both fields flow into the room across the other's
    line, so their blend needs no clamp (docs/maths.md).
    """
    ellipses = tuple(ellipses)
    goal = (float(goal[0]), float(goal[1]))
    zp = zone_params(ellipses, goal, q)
    min_gap, overlapping = zone_gaps(ellipses)  # sampled zone–zone gaps (core/gaps.py)
    walls = None
    wall_overlaps: list[tuple[int, int]] = []
    if room is not None:
        walls = room_walls(room, wall_margin, goal)
        W, D = walls.room
        min_gap = min(min_gap, W - 2 * walls.margin, D - 2 * walls.margin)
        if ellipses:
            gaps = ellipse_line_gaps(ellipses, walls)
            wall_overlaps = [(int(k), int(w)) for k, w in zip(*np.nonzero(gaps <= 0), strict=True)]
            if np.any(gaps > 0):
                min_gap = min(min_gap, float(gaps[gaps > 0].min()))
    delta = max(0.0, float(boundary_layer))
    used = min(delta, 0.95 * min_gap) if np.isfinite(min_gap) else delta
    return NavigationField(ellipses, goal, zp, EllipseArrays.of(ellipses), float(max(used, 0.0)), delta,
                           float(min_gap), overlapping, walls, tuple(wall_overlaps))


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

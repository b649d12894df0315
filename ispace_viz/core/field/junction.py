"""Closest-zone switching and its blends (docs/maths.md §Several zones, §Walls; paper Fig 8b): pair,
triple and junction blends.

Every boundary of a scene — the K security ellipses, then the room's four wall lines (docs/maths.md §Walls) —
has its own harmonic field. :func:`blend_closest` mixes the two closest boundaries' fields across
the boundary layer of width δ (docs/maths.md §Several zones); where a third boundary is within δ
of the second (:func:`third_zone`), :func:`junction_blend` replaces that by the symmetric blend over every
boundary, which stays continuous where three or more meet. Everything is vectorized over points
and works in place on the caller's ρ, J and λ arrays.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ispace_viz.core.backend import kernels
from ispace_viz.core.field.walls import RoomWalls, wall_field
from ispace_viz.core.field.zones import ZoneParams, _zone_derivatives, rho_and_jacobian
from ispace_viz.core.geometry.eberly import NEWTON_STOP
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distance_local, signed_distances

Array = np.ndarray


class BlendBoundaries(Protocol):
    """What the blends read from a field (:class:`ispace_viz.core.field.navigation.NavigationField` has it)."""

    ellipses: tuple[SecurityEllipse, ...]
    goal: tuple[float, float]
    zones: ZoneParams
    arrays: EllipseArrays
    boundary_layer: float
    walls: RoomWalls | None

    @property
    def n_boundaries(self) -> int: ...


def smoothstep(u: Array) -> tuple[Array, Array]:
    """s(u) = ½ + (3u − u³)/4 on |u| ≤ 1 (0 below, 1 above) and s'(u) (docs/maths.md §Several zones).

    u³ is u·u·u (as the compiled kernels compute it; numpy's power loop rounds differently).
    """
    uc = np.clip(u, -1.0, 1.0)
    s = 0.5 + (3.0 * uc - uc * uc * uc) / 4.0
    ds = np.where(np.abs(u) < 1.0, 0.75 * (1.0 - uc * uc), 0.0)
    return s, ds


def blend_closest(f: BlendBoundaries, p: Array, z: Array, d1: Array, d2: Array, k1: Array, k2: Array,
                  n1: Array, n2: Array, third: tuple | None) -> tuple[Array, Array, Array]:
    """ρ, J and λ of the closest-zone switching with the boundary-layer blend at N points
    (docs/maths.md §Several zones).

    ρ = (1 − λ) ρ₁ + λ ρ₂, J = (1 − λ) J₁ + λ J₂ + (ρ₂ − ρ₁) ∇λᵀ with λ = s((d₁ − d₂)/δ); then
    the junction points (:func:`third_zone`). ``third`` as :func:`third_zone` takes it.
    """
    delta = f.boundary_layer
    nb = f.n_boundaries
    if kernels.use_for(p.shape[0]):
        rho, jac, lam, band = kernels.pair_blend(z, d1, d2, k1, k2, n1, n2, delta, nb >= 2 and delta > 0, f.zones,
                                                 complex(*f.goal))
        if nb >= 3 and band.any():
            third_zone(f, p, z, np.flatnonzero(band), d1, d2, k1, k2, n1, n2, rho, jac, lam, third)
        return rho, jac, lam
    return _blend_closest_numpy(f, p, z, d1, d2, k1, k2, n1, n2, third)


def _blend_closest_numpy(f: BlendBoundaries, p: Array, z: Array, d1: Array, d2: Array, k1: Array, k2: Array,
                         n1: Array, n2: Array, third: tuple | None) -> tuple[Array, Array, Array]:
    """:func:`blend_closest` in numpy (the reference of the compiled ``pair_blend``)."""
    n = p.shape[0]
    F1, dF1 = boundary_derivatives(f, z, k1)
    rho, jac = rho_and_jacobian(F1, dF1)
    lam = np.zeros(n)
    delta = f.boundary_layer
    nb = f.n_boundaries
    if nb >= 2 and delta > 0:
        u = d1 - d2
        u /= delta
        idx = np.flatnonzero(u > -1.0)
        if idx.size:
            lam_b, dlam_b = smoothstep(u[idx])
            F2, dF2 = boundary_derivatives(f, z[idx], k2[idx])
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
                third_zone(f, p, z, idx, d1, d2, k1, k2, n1, n2, rho, jac, lam, third)
    return rho, jac, lam


def boundary_derivatives(f: BlendBoundaries, z: Array, k: Array) -> tuple[Array, Array]:
    """F, F' of boundary k's own field at z: zone k < K (docs/maths.md §One zone's field) or wall
    k − K (docs/maths.md §Walls)."""
    K = len(f.ellipses)
    if f.walls is None:
        return _zone_derivatives(z, f.zones.take(k))[:2]
    is_zone = k < K
    if is_zone.all():
        return _zone_derivatives(z, f.zones.take(k))[:2]
    goal = complex(*f.goal)
    if not is_zone.any():
        return wall_field(z, goal)
    F = np.empty(z.shape, complex)
    dF = np.empty(z.shape, complex)
    F[is_zone], dF[is_zone] = _zone_derivatives(z[is_zone], f.zones.take(k[is_zone]))[:2]
    w = ~is_zone
    F[w], dF[w] = wall_field(z[w], goal)
    return F, dF


def third_zone(f: BlendBoundaries, p: Array, z: Array, idx: Array, d1: Array, d2: Array, k1: Array, k2: Array,
                n1: Array, n2: Array, rho: Array, jac: Array, lam: Array, third: tuple | None) -> None:
    """Where a third boundary is within δ of the second, blend all three (in place).

    The two-closest blend alone switches its partner zone abruptly where d₂ = d₃ inside the
    boundary layer (a jump of ρ at triple junctions that stalls a robot there). The weights
    w_k = Π_{j≠k} s((d_j − d_k)/δ), normalised, are symmetric in the zones, hence continuous
    everywhere; they equal the pair's (1 − λ, λ) (docs/maths.md §Several zones) wherever the third
    zone is δ farther than the second, so only these points change. A wall is a boundary like any zone here (a zone
    near a corner meets two walls).

    ``third``: with walls, (d3, k3, n3, k1e, k2e) per point — the third closest among the two
    closest zones and the four walls, and those two zones (any farther zone is searched here).
    """
    delta = f.boundary_layer
    m = idx.size
    if third is None:
        d3, k3, n3 = np.full(m, np.inf), np.full(m, -1), np.zeros((m, 2))
        excl = (k1[idx], k2[idx])
    else:
        d3, k3, n3 = third[0][idx].copy(), third[1][idx].copy(), third[2][idx].copy()
        excl = (third[3][idx], third[4][idx])
    if len(f.ellipses) >= 3 or third is None:
        third_ellipse(f, p, idx, d2, excl, delta, d3, k3, n3)
    near = (k3 >= 0) & (d3 - d2[idx] < delta)
    if near.any():
        junction_blend(f, p[idx[near]], z, idx[near], rho, jac, lam, k2)


def junction_blend(f: BlendBoundaries, p: Array, z: Array, sel: Array, rho: Array, jac: Array, lam: Array,
                   k2: Array) -> None:
    """The symmetric blend over every boundary at junction points (in place).

    w_k = Π_{j≠k} s((d_j − d_k)/δ), normalised: a factor differs from 1 only for boundaries
    within δ of each other and w_k = 0 unless d_k < d₁ + δ, so at a point whose third
    closest boundary is δ beyond the second this is the two-zone blend, and wherever three,
    four (a zone near a corner next to another zone) or more meet it stays continuous.

    The weights come from :func:`junction_weights`; the fields of only the (point, boundary)
    pairs with w_k > 0 are evaluated, in one call, and summed per point in boundary order.
    """
    K = len(f.ellipses)
    m = sel.size
    D = np.empty((m, f.n_boundaries))
    N = np.empty((m, f.n_boundaries, 2))
    if K:
        D[:, :K], N[:, :K] = signed_distances(p, f.arrays)
    if f.walls is not None:
        D[:, K:] = f.walls.distances(p)
        N[:, K:] = f.walls.normal
    on, WT, GX, GY, lam_j = junction_weights(D, N[..., 0], N[..., 1], f.boundary_layer, k2[sel])
    lam[sel] = lam_j
    if kernels.use_for(D.size):
        rho[sel], jac[sel] = kernels.junction_field(z[sel], on, WT, GX, GY, f.zones, complex(*f.goal))
        return
    pi, kk = np.nonzero(on)  # row-major: per point, its boundaries in index order
    rk, jk = rho_and_jacobian(*boundary_derivatives(f, z[sel[pi]], kk))
    wt = WT[pi, kk]
    gwt = np.stack([GX[pi, kk], GY[pi, kk]], -1)
    r_new = np.zeros((m, 2))
    j_new = np.zeros((m, 2, 2))
    np.add.at(r_new, pi, wt[:, None] * rk)
    np.add.at(j_new, pi, wt[:, None, None] * jk + rk[:, :, None] * gwt[:, None, :])
    rho[sel] = r_new
    jac[sel] = j_new


def junction_weights(D: Array, NX: Array, NY: Array, delta: float, k2: Array
                     ) -> tuple[Array, Array, Array, Array, Array]:
    """Normalised junction weights over nb boundaries at m points, and their gradients.

    Args:
        D, NX, NY: (m, nb) signed distances to every boundary and the boundaries' unit normals.
        delta: the boundary layer δ, m.
        k2: (m,) the second closest boundary (λ is its weight).

    Returns:
        (on, wt, gx, gy, lam): on (m, nb) w_k > 0; wt = w_k / Σw, (gx, gy) = ∇(w_k / Σw) (zero
        where not on); lam (m,) = w_{k₂} / Σw. Large inputs go to the compiled twin.
    """
    if kernels.use_for(D.size):
        return kernels.junction_weights(D, NX, NY, delta, k2)
    return _junction_weights_numpy(D, NX, NY, delta, k2)


def _junction_weights_numpy(D: Array, NX: Array, NY: Array, delta: float, k2: Array
                            ) -> tuple[Array, Array, Array, Array, Array]:
    """:func:`junction_weights` in numpy, boundary by boundary (the reference of the compiled twin)."""
    m, nb = D.shape
    ds = [D[:, k] for k in range(nb)]
    ns = [np.stack([NX[:, k], NY[:, k]], -1) for k in range(nb)]
    dmin = np.min(D, axis=1)
    w, grad = [], []
    for k in range(nb):
        live = ds[k] < dmin + delta
        if not live.any():  # w_k = 0 at every point (the product below would be zeroed)
            w.append(np.zeros(m))
            grad.append(np.zeros((m, 2)))
            continue
        wk = np.ones(m)
        gk = np.zeros((m, 2))
        for j in range(nb):
            if j == k:
                continue
            sj, dsj = smoothstep((ds[j] - ds[k]) / delta)
            gk = gk * sj[:, None] + (wk * dsj / delta)[:, None] * (ns[j] - ns[k])
            wk = wk * sj
        w.append(np.where(live, wk, 0.0))
        grad.append(np.where(live[:, None], gk, 0.0))
    Wk = np.stack(w, -1)
    W = np.sum(w, axis=0)
    gW = np.sum(grad, axis=0)
    on = Wk > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        wt = Wk / W[:, None]
        G = (np.stack(grad, 1) - wt[..., None] * gW[:, None, :]) / W[:, None, None]
    wt = np.where(on, wt, 0.0)
    G = np.where(on[..., None], G, 0.0)
    return on, wt, G[..., 0], G[..., 1], Wk[np.arange(m), k2] / W


def third_ellipse(f: BlendBoundaries, p: Array, idx: Array, d2: Array, excl: tuple[Array, Array], delta: float,
                   d3: Array, k3: Array, n3: Array) -> None:
    """A security ellipse other than ``excl`` closer than d3 and within δ of d₂: into d3/k3/n3."""
    if kernels.use_for(idx.size * len(f.ellipses)):
        kernels.third_ellipse(p[idx], d2[idx], excl[0], excl[1], delta, f.arrays, NEWTON_STOP, d3, k3, n3)
        return
    _third_ellipse_numpy(f, p, idx, d2, excl, delta, d3, k3, n3)


def _third_ellipse_numpy(f: BlendBoundaries, p: Array, idx: Array, d2: Array, excl: tuple[Array, Array],
                         delta: float, d3: Array, k3: Array, n3: Array) -> None:
    """:func:`third_ellipse` in numpy (the reference of the compiled twin)."""
    ea = f.arrays
    K = len(f.ellipses)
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


def merge_walls(wall_d: Array, walls: RoomWalls, K: int, d1: Array, d2: Array, k1: Array, k2: Array,
                 n1: Array, n2: Array) -> tuple:
    """The two closest boundaries among the two closest zones and the four walls (ties: zones first),
    and the third closest of those six as (d3, k3, n3) for the triple-junction blend."""
    if kernels.use_for(wall_d.shape[0]):
        d, k, nn = kernels.merge_walls(wall_d, K, walls.normal, d1, d2, k1, k2, n1, n2)
        return d[:, 0], d[:, 1], k[:, 0], k[:, 1], nn[:, 0], nn[:, 1], (d[:, 2], k[:, 2], nn[:, 2])
    return _merge_walls_numpy(wall_d, walls, K, d1, d2, k1, k2, n1, n2)


def _merge_walls_numpy(wall_d: Array, walls: RoomWalls, K: int, d1: Array, d2: Array, k1: Array, k2: Array,
                       n1: Array, n2: Array) -> tuple:
    """:func:`merge_walls` in numpy (the reference of the compiled twin)."""
    n = wall_d.shape[0]
    cand_d = np.concatenate([d1[:, None], d2[:, None], wall_d], axis=1)
    order = np.argsort(cand_d, axis=1, kind="stable")[:, :3]
    rows = np.arange(n)
    cand_k = np.concatenate([k1[:, None], k2[:, None], np.broadcast_to(K + np.arange(4), (n, 4))], axis=1)
    cand_n = np.concatenate([n1[:, None], n2[:, None], np.broadcast_to(walls.normal, (n, 4, 2))], axis=1)
    a, b, c = order[:, 0], order[:, 1], order[:, 2]
    return (cand_d[rows, a], cand_d[rows, b], cand_k[rows, a], cand_k[rows, b],
            cand_n[rows, a], cand_n[rows, b], (cand_d[rows, c], cand_k[rows, c], cand_n[rows, c]))

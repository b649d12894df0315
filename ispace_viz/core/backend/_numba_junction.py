"""The numba code of the closest-zone blends (:mod:`ispace_viz.core.field.junction`), behind ``backend.kernels``.

Loops over arrays like :mod:`ispace_viz.core.backend._numba_kernels`, calling the element functions
of :mod:`ispace_viz.core.scalar.elements` (compiled: :mod:`ispace_viz.core.backend._numba_elements`): the blend
(``blend_pair``), the junction weights (``junction_factor``, ``junction_weight``, ``junction_term``)
and the boundaries' fields (``zone_field``, ``wall_field``) are the functions the scalar twin calls.
:func:`merge_walls_kernel`, :func:`third_ellipse_kernel` and :func:`junction_weights_kernel` perform
exactly the floating-point operations of their numpy references (bit-identical results); the zone and
wall fields in :func:`pair_blend_kernel` and :func:`junction_field_kernel` are Python's ``complex``
operations (as :func:`~ispace_viz.core.backend._numba_kernels.zone_derivatives_kernel`), ~1e-15
relative from numpy's complex loops. A division by zero in a boundary's field (a focal point, a
circle's centre, the goal) gives that point NaN in ρ and J, where numpy has inf/nan; the callers
replace both (inside a zone: the push-out normal; at the goal: the guard).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ispace_viz.core.backend import _numba_elements  # noqa: F401 - registers the element functions with numba
from ispace_viz.core.scalar.elements import (
    blend_pair,
    junction_factor,
    junction_term,
    junction_weight,
    rho_jacobian,
    signed_distance_local,
    smoothstep,
    wall_field,
    zone_field,
)

_NAN = math.nan


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _boundary_field(z, k, center, rot, c, zeta_goal, q, goal):
    """F, F' of boundary k at z: zone k < K (elements.zone_field) or wall k − K (elements.wall_field,
    the goal's sink); raises ZeroDivisionError where they do."""
    if k < center.shape[0]:
        F, dF, _, _ = zone_field(z, center[k], rot[k], c[k], zeta_goal[k], q[k])
        return F, dF
    return wall_field(z, goal)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def pair_blend_kernel(z, d1, d2, k1, k2, n1, n2, delta, blend, center, rot, c, zeta_goal, q, goal,
                      rho, jac, lam, band):
    """junction._blend_closest_numpy point by point (before the junction points): ρ, J of zone k₁,
    blended with k₂'s across the boundary layer where d₁ − d₂ > −δ (``band``; outputs in place)."""
    for i in range(z.shape[0]):
        u = 0.0
        in_band = False
        if blend:
            u = d1[i] - d2[i]
            u /= delta
            in_band = u > -1.0
        band[i] = in_band
        lb = 0.0
        try:
            F1, dF1 = _boundary_field(z[i], k1[i], center, rot, c, zeta_goal, q, goal)
            if in_band:
                F2, dF2 = _boundary_field(z[i], k2[i], center, rot, c, zeta_goal, q, goal)
                r0, r1, j00, j01, j10, j11, lb = blend_pair(F1, dF1, F2, dF2, u, delta, n1[i, 0] - n2[i, 0],
                                                            n1[i, 1] - n2[i, 1])
            else:
                r0, r1, j00, j01, j10, j11 = rho_jacobian(F1, dF1)
        except Exception:  # a ZeroDivisionError in a boundary's field
            r0 = r1 = j00 = j01 = j10 = j11 = _NAN
            if in_band:
                lb = smoothstep(u)[0]
        lam[i] = lb
        rho[i, 0] = r0
        rho[i, 1] = r1
        jac[i, 0, 0] = j00
        jac[i, 0, 1] = j01
        jac[i, 1, 0] = j10
        jac[i, 1, 1] = j11


@numba.njit(cache=True, nogil=True, error_model="numpy")
def junction_field_kernel(z, on, WT, GX, GY, center, rot, c, zeta_goal, q, goal, rho, jac):
    """junction.junction_blend's sum over the boundaries with w_k > 0, in boundary order (in place)."""
    m, nb = on.shape
    for i in range(m):
        r0 = r1 = j00 = j01 = j10 = j11 = 0.0
        try:
            for k in range(nb):
                if not on[i, k]:
                    continue
                F, dF = _boundary_field(z[i], k, center, rot, c, zeta_goal, q, goal)
                t0, t1, t00, t01, t10, t11 = junction_term(F, dF, WT[i, k], GX[i, k], GY[i, k])
                r0 += t0
                r1 += t1
                j00 += t00
                j01 += t01
                j10 += t10
                j11 += t11
        except Exception:  # a ZeroDivisionError in a boundary's field
            r0 = r1 = j00 = j01 = j10 = j11 = _NAN
        rho[i, 0] = r0
        rho[i, 1] = r1
        jac[i, 0, 0] = j00
        jac[i, 0, 1] = j01
        jac[i, 1, 0] = j10
        jac[i, 1, 1] = j11


@numba.njit(cache=True, nogil=True, error_model="numpy")
def junction_weights_kernel(D, NX, NY, delta, k2, on, WT, GX, GY, lam):
    """junction._junction_weights_numpy point by point: the normalised weights w_k/W, their gradients,
    and λ = w_{k₂}/W over every boundary (D, NX, NY: (m, nb) distances and normals; outputs in place).

    The same operations in the same order as the reference (bit-identical).
    """
    m, nb = D.shape
    for i in range(m):
        dmin = D[i, 0]
        for k in range(1, nb):
            if D[i, k] < dmin:
                dmin = D[i, k]
        for k in range(nb):  # raw w_k and its gradient into WT, GX, GY
            wk = 0.0
            gx = 0.0
            gy = 0.0
            dk = D[i, k]
            if dk < dmin + delta:
                wk = 1.0
                for j in range(nb):
                    if j != k:
                        wk, gx, gy = junction_factor(wk, gx, gy, D[i, j], dk, NX[i, j] - NX[i, k], NY[i, j] - NY[i, k],
                                                     delta)
            WT[i, k] = wk
            GX[i, k] = gx
            GY[i, k] = gy
        W = WT[i, 0]
        gwx = GX[i, 0]
        gwy = GY[i, 0]
        for k in range(1, nb):
            W += WT[i, k]
            gwx += GX[i, k]
            gwy += GY[i, k]
        lam[i] = WT[i, k2[i]] / W
        for k in range(nb):
            if WT[i, k] > 0.0:
                on[i, k] = True
                WT[i, k], GX[i, k], GY[i, k] = junction_weight(WT[i, k], GX[i, k], GY[i, k], W, gwx, gwy)
            else:
                on[i, k] = False
                WT[i, k] = 0.0
                GX[i, k] = 0.0
                GY[i, k] = 0.0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _before(a, b):
    """a sorts before b in numpy's order (NaN last)."""
    return a < b or (b != b and a == a)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def merge_walls_kernel(wall_d, K, wn, d1, d2, k1, k2, n1, n2, out_d, out_k, out_n):
    """junction._merge_walls_numpy point by point: the three closest of the two closest zones and the
    four walls, in a stable order (ties: the earlier candidate first); outputs (n, 3) in place."""
    cd = np.empty(6)
    ck = np.empty(6, np.intp)
    order = np.empty(6, np.intp)
    for i in range(wall_d.shape[0]):
        cd[0] = d1[i]
        cd[1] = d2[i]
        ck[0] = k1[i]
        ck[1] = k2[i]
        for w in range(4):
            cd[2 + w] = wall_d[i, w]
            ck[2 + w] = K + w
        for a in range(6):  # stable insertion sort of the candidate indices
            j = a
            while j > 0 and _before(cd[a], cd[order[j - 1]]):
                order[j] = order[j - 1]
                j -= 1
            order[j] = a
        for r in range(3):
            o = order[r]
            out_d[i, r] = cd[o]
            out_k[i, r] = ck[o]
            if o == 0:
                out_n[i, r, 0] = n1[i, 0]
                out_n[i, r, 1] = n1[i, 1]
            elif o == 1:
                out_n[i, r, 0] = n2[i, 0]
                out_n[i, r, 1] = n2[i, 1]
            else:
                out_n[i, r, 0] = wn[o - 2, 0]
                out_n[i, r, 1] = wn[o - 2, 1]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def third_ellipse_kernel(p, d2, ex1, ex2, delta, cx, cy, ea, eb, cos, sin, newton_stop, d3, k3, n3):
    """junction._third_ellipse_numpy point by point: the closest ellipse other than ex1/ex2 whose
    bound |p − o| − a is below d2 + δ and d3, if closer than d3 (d3, k3, n3 updated in place)."""
    K = cx.shape[0]
    for i in range(p.shape[0]):
        best = math.inf
        bk = -1
        bx = by = 0.0
        lim = d2[i] + delta
        for k in range(K):
            if k == ex1[i] or k == ex2[i]:
                continue
            dx = p[i, 0] - cx[k]
            dy = p[i, 1] - cy[k]
            lower = math.hypot(dx, dy) - ea[k]
            if lower >= d3[i] or not (lower < lim):
                continue
            c = cos[k]
            s = sin[k]
            lx = c * dx + s * dy
            ly = -s * dx + c * dy
            d, nx, ny = signed_distance_local(lx, ly, ea[k], eb[k], newton_stop)
            if bk < 0 or _before(d, best):
                best, bk, bx, by = d, k, nx, ny
        if bk >= 0 and best < d3[i]:
            d3[i] = best
            k3[i] = bk
            c = cos[bk]
            s = sin[bk]
            n3[i, 0] = c * bx - s * by
            n3[i, 1] = s * bx + c * by

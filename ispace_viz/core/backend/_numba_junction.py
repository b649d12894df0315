"""The numba code of the closest-zone blends (:mod:`ispace_viz.core.field.junction`), behind ``backend.kernels``.

Written element by element, without fastmath, like :mod:`ispace_viz.core.backend._numba_kernels`:
:func:`merge_walls_kernel`, :func:`third_ellipse_kernel` and :func:`junction_weights_kernel`
perform exactly the floating-point operations of their numpy references (bit-identical results);
the zone and wall fields in :func:`pair_blend_kernel` and :func:`junction_field_kernel` follow
Python's ``complex`` operations (as :func:`~ispace_viz.core.backend._numba_kernels.zone_derivatives_kernel`),
~1e-15 relative from numpy's complex loops.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ispace_viz.core.backend._numba_kernels import _cmul, _crecip, _signed_distance, _zone_element


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _boundary_element(xr, xi, k, center, rot, c, zeta_goal, q, goal):
    """F, F' of boundary k at one point: zone k < K (zones.py) or wall k − K (walls.wall_field: the goal's sink), in
    Python's complex operations."""
    K = center.shape[0]
    if k < K:
        fr, fi, dfr, dfi, _, _, _, _ = _zone_element(
            xr, xi, center[k].real, center[k].imag, rot[k].real, rot[k].imag, c[k],
            zeta_goal[k].real, zeta_goal[k].imag, q[k])
        return fr, fi, dfr, dfi
    ur, ui = _crecip(xr - goal.real, xi - goal.imag)
    ar, ai = _cmul(ur, ui, ur, ui)
    return -ur, -ui, ar, ai


@numba.njit(cache=True, nogil=True, error_model="numpy")
def pair_blend_kernel(z, d1, d2, k1, k2, n1, n2, delta, blend, center, rot, c, zeta_goal, q, goal,
                      rho, jac, lam, band):
    """junction._blend_closest_numpy point by point (before the junction points): ρ, J of zone k₁,
    blended with k₂'s across the boundary layer where d₁ − d₂ > −δ (``band``; outputs in place)."""
    for i in range(z.shape[0]):
        xr = z[i].real
        xi = z[i].imag
        fr, fi, dfr, dfi = _boundary_element(xr, xi, k1[i], center, rot, c, zeta_goal, q, goal)
        r0 = fr
        r1 = -fi
        j00 = dfr
        j01 = -dfi
        j11 = -dfr
        lam[i] = 0.0
        band[i] = False
        if blend:
            u = d1[i] - d2[i]
            u /= delta
            if u > -1.0:
                band[i] = True
                uc = u
                if uc > 1.0:
                    uc = 1.0
                lb = 0.5 + (3.0 * uc - uc * uc * uc) / 4.0
                dl = 0.75 * (1.0 - uc * uc) if abs(u) < 1.0 else 0.0
                dl /= delta
                gx = dl * (n1[i, 0] - n2[i, 0])
                gy = dl * (n1[i, 1] - n2[i, 1])
                fr, fi, dfr, dfi = _boundary_element(xr, xi, k2[i], center, rot, c, zeta_goal, q, goal)
                s0 = fr
                s1 = -fi
                om = 1.0 - lb
                e0 = s0 - r0
                e1 = s1 - r1
                b00 = om * j00 + lb * dfr
                b01 = om * j01 + lb * -dfi
                b10 = om * j01 + lb * -dfi
                b11 = om * j11 + lb * -dfr
                b00 += e0 * gx
                b01 += e0 * gy
                b10 += e1 * gx
                b11 += e1 * gy
                r0 = om * r0 + lb * s0
                r1 = om * r1 + lb * s1
                jac[i, 0, 0] = b00
                jac[i, 0, 1] = b01
                jac[i, 1, 0] = b10
                jac[i, 1, 1] = b11
                rho[i, 0] = r0
                rho[i, 1] = r1
                lam[i] = lb
                continue
        rho[i, 0] = r0
        rho[i, 1] = r1
        jac[i, 0, 0] = j00
        jac[i, 0, 1] = j01
        jac[i, 1, 0] = j01
        jac[i, 1, 1] = j11


@numba.njit(cache=True, nogil=True, error_model="numpy")
def junction_field_kernel(z, on, WT, GX, GY, center, rot, c, zeta_goal, q, goal, rho, jac):
    """junction.junction_blend's sum over the boundaries with w_k > 0, in boundary order (in place)."""
    m, nb = on.shape
    for i in range(m):
        r0 = r1 = j00 = j01 = j10 = j11 = 0.0
        for k in range(nb):
            if not on[i, k]:
                continue
            fr, fi, dfr, dfi = _boundary_element(z[i].real, z[i].imag, k, center, rot, c, zeta_goal, q, goal)
            a0 = fr
            a1 = -fi
            wt = WT[i, k]
            gx = GX[i, k]
            gy = GY[i, k]
            r0 += wt * a0
            r1 += wt * a1
            j00 += wt * dfr + a0 * gx
            j01 += wt * -dfi + a0 * gy
            j10 += wt * -dfi + a1 * gx
            j11 += wt * -dfr + a1 * gy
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
                    if j == k:
                        continue
                    u = (D[i, j] - dk) / delta
                    uc = u
                    if uc < -1.0:
                        uc = -1.0
                    elif uc > 1.0:
                        uc = 1.0
                    s = 0.5 + (3.0 * uc - uc * uc * uc) / 4.0
                    ds = 0.75 * (1.0 - uc * uc) if abs(u) < 1.0 else 0.0
                    c = wk * ds / delta
                    gx = gx * s + c * (NX[i, j] - NX[i, k])
                    gy = gy * s + c * (NY[i, j] - NY[i, k])
                    wk = wk * s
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
                wt = WT[i, k] / W
                GX[i, k] = (GX[i, k] - wt * gwx) / W
                GY[i, k] = (GY[i, k] - wt * gwy) / W
                WT[i, k] = wt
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
            d, nx, ny = _signed_distance(lx, ly, ea[k], eb[k], newton_stop)
            if bk < 0 or _before(d, best):
                best, bk, bx, by = d, k, nx, ny
        if bk >= 0 and best < d3[i]:
            d3[i] = best
            k3[i] = bk
            c = cos[bk]
            s = sin[bk]
            n3[i, 0] = c * bx - s * by
            n3[i, 1] = s * bx + c * by

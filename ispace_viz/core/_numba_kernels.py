"""The numba code behind :mod:`ispace_viz.core.kernels` (imported only when it is used).

Written element by element, without fastmath (no reassociation, no fused multiply-add):
:func:`two_closest_kernel`, :func:`merge_walls_kernel`, :func:`third_ellipse_kernel` and
:func:`junction_weights_kernel` perform exactly the floating-point operations of their numpy
references (bit-identical results); the zone and wall fields (:func:`zone_derivatives_kernel`,
:func:`pair_blend_kernel`, :func:`junction_field_kernel`) perform, on (real, imaginary) pairs, the
operations of Python's ``complex`` and ``cmath`` (the scalar fast path, bit-identical), which
numpy's complex loops do not (SIMD products, the C library's square root): ~1e-15 relative apart.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_ITERATIONS = 40  # eberly._closest_local's cap (its stopping rule NEWTON_STOP is passed in)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _closest_local(x0, y0, a, b, newton_stop):
    """eberly._closest_local for one element (x0, y0 ≥ 0)."""
    ax = a * x0
    by = b * y0
    a2 = a * a
    b2 = b * b
    t = math.sqrt(ax * ax + by * by)
    t -= a2
    lo = by - b2
    if lo > t:
        t = lo
    if by < 1e-300:
        by = 1e-300
    da = t + a2
    for _ in range(_ITERATIONS):
        db = t + b2
        if by > db:
            db = by
        ra = ax / da
        ra *= ra
        rb = by / db
        rb *= rb
        s1 = ra + rb
        ra /= da
        rb /= db
        ra += rb
        step = math.sqrt(s1)
        step -= 1.0
        step *= s1
        if step < 0.0:
            step = 0.0
        step /= ra
        t += step
        da = t + a2
        if not (da * newton_stop < step):
            break
    tb = t + b2
    xc = a2 * x0
    xc /= t + a2
    if a < xc:
        xc = a
    if tb > 1e-7 * b2:
        yc = b2 * y0
        yc /= tb
        if b < yc:
            yc = b
    else:
        r = xc / a
        v = 1.0 - r * r
        yc = b * math.sqrt(v if v > 0.0 else 0.0)
        if x0 == 0.0 and y0 == 0.0:
            xc = 0.0
            yc = b
    return xc, yc


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _signed_distance(lx, ly, a, b, newton_stop):
    """eberly._signed_distance_parts for one element: (d, nx, ny) in the ellipse frame."""
    x0 = abs(lx)
    y0 = abs(ly)
    xc, yc = _closest_local(x0, y0, a, b, newton_stop)
    qa = x0 / a
    qa *= qa
    qb = y0 / b
    qb *= qb
    qa += qb
    qa -= 1.0
    ex = x0 - xc
    ey = y0 - yc
    ex *= ex
    ey *= ey
    ex += ey
    d = math.copysign(math.sqrt(ex), qa)
    nx = xc / (a * a)
    ny = yc / (b * b)
    norm = nx * nx
    norm += ny * ny
    norm = math.sqrt(norm)
    if not norm > 0.0:
        norm = 1.0
    nx /= norm
    ny /= norm
    nx = math.copysign(nx, lx)
    ny = math.copysign(ny, ly)
    if ly == 0.0:
        ny = abs(ny)
    return d, nx, ny


@numba.njit(cache=True, nogil=True, error_model="numpy")
def signed_distance_kernel(lx, ly, a, b, newton_stop, d, nx, ny):
    """eberly._signed_distance_parts over 1-D arrays of one length (outputs in place)."""
    for i in range(lx.shape[0]):
        d[i], nx[i], ny[i] = _signed_distance(lx[i], ly[i], a[i], b[i], newton_stop)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def two_closest_kernel(p, cx, cy, ea, eb, cos, sin, newton_stop, d1, d2, k1, k2, n1, n2):
    """eberly.two_closest, point by point (outputs written in place)."""
    n = p.shape[0]
    K = cx.shape[0]
    inf = math.inf
    for i in range(n):
        px = p[i, 0]
        py = p[i, 1]
        m2 = inf
        if K > 2:  # the pruning bound r − a ≤ d ≤ r − b, as in the reference
            m1 = inf
            for k in range(K):
                dx = px - cx[k]
                dy = py - cy[k]
                r = dx * dx
                r += dy * dy
                up = math.sqrt(r) - eb[k]
                if k == 0:
                    m1 = up
                else:
                    hi = m1 if m1 > up else up
                    if hi < m2:
                        m2 = hi
                    if up < m1:
                        m1 = up
            m2 += 1e-9
        b1 = inf
        b2 = inf
        j1 = -1
        j2 = -1
        x1 = y1 = x2 = y2 = 0.0
        for k in range(K):
            dx = px - cx[k]
            dy = py - cy[k]
            if K > 2:
                r = dx * dx
                r += dy * dy
                r = math.sqrt(r)
                if not (r - ea[k] <= m2):
                    continue
            c = cos[k]
            s = sin[k]
            lx = c * dx + s * dy
            ly = c * dy - s * dx
            d, nx, ny = _signed_distance(lx, ly, ea[k], eb[k], newton_stop)
            if d < b1 or j1 < 0:
                b2, j2, x2, y2 = b1, j1, x1, y1
                b1, j1, x1, y1 = d, k, nx, ny
            elif d < b2 or j2 < 0:
                b2, j2, x2, y2 = d, k, nx, ny
        d1[i] = b1
        k1[i] = j1
        n1[i, 0] = cos[j1] * x1 - sin[j1] * y1
        n1[i, 1] = sin[j1] * x1 + cos[j1] * y1
        if K == 1:
            d2[i] = inf
            k2[i] = -1
            n2[i, 0] = 0.0
            n2[i, 1] = 0.0
        else:
            d2[i] = b2
            k2[i] = j2
            n2[i, 0] = cos[j2] * x2 - sin[j2] * y2
            n2[i, 1] = sin[j2] * x2 + cos[j2] * y2


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cmul(ar, ai, br, bi):
    """a·b as ``complex.__mul__`` computes it."""
    return ar * br - ai * bi, ar * bi + ai * br


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _crecip(vr, vi):
    """1.0 / v as ``complex.__truediv__`` computes it (Smith's division)."""
    if abs(vr) >= abs(vi):
        ratio = vi / vr
        denom = vr + vi * ratio
        return 1.0 / denom, -(ratio / denom)
    ratio = vr / vi
    denom = vi + vr * ratio
    return ratio / denom, -(1.0 / denom)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _csqrt(xr, xi):
    """``cmath.sqrt`` for finite x ≠ 0 (its main branch)."""
    ax = abs(xr) / 8.0
    s = 2.0 * math.sqrt(ax + math.hypot(ax, abs(xi) / 8.0))
    d = abs(xi) / (2.0 * s)
    if xr >= 0.0:
        return s, math.copysign(d, xi)
    return d, math.copysign(s, xi)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _zone_element(xr, xi, cr, cim, rr, ri, ci, gr, gi, qi):
    """field._zone_derivatives for one point and zone, in Python's complex operations and their order:
    (F, F', ζ, ζ − ζ_g) as (real, imaginary) pairs."""
    wr, wi = _cmul(rr, ri, xr - cr, xi - cim)
    ar, ai = _csqrt(wr - ci, wi - 0.0)
    br, bi = _csqrt(wr + ci, wi + 0.0)
    sr, si = _cmul(ar, ai, br, bi)
    zr = 0.5 * (wr + sr)
    zi = 0.5 * (wi + si)
    isr, isi = _crecip(sr, si)
    tr, ti = _cmul(rr, ri, zr, zi)
    zzr, zzi = _cmul(tr, ti, isr, isi)
    kr, ki = _cmul(rr, ri, rr, ri)
    kr = -kr * ci * ci
    ki = -ki * ci * ci
    pr, pi = _cmul(0.5 * isr, 0.5 * isi, isr, isi)
    pr, pi = _cmul(pr, pi, isr, isi)
    z2r, z2i = _cmul(kr, ki, pr, pi)
    ur = zr - gr
    ui = zi - gi
    iur, iui = _crecip(ur, ui)
    izr, izi = _crecip(zr, zi)
    qzr = qi * izr
    qzi = qi * izi
    hr = iur - qzr
    hi = iui - qzi
    ar, ai = _cmul(qzr, qzi, izr, izi)
    br, bi = _cmul(iur, iui, iur, iui)
    dhr = ar - br
    dhi = ai - bi
    fr, fi = _cmul(-zzr, -zzi, hr, hi)
    ar, ai = _cmul(z2r, z2i, hr, hi)
    br, bi = _cmul(zzr, zzi, zzr, zzi)
    br, bi = _cmul(br, bi, dhr, dhi)
    return fr, fi, -(ar + br), -(ai + bi), zr, zi, ur, ui


@numba.njit(cache=True, nogil=True, error_model="numpy")
def zone_derivatives_kernel(z, center, rot, c, zeta_goal, q, F, dF, zeta_out, u_out):
    """field._zone_derivatives element by element, in Python's complex operations and their order."""
    for i in range(z.shape[0]):
        fr, fi, dfr, dfi, zr, zi, ur, ui = _zone_element(
            z[i].real, z[i].imag, center[i].real, center[i].imag, rot[i].real, rot[i].imag, c[i],
            zeta_goal[i].real, zeta_goal[i].imag, q[i])
        F[i] = complex(fr, fi)
        dF[i] = complex(dfr, dfi)
        zeta_out[i] = complex(zr, zi)
        u_out[i] = complex(ur, ui)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _boundary_element(xr, xi, k, center, rot, c, zeta_goal, q, goal, image):
    """F, F' of boundary k at one point: zone k < K (zones.py) or wall k − K (walls.wall_field), in
    Python's complex operations."""
    K = center.shape[0]
    if k < K:
        fr, fi, dfr, dfi, _, _, _, _ = _zone_element(
            xr, xi, center[k].real, center[k].imag, rot[k].real, rot[k].imag, c[k],
            zeta_goal[k].real, zeta_goal[k].imag, q[k])
        return fr, fi, dfr, dfi
    g = image[k - K]
    ur, ui = _crecip(xr - goal.real, xi - goal.imag)
    vr, vi = _crecip(xr - g.real, xi - g.imag)
    ar, ai = _cmul(ur, ui, ur, ui)
    br, bi = _cmul(vr, vi, vr, vi)
    return -(ur + vr), -(ui + vi), ar + br, ai + bi


@numba.njit(cache=True, nogil=True, error_model="numpy")
def pair_blend_kernel(z, d1, d2, k1, k2, n1, n2, delta, blend, center, rot, c, zeta_goal, q, goal, image,
                      rho, jac, lam, band):
    """junction._blend_closest_numpy point by point (before the junction points): ρ, J of zone k₁,
    blended with k₂'s across the boundary layer where d₁ − d₂ > −δ (``band``; outputs in place)."""
    for i in range(z.shape[0]):
        xr = z[i].real
        xi = z[i].imag
        fr, fi, dfr, dfi = _boundary_element(xr, xi, k1[i], center, rot, c, zeta_goal, q, goal, image)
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
                fr, fi, dfr, dfi = _boundary_element(xr, xi, k2[i], center, rot, c, zeta_goal, q, goal, image)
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
def junction_field_kernel(z, on, WT, GX, GY, center, rot, c, zeta_goal, q, goal, image, rho, jac):
    """junction.junction_blend's sum over the boundaries with w_k > 0, in boundary order (in place)."""
    m, nb = on.shape
    for i in range(m):
        r0 = r1 = j00 = j01 = j10 = j11 = 0.0
        for k in range(nb):
            if not on[i, k]:
                continue
            fr, fi, dfr, dfi = _boundary_element(z[i].real, z[i].imag, k, center, rot, c, zeta_goal, q, goal, image)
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

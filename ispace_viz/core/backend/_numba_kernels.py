"""The numba code behind :mod:`ispace_viz.core.backend.kernels` (imported only when it is used).

Written element by element, without fastmath (no reassociation, no fused multiply-add):
:func:`two_closest_kernel` performs exactly the floating-point operations of the numpy reference
(bit-identical results); :func:`zone_derivatives_kernel` performs, on (real, imaginary) pairs, the
operations of Python's ``complex`` and ``cmath`` (the scalar fast path, bit-identical), which
numpy's complex loops do not (SIMD products, the C library's square root): ~1e-15 relative apart.
The blends' kernels are in :mod:`ispace_viz.core.backend._numba_junction`.
"""

from __future__ import annotations

import math

import numba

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

"""The numba code behind :mod:`ispace_viz.core.backend.kernels` (imported only when it is used).

The kernels here are loops over arrays; the arithmetic at each point is the element functions of
:mod:`ispace_viz.core.scalar.elements` — the functions the scalar twins call — compiled by numba
(:mod:`ispace_viz.core.backend._numba_elements`; ``error_model="numpy"``, no fastmath: no
reassociation, no fused multiply-add). So
:func:`two_closest_kernel` and :func:`signed_distance_kernel` perform the floating-point operations
of the numpy reference (bit-identical results), and :func:`zone_derivatives_kernel` those of Python's
``complex`` and ``cmath`` (the scalar twin's, bit-identical), which numpy's complex loops do not
(SIMD products, the C library's square root): ~1e-15 relative apart. The blends' kernels are in
:mod:`ispace_viz.core.backend._numba_junction`.

numba's cache (``cache=True``) is keyed to each kernel's own file: a change to the element functions
alone does not invalidate the cached kernels (numba issue 1833). After editing elements.py, delete
the ``*.nbi``/``*.nbc`` files in this package's ``__pycache__``; the equivalence tests
(tests/core/test_elements.py) run on a fresh cache in CI.
"""

from __future__ import annotations

import math

import numba

from ispace_viz.core.backend import _numba_elements  # noqa: F401 - registers the element functions with numba
from ispace_viz.core.scalar.elements import signed_distance_local, zone_field

_NAN_C = complex(math.nan, math.nan)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def signed_distance_kernel(lx, ly, a, b, newton_stop, d, nx, ny):
    """eberly._signed_distance_parts over 1-D arrays of one length (outputs in place)."""
    for i in range(lx.shape[0]):
        d[i], nx[i], ny[i] = signed_distance_local(lx[i], ly[i], a[i], b[i], newton_stop)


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
            d, nx, ny = signed_distance_local(lx, ly, ea[k], eb[k], newton_stop)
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
def zone_derivatives_kernel(z, center, rot, c, zeta_goal, q, F, dF, zeta_out, u_out):
    """field._zone_derivatives element by element (elements.zone_field: Python's complex operations)."""
    for i in range(z.shape[0]):
        try:
            F[i], dF[i], zeta_out[i], u_out[i] = zone_field(z[i], center[i], rot[i], c[i], zeta_goal[i], q[i])
        except Exception:  # the ZeroDivisionError of a focal point, a circle's centre, the goal's image
            F[i] = dF[i] = zeta_out[i] = u_out[i] = _NAN_C

"""Eberly's signed distance to ellipses, vectorized (docs/maths.md §Several zones), and the two-closest-zone search.

In the ellipse's own frame the closest boundary point of p = (x₀, y₀) is
(a²x₀/(t+a²), b²y₀/(t+b²)) where t is the root of

    f(t) = (a x₀/(t+a²))² + (b y₀/(t+b²))² − 1 = 0      on t > −b²

f is decreasing there with the root's sign change from + to −. Newton runs on
H(t) = (f(t) + 1)^(−1/2) − 1, which has the same root, is increasing and concave (a power mean
with exponent −2 of affine functions of t), and is exactly linear when one term vanishes: started
left of the root it climbs to it monotonically, in a few vectorized steps rather than a per-point
loop. :mod:`ispace_viz.core.geometry.ellipse` re-exports everything public here.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ispace_viz.core.backend import kernels
from ispace_viz.core.scalar.elements import NEWTON_STOP as _NEWTON_STOP

Array = np.ndarray


class EllipseColumns(Protocol):
    """K ellipses as columns (K,) — what :func:`two_closest` reads; ``geometry.EllipseArrays`` is one.

    A protocol rather than an import: geometry builds on this module, not the other way round.
    """

    cx: Array
    cy: Array
    a: Array
    b: Array
    cos: Array
    sin: Array

    def __len__(self) -> int: ...

#: Newton's stopping rule (:data:`ispace_viz.core.scalar.elements.NEWTON_STOP`, the one constant).
NEWTON_STOP = _NEWTON_STOP


def _closest_local(x0: Array, y0: Array, a: Array, b: Array, iterations: int = 40) -> tuple[Array, Array]:
    """Closest boundary point in the first quadrant for |x0|, |y0| (broadcasting arrays).

    Each element runs its own Newton iteration and stops right after a step below
    NEWTON_STOP·(t + a²), so an element's result never depends on the other elements (the
    scalar fast path, :func:`ispace_viz.core.scalar.step.closest_local_scalar`, is the same iteration).
    The arrays are compacted once most elements have converged (typically after 3–4 steps).
    Written with in-place ufuncs and without ``np.where``/``np.hypot`` (both are slow on large
    arrays): this loop is the hot path of every field evaluation.
    """
    x0, y0, a, b = np.broadcast_arrays(np.asarray(x0, dtype=float), np.asarray(y0, dtype=float),
                                       np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    shape = x0.shape
    ax = np.multiply(a, x0).ravel()
    by = np.multiply(b, y0).ravel()
    a2 = np.multiply(a, a).ravel()
    b2 = np.multiply(b, b).ravel()
    # f(t_lo) ≥ 0: both bounds lie left of the root (the term in y alone is 1 at by − b²;
    # |(ax, by)| − a² ≥ ax − a² bounds the root from below since t + a² ≥ t + b²). The root may
    # lie below −b² only when y0 = 0 inside the evolute; then Newton stays at t_lo and the sqrt
    # branch below takes over.
    t = np.sqrt(ax * ax + by * by)
    t -= a2
    np.maximum(t, by - b2, out=t)
    # by ≥ 1e-300 keeps every quotient finite (at the centre rb = 1 and the step is 0); only the
    # iteration sees it, the closest point below uses y0 itself.
    np.maximum(by, 1e-300, out=by)
    idx: Array | None = None  # positions of the compacted elements in t (None: all)
    T, A, B, A2, B2 = t, ax, by, a2, b2
    live: Array | None = None  # None: every element of T is still iterating
    # One workspace reused by every iteration (fresh large temporaries cost page faults).
    work = np.empty((5, T.size))
    da = np.add(T, A2, out=work[0])
    # The exact centre of a circle (a = b, x0 = y0 = 0) has da = 0: its NaN stops at once and is
    # replaced below; the errstate only silences that case.
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(iterations):
            m = T.size
            db, ra, rb, step = (w[:m] for w in work[1:])
            # T ≥ by − b² in exact arithmetic; rounding can put T + b² below by (y0 ≈ 1e-17 inside the
            # evolute), which would overflow rb and turn the step into NaN.
            np.add(T, B2, out=db)
            np.maximum(db, B, out=db)
            np.divide(A, da, out=ra)
            ra *= ra
            np.divide(B, db, out=rb)
            rb *= rb
            s1 = ra + rb  # f + 1
            ra /= da
            rb /= db
            ra += rb  # = −f'(t)/2 > 0
            # Newton on H: step = −H/H' = (f + 1)(√(f + 1) − 1) / (−f'/2), taken only where f > 0.
            np.sqrt(s1, out=step)
            step -= 1.0
            step *= s1
            np.maximum(step, 0.0, out=step)
            step /= ra
            if live is not None:
                step *= live
            T += step
            np.add(T, A2, out=da)  # t + a² > 0: the next iteration's da and the stopping scale
            s1 = np.multiply(da, NEWTON_STOP, out=s1)
            more = s1 < step
            n_live = int(np.count_nonzero(more))
            if n_live == 0:
                break
            if n_live < 0.3 * m:  # compaction costs about two iterations of the full arrays
                if idx is None:
                    idx = np.flatnonzero(more)
                else:
                    t[idx] = T
                    idx = idx[more]
                T, A, B, A2, B2, da = T[more], A[more], B[more], A2[more], B2[more], da[more]
                live = None
            else:
                live = more
    if idx is not None:
        t[idx] = T
    t = t.reshape(shape)
    a2, b2 = a2.reshape(shape), b2.reshape(shape)
    tb = t + b2
    well = tb > 1e-7 * b2
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a2 * x0
        xc /= t + a2
        np.minimum(xc, a, out=xc)
        yc = b2 * y0
        yc /= tb
        np.minimum(yc, b, out=yc)
    if not well.all():
        r = xc / a
        yc = np.where(well, yc, b * np.sqrt(np.maximum(0.0, 1.0 - r * r)))
        centre = (x0 == 0) & (y0 == 0)
        if centre.any():  # the nearest boundary points of a centre are (0, ±b): take +b
            xc = np.where(centre, 0.0, xc)
            yc = np.where(centre, b, yc)
    return xc, yc


def _signed_distance_parts(lx: Array, ly: Array, a: Array, b: Array) -> tuple[Array, Array, Array]:
    """Signed distance and the local outward normal's (x, y) for local coordinates lx, ly.

    Large inputs go to the compiled twin (bit-identical, :mod:`ispace_viz.core.backend.kernels`).
    """
    shape = np.broadcast_shapes(np.shape(lx), np.shape(ly), np.shape(a), np.shape(b))
    if kernels.use_for(shape[0] if shape else 1):  # points: (N,) or (N, K) point × zone pairs
        return kernels.signed_distance_parts(lx, ly, a, b, NEWTON_STOP)
    return _signed_distance_parts_numpy(lx, ly, a, b)


def _signed_distance_parts_numpy(lx: Array, ly: Array, a: Array, b: Array) -> tuple[Array, Array, Array]:
    """:func:`_signed_distance_parts` in numpy (the reference of the compiled twin)."""
    x0, y0 = np.abs(lx), np.abs(ly)
    xc, yc = _closest_local(x0, y0, a, b)
    qa = x0 / a
    qa *= qa
    qb = y0 / b
    qb *= qb
    qa += qb
    qa -= 1.0  # < 0 strictly inside
    ex = x0 - xc
    ey = y0 - yc
    ex *= ex
    ey *= ey
    ex += ey
    d = np.sqrt(ex)
    np.copysign(d, qa, out=d)
    nx = xc / (a * a)
    ny = yc / (b * b)
    norm = nx * nx
    norm += ny * ny
    np.sqrt(norm, out=norm)
    norm[~(norm > 0)] = 1.0
    nx /= norm
    ny /= norm
    # Mirror back into the point's quadrant. On the major axis inside the evolute the closest
    # point has yc > 0 with ly = ±0: take the +y one there (as for any ly ≥ 0).
    np.copysign(nx, lx, out=nx)
    np.copysign(ny, ly, out=ny)
    on_axis = ly == 0
    if on_axis.any():
        ny[on_axis] = np.abs(ny[on_axis])
    return d, nx, ny


def signed_distance_local(local: Array, a: Array, b: Array) -> tuple[Array, Array]:
    """Signed distance (negative inside) and unit outward normal, in the ellipse frame.

    Args:
        local: (..., 2) points in the ellipse frame.
        a, b: semi-axes (a ≥ b), broadcastable against local[..., 0].

    Returns:
        (d, n): d of shape (...), n of shape (..., 2), n the outward normal at the closest
        boundary point (so ∇d = n wherever d is differentiable).
    """
    d, nx, ny = _signed_distance_parts(local[..., 0], local[..., 1], a, b)
    return d, np.stack([nx, ny], axis=-1)


def two_closest(points: Array, ells: EllipseColumns) -> tuple[Array, Array, Array, Array, Array, Array]:
    """The two closest of K ≥ 1 ellipses to each of N points (the closest-zone switch, docs/maths.md §Several zones).

    Same distances as :func:`signed_distances`, but Eberly's iteration runs only for the zones
    that can be among the two closest: with r = |p − o| in the zone frame, every zone satisfies
    r − a ≤ d ≤ r − b, so a zone whose lower bound exceeds the second smallest upper bound is
    skipped. Ties go to the lower index.

    Returns:
        (d1, d2, k1, k2, n1, n2): signed distances (N,) to the closest and second closest zone
        (d2 = +inf, k2 = −1 when K = 1), their indices (N,), and the world outward normals
        (N, 2) at their closest boundary points (n2 = 0 when K = 1).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if kernels.use_for(p.shape[0]):  # the compiled twin (bit-identical, tested): large inputs only
        return kernels.two_closest(p, ells.cx, ells.cy, ells.a, ells.b, ells.cos, ells.sin, NEWTON_STOP)
    return two_closest_numpy(p, ells)


def two_closest_numpy(points: Array, ells: EllipseColumns) -> tuple[Array, Array, Array, Array, Array, Array]:
    """:func:`two_closest` in numpy (the reference of the compiled kernel)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    n, K = p.shape[0], len(ells)
    dx = p[:, 0:1] - ells.cx
    dy = p[:, 1:2] - ells.cy
    if K > 2:
        r = dx * dx
        r += dy * dy  # r² is the same in the zone's frame: no rotation needed to prune
        np.sqrt(r, out=r)
        up = r - ells.b
        m1 = up[:, 0].copy()
        m2 = np.full(n, np.inf)
        for k in range(1, K):
            c = up[:, k]
            np.minimum(m2, np.maximum(m1, c), out=m2)
            np.minimum(m1, c, out=m1)
        r -= ells.a
        m2 += 1e-9  # rounding margin: never skip a zone that could tie
        flat = np.flatnonzero(r <= m2[:, None])
    else:
        flat = np.arange(n * K)
    kk = flat % K
    cos, sin = ells.cos[kk], ells.sin[kk]
    dxc, dyc = dx.ravel()[flat], dy.ravel()[flat]
    lx = cos * dxc + sin * dyc
    ly = cos * dyc - sin * dxc
    dc, nxc, nyc = _signed_distance_parts(lx, ly, ells.a[kk], ells.b[kk])
    d = np.full(n * K, np.inf)
    d[flat] = dc
    pos = np.empty(n * K, dtype=np.intp)
    pos[flat] = np.arange(flat.size)
    d = d.reshape(n, K)
    rows = np.arange(n)
    k1 = d.argmin(axis=1)
    d1 = d[rows, k1]

    def world_normal(k: Array, i: Array) -> Array:
        cos, sin = ells.cos[k], ells.sin[k]
        nx, ny = nxc[i], nyc[i]
        return np.stack([cos * nx - sin * ny, sin * nx + cos * ny], -1)

    n1 = world_normal(k1, pos[rows * K + k1])
    if K == 1:
        return d1, np.full(n, np.inf), k1, np.full(n, -1), n1, np.zeros((n, 2))
    d[rows, k1] = np.inf
    k2 = d.argmin(axis=1)
    d2 = d[rows, k2]
    n2 = world_normal(k2, pos[rows * K + k2])
    return d1, d2, k1, k2, n1, n2


def two_closest_of(d: Array, normals: Array) -> tuple[Array, Array, Array, Array, Array, Array]:
    """:func:`two_closest` from precomputed ``signed_distances`` (d (N, K), normals (N, K, 2))."""
    d = np.asarray(d, dtype=float)
    n, K = d.shape
    rows = np.arange(n)
    k1 = d.argmin(axis=1)
    d1, n1 = d[rows, k1], normals[rows, k1]
    if K == 1:
        return d1, np.full(n, np.inf), k1, np.full(n, -1), n1, np.zeros((n, 2))
    rest = d.copy()
    rest[rows, k1] = np.inf
    k2 = rest.argmin(axis=1)
    return d1, d[rows, k2], k1, k2, n1, normals[rows, k2]

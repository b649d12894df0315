"""Scalar twins of the steering guards (docs/maths.md §From every start) for the one live robot, on Python floats.

Each function mirrors one of :mod:`ispace_viz.core.control.guard`, formula for formula (with
:func:`ispace_viz.core.control.guard.escape_frame` inlined into the escape), and is tested against it in
tests/core/test_fast.py. The field constants (goal, saddles) come from
:class:`ispace_viz.core.scalar.step.ScalarField`; the sample is its ``ScalarSample``.
"""

from __future__ import annotations

import cmath
import math

_HALF_PI = 0.5 * math.pi


def barrier_steering_scalar(theta: float, d: float, nx: float, ny: float, phi: float, v: float, rate: float,
                            d2: float = math.inf, n2x: float = 0.0, n2y: float = 0.0) -> float:
    """Twin of :func:`ispace_viz.core.control.guard.barrier_steering` for one robot and its two closest boundaries."""
    ex, ey = math.cos(phi), math.sin(phi)
    approach = -v * (nx * ex + ny * ey)
    allowed = rate * max(d, 0.0)
    cmax = allowed / approach if approach > 0 else math.inf
    approach2 = -v * (n2x * ex + n2y * ey)
    allowed2 = rate * max(d2, 0.0)
    cmax2 = allowed2 / approach2 if approach2 > 0 else math.inf
    if cmax2 < cmax:
        cmax, nx, ny = cmax2, n2x, n2y
    if not math.cos(theta) > cmax:
        return theta
    away = 1.0 if ny * ex - nx * ey >= 0 else -1.0
    return away * math.acos(min(max(cmax, 0.0), 1.0))


def verify_step_scalar(sf, theta: float, x: float, y: float, phi: float, v: float, h: float, rate: float,
                       d1: float, n1x: float, n1y: float, arc) -> float:
    """Twin of :func:`ispace_viz.core.control.guard.verify_step` for one robot (``sf`` a ScalarField; ``arc(θ)``
    the end point (x, y) of the step with steering θ: the exact arc of ``fast.tricycle_step_scalar``)."""
    reach = abs(v) * h
    if not d1 < reach:
        return theta
    x1, y1 = arc(theta)
    keep = 1.0 - rate * h
    for d0, d_end in zip(sf.boundary_distances(x, y), sf.boundary_distances(x1, y1), strict=True):
        if d0 < reach and d_end < keep * d0:
            ex, ey = math.cos(phi), math.sin(phi)
            return (1.0 if n1y * ex - n1x * ey >= 0 else -1.0) * _HALF_PI
    return theta


def saddle_escape_scalar(sf, s, px: float, py: float, ratio: float) -> tuple[float, ...]:
    """Twin of :func:`ispace_viz.core.control.guard.saddle_escape` with ``escape_frame``, for one point.

    Returns (ρ_x, ρ_y, J00, J01, J10, J11) of the guarded direction field ρ_des.
    """
    rx, ry = s.rho_x, s.rho_y
    j00, j01, j10, j11 = s.j00, s.j01, s.j10, s.j11
    dx, dy = px - sf.goal.real, py - sf.goal.imag
    rg = math.hypot(dx, dy)
    mag = math.hypot(rx, ry)
    ua = 1.0 - 2.0 * (mag * rg) / ratio
    if not (ua > -1.0 and rg > 0):
        return rx, ry, j00, j01, j10, j11
    uc = min(max(ua, -1.0), 1.0)
    mu = 0.5 + (3.0 * uc - uc * uc * uc) / 4.0
    dmu = 0.75 * (1.0 - uc * uc) if abs(ua) < 1.0 else 0.0
    lam = s.lam
    om = 1.0 - lam
    nbx, nby = om * s.n1x + lam * s.n2x, om * s.n1y + lam * s.n2y
    c1, c2 = complex(s.n1x, s.n1y), complex(s.n2x, s.n2y)
    axis = cmath.sqrt(-(om * c1 * c1 + lam * c2 * c2))
    alen = abs(axis)
    if alen > 1e-12:
        axis = axis / alen
    tx, ty = axis.real, axis.imag
    K = len(sf.zones)
    is1 = 0 <= s.k1 < K
    is2 = 0 <= s.k2 < K
    kz = s.k1 if is1 else (s.k2 if is2 else 0)
    refx, refy = sf.saddles[kz] if K else (0.0, 0.0)
    tau = om * is1 + lam * is2
    side = 1.0 if (px - refx) * tx + (py - refy) * ty >= 0 else -1.0
    nrm = math.sqrt(1.0 + tau * tau)
    ux, uy = (nbx + tau * side * tx) / nrm, (nby + tau * side * ty) / nrm
    inv = 1.0 / rg
    c = mu * inv
    m = mag if mag > 0 else math.inf
    gmx = (j00 * rx + j10 * ry) / m
    gmy = (j01 * rx + j11 * ry) / m
    grx = rg * gmx + mag * inv * dx
    gry = rg * gmy + mag * inv * dy
    k = dmu * (-2.0 / ratio) * inv
    k3 = mu * inv * inv * inv
    gcx = k * grx - k3 * dx
    gcy = k * gry - k3 * dy
    return (rx + c * ux, ry + c * uy, j00 + ux * gcx, j01 + ux * gcy, j10 + uy * gcx, j11 + uy * gcy)

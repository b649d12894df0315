"""Scalar twins of the steering guards (docs/maths.md §From every start) for one robot, on Python floats.

Each function mirrors one of :mod:`ispace_viz.core.control.guard`, formula for formula (with
:func:`ispace_viz.core.control.guard.escape_frame` inlined into the escape), and is tested against it in
tests/core/test_fast.py. The field's tables (zones, walls, saddles) are those of
:class:`~ispace_viz.core.scalar.field.ScalarField`, flat (zone k's i-th value at ``table[m·k + i]``;
tuples in Python, 1-D arrays in the compiled step).
"""

from __future__ import annotations

import cmath
import math

from ispace_viz.core.scalar.field import PRUNE_MARGIN_M, boundary_distance
from ispace_viz.core.scalar.robot import arc_step, hypot_c

_HALF_PI = 0.5 * math.pi


def barrier_steering_scalar(theta: float, d: float, nx: float, ny: float, ex: float, ey: float, v: float,
                            rate: float, d2: float = math.inf, n2x: float = 0.0, n2y: float = 0.0) -> float:
    """Twin of :func:`ispace_viz.core.control.guard.barrier_steering` for one robot and its two closest boundaries
    (d2 = +inf, n₂ = 0: a second boundary that asks nothing); (ex, ey) = (cos φ, sin φ) of the heading."""
    approach = -v * (nx * ex + ny * ey)
    allowed = rate * max(d, 0.0)
    cmax = allowed / approach if approach > 0 else math.inf
    approach2 = -v * (n2x * ex + n2y * ey)
    allowed2 = rate * max(d2, 0.0)
    cmax2 = allowed2 / approach2 if approach2 > 0 else math.inf
    if cmax2 < cmax:
        cmax, nx, ny = cmax2, n2x, n2y
    if cmax >= 1.0 or not math.cos(theta) > cmax:  # cos θ ≤ 1: no bound below 1, no cos to compute
        return theta
    away = 1.0 if ny * ex - nx * ey >= 0 else -1.0
    return away * math.acos(min(max(cmax, 0.0), 1.0))


def verify_step_scalar(theta: float, x: float, y: float, phi: float, ex: float, ey: float, v: float, wheelbase: float,
                       h: float, rate: float, d1: float, n1x: float, n1y: float, zones, walls) -> float:
    """Twin of :func:`ispace_viz.core.control.guard.verify_step` for one robot: the exact arc of
    (v, θ) over h (:func:`~ispace_viz.core.scalar.robot.arc_step`) checked against every boundary within reach
    ((ex, ey) = (cos φ, sin φ)).

    A zone whose bound |p − o| − a is already beyond the reach |v|h (with the rounding allowance
    ``PRUNE_MARGIN_M``) cannot be within it (d ≥ |p − o| − a), so its distance is not computed (the
    same result).
    """
    reach = abs(v) * h
    if not d1 < reach:
        return theta
    x1, y1, _, _, _ = arc_step(x, y, phi, ex, ey, v, theta, wheelbase, h)
    keep = 1.0 - rate * h
    K = len(zones) // 6
    for k in range(K + len(walls) // 3):
        if k < K:
            dx, dy = x - zones[6 * k], y - zones[6 * k + 1]
            if not math.sqrt(dx * dx + dy * dy) - zones[6 * k + 2] < reach + PRUNE_MARGIN_M:
                continue
        d0 = boundary_distance(k, x, y, zones, walls)
        if d0 < reach and boundary_distance(k, x1, y1, zones, walls) < keep * d0:
            return (1.0 if n1y * ex - n1x * ey >= 0 else -1.0) * _HALF_PI
    return theta


def saddle_escape_scalar(px: float, py: float, goal: complex, rx: float, ry: float, j00: float, j01: float,
                         j10: float, j11: float, lam: float, n1x: float, n1y: float, n2x: float, n2y: float,
                         k1: int, k2: int, saddles, ratio: float) -> tuple[float, float, float, float, float, float]:
    """Twin of :func:`ispace_viz.core.control.guard.saddle_escape` with ``escape_frame``, for one point.

    Args: the point, the goal, the sample's ρ, J, λ, normals and boundaries, the zones' saddles
    (x₀, y₀, x₁, …) and κ. Returns (ρ_x, ρ_y, J00, J01, J10, J11) of the guarded direction field ρ_des.
    """
    dx, dy = px - goal.real, py - goal.imag
    if ratio > 0:
        # Lower bounds of rg and |ρ| (hypot ≥ the larger coordinate size; rounding is monotone): where
        # they already give u ≤ −1 the exact u does too, and the field is returned without two hypot calls.
        r0, r1 = abs(dx), abs(dy)
        m0, m1 = abs(rx), abs(ry)
        if 1.0 - 2.0 * ((m0 if m0 > m1 else m1) * (r0 if r0 > r1 else r1)) / ratio <= -1.0:
            return rx, ry, j00, j01, j10, j11
    rg = hypot_c(dx, dy)
    mag = hypot_c(rx, ry)
    ua = 1.0 - 2.0 * (mag * rg) / ratio
    if not (ua > -1.0 and rg > 0):
        return rx, ry, j00, j01, j10, j11
    uc = min(max(ua, -1.0), 1.0)
    mu = 0.5 + (3.0 * uc - uc * uc * uc) / 4.0
    dmu = 0.75 * (1.0 - uc * uc) if abs(ua) < 1.0 else 0.0
    om = 1.0 - lam
    nbx, nby = om * n1x + lam * n2x, om * n1y + lam * n2y
    c1, c2 = complex(n1x, n1y), complex(n2x, n2y)
    axis = cmath.sqrt(-(om * c1 * c1 + lam * c2 * c2))
    alen = abs(axis)
    if alen > 1e-12:
        axis = axis / alen
    tx, ty = axis.real, axis.imag
    K = len(saddles) // 2
    is1 = 0 <= k1 < K
    is2 = 0 <= k2 < K
    kz = k1 if is1 else (k2 if is2 else 0)
    refx, refy = (saddles[2 * kz], saddles[2 * kz + 1]) if K else (0.0, 0.0)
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


#: The guards the compiled step calls (:mod:`ispace_viz.core.run.compiled`).
STEP_FUNCTIONS = (barrier_steering_scalar, verify_step_scalar, saddle_escape_scalar)

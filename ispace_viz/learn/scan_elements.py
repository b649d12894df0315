"""The range scan's element functions: one ray, one obstacle body or wall, on Python floats.

Each function is the per-element form of one closed form of the numpy scanner (docs/learn.md,
step 3 'Range scan'), written once: the first hit of an ellipse
(:func:`ispace_viz.core.geometry.ellipse.ray_ellipse_distance`, split in its per-origin and per-ray
halves), the exit through the room's box (:func:`ispace_viz.learn.scan.ray_room_distance`) and the
hit of one wall segment (:func:`ispace_viz.learn.scan.ray_segment_distance`). The compiled scanner
(:mod:`ispace_viz.learn._numba_scan`) is loops over poses × rays that call these functions,
compiled by numba (``register_jitable``, ``error_model="numpy"``, no fastmath: no reassociation, no
fused multiply-add), so it performs the reference's floating-point operations in the reference's
order; tests/learn/test_scan_compiled.py checks it against the numpy scanner to 1e-12 m and these
functions, called from Python, against the numpy closed forms bit for bit. This module imports
neither numba nor numpy.
"""

from __future__ import annotations

import math

INF = math.inf

#: A ray and a segment closer to parallel than this (|u × e|, m) do not meet (the reference's rule).
PARALLEL_EPS = 1e-15

#: Slack on the segment parameter s ∈ [0, 1] (so a ray through a corner hits a wall: the reference's rule).
SEGMENT_SLACK = 1e-12


def ellipse_origin(px: float, py: float, cx: float, cy: float, a: float, b: float, cos: float, sin: float
                   ) -> tuple[float, float, float]:
    """A ray origin in one body's frame scaled to the unit circle: (O_x, O_y, |O|² − 1).

    The per-origin half of ``ray_ellipse_distance``: O = diag(1/a, 1/b)·R(−γ)·(p − c) for the body
    centred at c = (cx, cy) (m) with semi-axes a, b (m) and angle γ (cos γ, sin γ). The last value,
    qc, is ≤ 0 when p is inside or on the body.
    """
    dx = px - cx
    dy = py - cy
    ox = (cos * dx + sin * dy) / a
    oy = (cos * dy - sin * dx) / b
    qc = ox * ox + oy * oy - 1.0
    return ox, oy, qc


def ellipse_first_hit(ox: float, oy: float, qc: float, ux: float, uy: float, a: float, b: float, cos: float,
                      sin: float) -> float:
    """Distance (m) along the unit direction (ux, uy) to the first crossing of the body's boundary.

    The per-ray half of ``ray_ellipse_distance``, from :func:`ellipse_origin`'s (O_x, O_y, qc):
    with U = diag(1/a, 1/b)·R(−γ)·u the crossing solves qa t² + 2 qb t + qc = 0, qa = |U|²,
    qb = O·U; outside (qc > 0) both roots have one sign and the first hit is the smaller root
    t = −(qb + √(qb² − qa qc))/qa when it is ≥ 0. Returns +inf where the ray misses or the body is
    behind, 0 for an origin inside or on the body (qc ≤ 0).
    """
    if qc <= 0.0:
        return 0.0
    vx = (cos * ux + sin * uy) / a
    vy = (cos * uy - sin * ux) / b
    qa = vx * vx + vy * vy
    qb = ox * vx + oy * vy
    disc = qb * qb - qa * qc
    if not disc >= 0.0:
        return INF
    t = -(qb + math.sqrt(disc)) / qa
    if t >= 0.0:
        return t
    return INF


def box_exit(px: float, py: float, ux: float, uy: float, W: float, D: float) -> float:
    """Distance (m) along the unit direction (ux, uy) from p inside the floor [0, W] × [0, D] to its walls.

    The per-ray form of ``ray_room_distance``: per axis, (bound − p)/u with the wall ahead as the
    bound (W or D where u > 0, 0 where u < 0), an axis with u = 0 never crossed; the smaller of the two.
    """
    t = INF
    if ux != 0.0:
        tx = ((W - px) if ux > 0.0 else -px) / ux
        if tx < t:
            t = tx
    if uy != 0.0:
        ty = ((D - py) if uy > 0.0 else -py) / uy
        if ty < t:
            t = ty
    return t


def segment_hit(px: float, py: float, ux: float, uy: float, ax: float, ay: float, ex: float, ey: float) -> float:
    """Distance (m) along the unit direction (ux, uy) from p to the segment a + s·e, s ∈ [0, 1]; +inf if missed.

    The per-element form of ``ray_segment_distance``: p + t u = a + s e solved by Cramer's rule on
    the 2×2 system t u − s e = a − p; a hit needs |u × e| > :data:`PARALLEL_EPS`, t ≥ 0 and
    s within [0, 1] up to :data:`SEGMENT_SLACK`.
    """
    den = ux * (-ey) - uy * (-ex)
    if not abs(den) > PARALLEL_EPS:
        return INF
    rx = ax - px
    ry = ay - py
    t = (rx * (-ey) - ry * (-ex)) / den
    s = (ux * ry - uy * rx) / den
    if t >= 0.0 and s >= -SEGMENT_SLACK and s <= 1.0 + SEGMENT_SLACK:
        return t
    return INF


ELEMENTS = (ellipse_origin, ellipse_first_hit, box_exit, segment_hit)

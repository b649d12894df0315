"""Walkers as the robot's field sees them: moving security ellipses and body discs (README §Walkers with habits).

A walker (paper §2, Fig 3–4) has a body disc (collisions are disc overlaps) and a personal-space
security ellipse whose major axis a lies along its walking direction. The Intelligent Space
presents a walker to the robot either as that ellipse at its current pose, or as one ellipse
covering its *predicted* path over a horizon: centre at the middle of the path, major axis along
it with half-length (path length)/2 + a, minor axis b + the path's lateral spread — an ordinary
:class:`~ispace_viz.core.geometry.ellipse.SecurityEllipse`, so every result for static zones applies to
the field rebuilt from the current zones each step.
"""

from __future__ import annotations

import math

import numpy as np

from ispace_viz.core.geometry.ellipse import SecurityEllipse

Array = np.ndarray

#: A path shorter than this (m) predicts nothing beyond the current ellipse.
MIN_PATH_M = 1e-6


def walker_zone(position: tuple[float, float], heading: float, axes: tuple[float, float],
                radius: float) -> SecurityEllipse:
    """The personal-space ellipse at a pose: a along the heading (rad), b across, body = the disc."""
    return SecurityEllipse.make(position, axes, heading, (radius, radius))


def path_zone(path: Array, axes: tuple[float, float], radius: float, heading: float | None = None) -> SecurityEllipse:
    """The security ellipse covering a predicted path (T, 2), the walker's current position first
    (README §Walkers with habits).

    In the frame of the chord (first → last point): the centre is the middle of the path's extent
    along and across the chord, the half-length along it is (arc length)/2 + a, the half-width
    b + the lateral spread (half the path's extent across the chord). A path shorter than
    :data:`MIN_PATH_M` gives the walker's own ellipse at ``heading`` (default: along +x).

    Args:
        path: (T, 2) predicted positions, m, T ≥ 1.
        axes: the walker's (a, b), m.
        radius: body radius, m. The zone's ``body()`` is a disc of this radius at the zone's
            centre (a SecurityEllipse has one centre); the robot's field uses the zone only and
            collisions use the real body discs.
        heading: the walker's heading, rad, for a degenerate path.
    """
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    a, b = float(axes[0]), float(axes[1])
    chord = p[-1] - p[0]
    arc = float(np.sum(np.hypot(*np.diff(p, axis=0).T))) if len(p) > 1 else 0.0
    clen = float(np.hypot(*chord))
    if arc < MIN_PATH_M:
        return walker_zone((float(p[0, 0]), float(p[0, 1])), 0.0 if heading is None else heading, axes, radius)
    if clen < MIN_PATH_M:  # a closed loop: orient along the first step
        step = p[1:] - p[0]
        k = int(np.argmax(np.hypot(*step.T)))
        chord = step[k]
        clen = float(np.hypot(*chord))
    u = chord / clen
    v = np.array([-u[1], u[0]])
    rel = p - p[0]
    along, across = rel @ u, rel @ v
    mid_along = 0.5 * (along.min() + along.max())
    mid_across = 0.5 * (across.min() + across.max())
    spread = 0.5 * (across.max() - across.min())
    center = p[0] + mid_along * u + mid_across * v
    half_len = 0.5 * arc + a
    half_wid = b + spread
    r = min(radius, half_wid, half_len)
    return SecurityEllipse.make((float(center[0]), float(center[1])), (half_len, half_wid),
                                math.atan2(u[1], u[0]), (r, r))


def body_gaps(p: Array, r: Array, q: Array, s: Array) -> Array:
    """Body-to-body distances (N, M) between discs at p (N, 2) radii r (N,) and q (M, 2) radii s (M,), m.

    Negative: the bodies overlap (a collision).
    """
    p = np.asarray(p, dtype=float).reshape(-1, 2)
    q = np.asarray(q, dtype=float).reshape(-1, 2)
    d = np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1])
    return d - np.asarray(r, dtype=float).reshape(-1, 1) - np.asarray(s, dtype=float).reshape(1, -1)


def disc_zone_distances(points: Array, centers: Array, radii: Array) -> tuple[Array, Array]:
    """Distances (N, M) from points (N, 2) to the boundaries of discs and outward normals (N, M, 2).

    The agents' counterpart of :func:`ispace_viz.core.geometry.ellipse.signed_distances` (negative inside);
    at a disc's centre the normal is +x (defined, finite).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    dx = p[:, None, 0] - c[None, :, 0]
    dy = p[:, None, 1] - c[None, :, 1]
    r = np.hypot(dx, dy)
    safe = np.where(r > 1e-12, r, 1.0)
    n = np.stack([np.where(r > 1e-12, dx / safe, 1.0), np.where(r > 1e-12, dy / safe, 0.0)], -1)
    return r - np.asarray(radii, dtype=float).reshape(1, -1), n


def ray_disc_distance(origins: Array, directions: Array, centers: Array, radii: Array) -> Array:
    """Distance along rays (..., 2) from origins (..., 2) to the first hit of discs, (..., M).

    ``centers`` (..., M, 2) and ``radii`` (..., M) may differ per leading index (each pose sees the
    agents where they are at its own time). +inf where a ray misses; 0 from inside a disc.
    """
    o = np.asarray(origins, dtype=float)[..., None, :]
    u = np.asarray(directions, dtype=float)[..., None, :]
    c = np.asarray(centers, dtype=float)
    rel = o - c
    qb = np.sum(rel * u, axis=-1)
    qc = np.sum(rel * rel, axis=-1) - np.asarray(radii, dtype=float) ** 2
    disc = qb * qb - qc
    with np.errstate(invalid="ignore"):
        t = -qb - np.sqrt(disc)
    t = np.where((disc >= 0) & (t >= 0), t, np.inf)
    return np.where(qc <= 0, 0.0, t)

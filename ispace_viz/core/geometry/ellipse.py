"""Ellipse geometry of the security zones: signed distance, outward normal, inside test, rays.

Everything here is vectorized over points (and over ellipses where it says so). The signed
distance is Eberly's formulation (docs/maths.md §Several zones), in :mod:`ispace_viz.core.geometry.eberly`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.eberly import (  # noqa: F401 - re-exported
    NEWTON_STOP,
    _signed_distance_parts,
    signed_distance_local,
    two_closest,
    two_closest_of,
)

Array = np.ndarray


@dataclass(frozen=True)
class SecurityEllipse:
    """An elliptical security zone around a physical obstacle (paper Fig 8).

    Attributes:
        center: (x, y) of the centre, m.
        a: semi-major axis, m (a ≥ b; use :meth:`make` to normalise any input).
        b: semi-minor axis, m.
        angle: rotation γ of the major axis from +x, rad.
        body_a: semi-axis of the physical obstacle along the major axis, m (≤ a).
        body_b: semi-axis of the physical obstacle along the minor axis, m (≤ b).
    """

    center: tuple[float, float]
    a: float
    b: float
    angle: float
    body_a: float
    body_b: float

    @staticmethod
    def make(
        center: tuple[float, float],
        axes: tuple[float, float],
        angle_rad: float = 0.0,
        body_axes: tuple[float, float] | None = None,
        body_ratio: float = 0.7,
    ) -> SecurityEllipse:
        """Build a zone from the scene's (a, b) in any order: b > a swaps them and adds π/2."""
        a, b = float(axes[0]), float(axes[1])
        ba, bb = (a * body_ratio, b * body_ratio) if body_axes is None else map(float, body_axes)
        angle = float(angle_rad)
        if b > a:
            a, b, ba, bb = b, a, bb, ba
            angle += np.pi / 2
        angle = float(np.arctan2(np.sin(angle), np.cos(angle)))
        return SecurityEllipse((float(center[0]), float(center[1])), a, b, angle, ba, bb)

    @property
    def focal_c(self) -> float:
        """c = √(a² − b²), half the focal distance (docs/maths.md §One zone's field)."""
        return float(np.sqrt(max(self.a * self.a - self.b * self.b, 0.0)))

    @property
    def r0(self) -> float:
        """Radius (a + b)/2 of the Joukowski pre-image circle (docs/maths.md §One zone's field)."""
        return 0.5 * (self.a + self.b)

    def body(self) -> SecurityEllipse:
        """The physical obstacle inside the zone, as an ellipse of its own."""
        return SecurityEllipse(self.center, self.body_a, self.body_b, self.angle, self.body_a, self.body_b)

    def outline(self, n: int = 96, scale: float = 1.0) -> Array:
        """(n, 2) points on the boundary (closed: the first point is not repeated)."""
        t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        local = np.stack([scale * self.a * np.cos(t), scale * self.b * np.sin(t)], axis=-1)
        return to_world(local, self.center, self.angle)


def to_local(points: Array, center: tuple[float, float], angle: float) -> Array:
    """World points (..., 2) into an ellipse's frame (centre at 0, major axis on +x)."""
    c, s = np.cos(angle), np.sin(angle)
    dx = points[..., 0] - center[0]
    dy = points[..., 1] - center[1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)


def to_world(local: Array, center: tuple[float, float], angle: float) -> Array:
    """Inverse of :func:`to_local`."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = local[..., 0], local[..., 1]
    return np.stack([c * x - s * y + center[0], s * x + c * y + center[1]], axis=-1)


def signed_distance(points: Array, ellipse: SecurityEllipse) -> tuple[Array, Array]:
    """Signed distance of world points (..., 2) to one ellipse and the world outward normal."""
    local = to_local(np.asarray(points, dtype=float), ellipse.center, ellipse.angle)
    d, n_local = signed_distance_local(local, ellipse.a, ellipse.b)
    c, s = np.cos(ellipse.angle), np.sin(ellipse.angle)
    n = np.stack([c * n_local[..., 0] - s * n_local[..., 1], s * n_local[..., 0] + c * n_local[..., 1]], -1)
    return d, n


@dataclass(frozen=True)
class EllipseArrays:
    """Struct-of-arrays view of K ellipses, for evaluations vectorized over points × ellipses."""

    cx: Array
    cy: Array
    a: Array
    b: Array
    cos: Array
    sin: Array

    @staticmethod
    def of(ellipses: tuple[SecurityEllipse, ...] | list[SecurityEllipse], body: bool = False) -> EllipseArrays:
        """The arrays of these ellipses (or of their bodies). Memoised: the arrays are read-only."""
        return _ellipse_arrays(tuple(ellipses), bool(body))

    def __len__(self) -> int:
        return int(self.a.shape[0])


@functools.lru_cache(maxsize=256)
def _ellipse_arrays(ellipses: tuple[SecurityEllipse, ...], body: bool) -> EllipseArrays:
    es = [e.body() for e in ellipses] if body else list(ellipses)
    ang = np.array([e.angle for e in es], dtype=float)
    cols = {
        "cx": np.array([e.center[0] for e in es], dtype=float),
        "cy": np.array([e.center[1] for e in es], dtype=float),
        "a": np.array([e.a for e in es], dtype=float),
        "b": np.array([e.b for e in es], dtype=float),
        "cos": np.cos(ang),
        "sin": np.sin(ang),
    }
    for v in cols.values():
        v.setflags(write=False)
    return EllipseArrays(**cols)


def signed_distances_xy(points: Array, ells: EllipseArrays) -> tuple[Array, Array, Array]:
    """Signed distances (N, K) and the world outward normals' x and y parts, each (N, K)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    dx = p[:, 0:1] - ells.cx
    dy = p[:, 1:2] - ells.cy
    lx = ells.cos * dx + ells.sin * dy
    ly = ells.cos * dy - ells.sin * dx
    d, nlx, nly = _signed_distance_parts(lx, ly, ells.a, ells.b)
    nx = ells.cos * nlx - ells.sin * nly
    ny = ells.sin * nlx + ells.cos * nly
    return d, nx, ny


def signed_distances(points: Array, ells: EllipseArrays) -> tuple[Array, Array]:
    """Signed distances (N, K) and world outward normals (N, K, 2) of N points to K ellipses."""
    d, nx, ny = signed_distances_xy(points, ells)
    return d, np.stack([nx, ny], -1)


def inside(points: Array, ells: EllipseArrays) -> Array:
    """(N, K) boolean: point strictly inside ellipse k."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    dx = p[:, 0:1] - ells.cx
    dy = p[:, 1:2] - ells.cy
    lx = ells.cos * dx + ells.sin * dy
    ly = -ells.sin * dx + ells.cos * dy
    return (lx / ells.a) ** 2 + (ly / ells.b) ** 2 < 1.0


def _unbroadcast(a: Array) -> Array:
    """A view with length-1 axes wherever ``a`` is a broadcast (stride-0) view, same values."""
    if a.ndim == 0 or all(st != 0 or n <= 1 for st, n in zip(a.strides, a.shape, strict=True)):
        return a
    return a[tuple(slice(0, 1) if (st == 0 and n > 1) else slice(None) for st, n in zip(a.strides, a.shape,
                                                                                          strict=True))]


def ray_ellipse_distance(origins: Array, directions: Array, ells: EllipseArrays) -> Array:
    """Distance along rays to the first hit of each ellipse (closed-form quadratic).

    Args:
        origins: (..., 2) ray origins (a broadcast view, e.g. one origin for many rays, is
            computed once per distinct origin).
        directions: (..., 2) unit directions, same leading shape as origins.
        ells: K ellipses.

    Returns:
        (..., K) distance ≥ 0 to the first crossing of the boundary in front of the origin,
        +inf where the ray misses. An origin inside (or on) an ellipse gets distance 0 to it.
    """
    o = _unbroadcast(np.asarray(origins, dtype=float))
    u = np.asarray(directions, dtype=float)
    # In the ellipse's frame scaled to the unit circle: origin O, direction U; |O + tU|² = 1.
    dx, dy = o[..., 0:1] - ells.cx, o[..., 1:2] - ells.cy
    ox = (ells.cos * dx + ells.sin * dy) / ells.a
    oy = (ells.cos * dy - ells.sin * dx) / ells.b
    ux = (ells.cos * u[..., 0:1] + ells.sin * u[..., 1:2]) / ells.a
    uy = (ells.cos * u[..., 1:2] - ells.sin * u[..., 0:1]) / ells.b
    qa = ux * ux + uy * uy
    qb = ox * ux + oy * uy
    qc = ox * ox + oy * oy - 1.0
    disc = qb * qb - qa * qc
    # Outside (qc > 0) both roots have one sign, so the first hit is the smaller root when it is
    # ≥ 0; an origin inside or on the boundary (qc ≤ 0) is at distance 0.
    with np.errstate(invalid="ignore"):
        t = -(qb + np.sqrt(disc)) / qa
    t[~((disc >= 0) & (t >= 0))] = np.inf
    t[np.broadcast_to(qc <= 0, t.shape)] = 0.0
    return t


def ellipse_gap(e1: SecurityEllipse, e2: SecurityEllipse, samples: int = 1024) -> float:
    """Smallest boundary-to-boundary distance of two ellipses (≤ 0 when they overlap)."""
    pts = e1.outline(samples)
    d, _ = signed_distance(pts, e2)
    return float(d.min())

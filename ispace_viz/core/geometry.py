"""Ellipse geometry of the security zones: signed distance, outward normal, inside test, rays.

Everything here is vectorized over points (and over ellipses where it says so). The signed
distance is Eberly's formulation (SPEC §4): in the ellipse's own frame the closest boundary point
of p = (x₀, y₀) is (a²x₀/(t+a²), b²y₀/(t+b²)) where t is the root of

    f(t) = (a x₀/(t+a²))² + (b y₀/(t+b²))² − 1 = 0      on t > −b²

f is convex and decreasing there, so Newton started left of the root (where f ≥ 0) climbs to it
monotonically; a fixed, small number of vectorized iterations replaces a per-point loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
        """c = √(a² − b²), half the focal distance (SPEC §3)."""
        return float(np.sqrt(max(self.a * self.a - self.b * self.b, 0.0)))

    @property
    def r0(self) -> float:
        """Radius (a + b)/2 of the Joukowski pre-image circle (SPEC §3)."""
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


def _closest_local(x0: Array, y0: Array, a: Array, b: Array, iterations: int = 40) -> tuple[Array, Array]:
    """Closest boundary point in the first quadrant for |x0|, |y0| (broadcasting arrays)."""
    ax, by = a * x0, b * y0
    a2, b2 = a * a, b * b
    # f(t_lo) ≥ 0: one of the two terms alone is 1 there.  The root may lie below −b² only when
    # y0 = 0 inside the evolute; then Newton stays at t_lo and the sqrt branch below takes over.
    t = np.maximum(by - b2, ax - a2)
    for _ in range(iterations):
        da = t + a2
        # t ≥ by − b² in exact arithmetic; rounding can put t + b² below by (y0 ≈ 1e-17 inside
        # the evolute), which would overflow rb and turn the step into NaN.
        db = np.maximum(np.maximum(t + b2, by), 1e-300)
        ra = ax / da
        rb = by / db
        f = ra * ra + rb * rb - 1.0
        df = -2.0 * (ra * ra / da + rb * rb / db)
        step = np.where((f > 0) & (df < 0), -f / np.where(df < 0, df, -1.0), 0.0)
        t = t + step
        if not np.any(step > 1e-15 * (np.abs(t) + a2)):
            break
    xc = np.minimum(a2 * x0 / (t + a2), a)
    well = (t + b2) > 1e-7 * b2
    yc_formula = b2 * y0 / np.where(well, t + b2, 1.0)
    yc_sqrt = b * np.sqrt(np.maximum(0.0, 1.0 - (xc / a) ** 2))
    yc = np.where(well, np.minimum(yc_formula, b), yc_sqrt)
    return xc, yc


def signed_distance_local(local: Array, a: Array, b: Array) -> tuple[Array, Array]:
    """Signed distance (negative inside) and unit outward normal, in the ellipse frame.

    Args:
        local: (..., 2) points in the ellipse frame.
        a, b: semi-axes (a ≥ b), broadcastable against local[..., 0].

    Returns:
        (d, n): d of shape (...), n of shape (..., 2), n the outward normal at the closest
        boundary point (so ∇d = n wherever d is differentiable).
    """
    x, y = local[..., 0], local[..., 1]
    sx = np.where(x < 0, -1.0, 1.0)
    sy = np.where(y < 0, -1.0, 1.0)
    x0, y0 = np.abs(x), np.abs(y)
    xc, yc = _closest_local(x0, y0, a, b)
    inside = (x0 / a) ** 2 + (y0 / b) ** 2 < 1.0
    dist = np.hypot(x0 - xc, y0 - yc)
    d = np.where(inside, -dist, dist)
    nx, ny = xc / (a * a), yc / (b * b)
    norm = np.hypot(nx, ny)
    norm = np.where(norm > 0, norm, 1.0)
    n = np.stack([sx * nx / norm, sy * ny / norm], axis=-1)
    return d, n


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
        es = [e.body() for e in ellipses] if body else list(ellipses)
        ang = np.array([e.angle for e in es], dtype=float)
        return EllipseArrays(
            cx=np.array([e.center[0] for e in es], dtype=float),
            cy=np.array([e.center[1] for e in es], dtype=float),
            a=np.array([e.a for e in es], dtype=float),
            b=np.array([e.b for e in es], dtype=float),
            cos=np.cos(ang),
            sin=np.sin(ang),
        )

    def __len__(self) -> int:
        return int(self.a.shape[0])


def signed_distances(points: Array, ells: EllipseArrays) -> tuple[Array, Array]:
    """Signed distances (N, K) and world outward normals (N, K, 2) of N points to K ellipses."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    dx = p[:, 0:1] - ells.cx
    dy = p[:, 1:2] - ells.cy
    lx = ells.cos * dx + ells.sin * dy
    ly = -ells.sin * dx + ells.cos * dy
    d, n_local = signed_distance_local(np.stack([lx, ly], -1), ells.a, ells.b)
    nx = ells.cos * n_local[..., 0] - ells.sin * n_local[..., 1]
    ny = ells.sin * n_local[..., 0] + ells.cos * n_local[..., 1]
    return d, np.stack([nx, ny], -1)


def inside(points: Array, ells: EllipseArrays) -> Array:
    """(N, K) boolean: point strictly inside ellipse k."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    dx = p[:, 0:1] - ells.cx
    dy = p[:, 1:2] - ells.cy
    lx = ells.cos * dx + ells.sin * dy
    ly = -ells.sin * dx + ells.cos * dy
    return (lx / ells.a) ** 2 + (ly / ells.b) ** 2 < 1.0


def ray_ellipse_distance(origins: Array, directions: Array, ells: EllipseArrays) -> Array:
    """Distance along rays to the first hit of each ellipse (closed-form quadratic).

    Args:
        origins: (..., 2) ray origins.
        directions: (..., 2) unit directions, same leading shape as origins.
        ells: K ellipses.

    Returns:
        (..., K) distance ≥ 0 to the first crossing of the boundary in front of the origin,
        +inf where the ray misses. An origin inside an ellipse gets distance 0 to it.
    """
    o = np.asarray(origins, dtype=float)[..., None, :]
    u = np.asarray(directions, dtype=float)[..., None, :]
    dx, dy = o[..., 0] - ells.cx, o[..., 1] - ells.cy
    ox = (ells.cos * dx + ells.sin * dy) / ells.a
    oy = (-ells.sin * dx + ells.cos * dy) / ells.b
    ux = (ells.cos * u[..., 0] + ells.sin * u[..., 1]) / ells.a
    uy = (-ells.sin * u[..., 0] + ells.cos * u[..., 1]) / ells.b
    qa = ux * ux + uy * uy
    qb = ox * ux + oy * uy
    qc = ox * ox + oy * oy - 1.0
    disc = qb * qb - qa * qc
    root = np.sqrt(np.maximum(disc, 0.0))
    t1 = (-qb - root) / qa
    t2 = (-qb + root) / qa
    t = np.where(t1 >= 0, t1, np.where(t2 >= 0, t2, np.inf))
    t = np.where(qc < 0, 0.0, t)
    return np.where(disc >= 0, t, np.inf)


def ellipse_gap(e1: SecurityEllipse, e2: SecurityEllipse, samples: int = 1024) -> float:
    """Smallest boundary-to-boundary distance of two ellipses (≤ 0 when they overlap)."""
    pts = e1.outline(samples)
    d, _ = signed_distance(pts, e2)
    return float(d.min())

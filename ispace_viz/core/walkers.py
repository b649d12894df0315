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
from dataclasses import dataclass
from functools import cached_property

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


@dataclass(frozen=True)
class Track:
    """A walker's recorded or simulated trajectory: samples (t, x, y), interpolated linearly in t.

    Before its first sample the walker stands at the first point, after its last at the last one;
    its heading is the direction of the motion (the segment it is on, else the nearest segment
    that moves), its speed the segment's (0 while standing). Immutable and hashable (tuples), so a
    :class:`~ispace_viz.core.world.WalkerConfig` holding one stays comparable.

    Attributes:
        t: sample times, s, strictly increasing.
        x, y: positions, m.
        source: the file it was read from ("" if none).
        agent: the rows of this id of the file's ``id`` column (None: the file is one walker).
    """

    t: tuple[float, ...]
    x: tuple[float, ...]
    y: tuple[float, ...]
    source: str = ""
    agent: str | None = None

    @staticmethod
    def of(t: Array, xy: Array, source: str = "", agent: str | None = None) -> Track:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return Track(tuple(map(float, np.asarray(t, dtype=float))), tuple(map(float, xy[:, 0])),
                     tuple(map(float, xy[:, 1])), source, agent)

    @cached_property
    def arrays(self) -> tuple[Array, Array]:
        """(T,) times and (T, 2) positions as arrays (computed once)."""
        return np.array(self.t), np.column_stack([self.x, self.y])

    @property
    def start(self) -> tuple[float, float]:
        return self.x[0], self.y[0]

    @property
    def end(self) -> tuple[float, float]:
        return self.x[-1], self.y[-1]

    @property
    def t_end(self) -> float:
        return self.t[-1]

    def position(self, t: float | Array) -> Array:
        """Positions at times t, (..., 2) m (clamped to the first / last sample outside the track)."""
        ts, p = self.arrays
        return np.stack([np.interp(t, ts, p[:, 0]), np.interp(t, ts, p[:, 1])], -1)

    def velocity(self, t: float) -> tuple[float, float]:
        """Velocity (vx, vy) m/s of the segment at t (0 outside the track or on a sample of a standstill)."""
        ts, p = self.arrays
        if len(ts) < 2 or t < ts[0] or t >= ts[-1]:
            return 0.0, 0.0
        k = int(np.searchsorted(ts, t, side="right")) - 1
        d = (p[k + 1] - p[k]) / (ts[k + 1] - ts[k])
        return float(d[0]), float(d[1])

    @cached_property
    def _headings(self) -> Array:
        """Heading of each segment (T-1,), rad; a standing segment keeps the last moving one's (the first
        moving one's before any motion)."""
        ts, p = self.arrays
        if len(ts) < 2:
            return np.zeros(1)
        d = np.diff(p, axis=0)
        moving = np.hypot(d[:, 0], d[:, 1]) > MIN_PATH_M
        if not moving.any():
            return np.zeros(len(d))
        idx = np.flatnonzero(moving)
        k = np.arange(len(d))
        before = np.searchsorted(idx, k, side="right") - 1  # the last moving segment at or before k
        pick = idx[np.maximum(before, 0)]  # a standstill keeps the heading it stopped with (the first move's before)
        return np.arctan2(d[pick, 1], d[pick, 0])

    def heading(self, t: float) -> float:
        """Walking direction at t, rad (from the motion; held after the end)."""
        ts, _ = self.arrays
        h = self._headings
        k = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(h) - 1))
        return float(h[k])


class TrackBank:
    """Many tracks evaluated at one time in one vectorized call (the crowd's file walkers each step).

    The same values as :meth:`Track.position`, :meth:`Track.heading` and :meth:`Track.velocity`
    (checked against them in ``tests/core/test_walkers.py``), the tracks padded to one length.
    """

    def __init__(self, tracks: list[Track]) -> None:
        self.n = len(tracks)
        L = max((len(tr.t) for tr in tracks), default=1)
        self.count = np.array([len(tr.t) for tr in tracks], dtype=int)
        self.t = np.full((self.n, L), np.inf)
        self.p = np.zeros((self.n, L, 2))
        self.h = np.zeros((self.n, max(L - 1, 1)))
        for i, tr in enumerate(tracks):
            ts, p = tr.arrays
            k = len(ts)
            self.t[i, :k] = ts
            self.p[i, :k] = p
            self.p[i, k:] = p[-1]
            h = tr._headings
            self.h[i, :len(h)] = h
            self.h[i, len(h):] = h[-1]
        self.first = self.t[:, 0].copy()
        self.last = self.t[np.arange(self.n), self.count - 1] if self.n else np.zeros(0)
        # per sample k (flat over tracks × L): the segment k → k+1 made once — its velocity (m/s) and
        # speed, whether there is one, and the heading held on it (the last one after the end)
        self._row0 = np.arange(self.n) * L
        self._kmax = np.maximum(self.count - 1, 0)
        nxt = np.minimum(np.arange(L)[None, :] + 1, (self.count - 1)[:, None]) if self.n else np.zeros((0, L), int)
        has = nxt > np.arange(L)[None, :]
        span = np.where(has, np.take_along_axis(self.t, nxt, 1) - self.t, 1.0)
        vel = (np.take_along_axis(self.p, nxt[..., None], 1) - self.p) / span[..., None]
        self._flat_t, self._flat_p = self.t.reshape(-1), self.p.reshape(-1, 2)
        self._flat_v, self._flat_has = vel.reshape(-1, 2), has.reshape(-1)
        self._flat_speed = np.hypot(vel[..., 0], vel[..., 1]).reshape(-1)
        self._flat_h = self.h[:, np.minimum(np.arange(L), self.h.shape[1] - 1)].reshape(-1)

    @property
    def top_speed(self) -> Array:
        """(n,) the fastest each track moves (its fastest segment), m/s."""
        return self._flat_speed.reshape(self.n, -1).max(axis=1, initial=0.0)

    def at(self, t: float) -> tuple[Array, Array, Array, Array]:
        """Positions (n, 2), headings (n,), speeds (n,) and arrived flags (n,) at time t."""
        k = np.minimum(np.maximum(np.sum(self.t <= t, axis=1) - 1, 0), self._kmax)
        i = self._row0 + k
        moving = (t >= self.first) & (t < self.last) & self._flat_has[i]
        p0 = self._flat_p[i]
        pos = np.where(moving[:, None], p0 + (t - self._flat_t[i])[:, None] * self._flat_v[i], p0)
        pos = np.where((t < self.first)[:, None], self.p[:, 0], pos)
        speed = np.where(moving, self._flat_speed[i], 0.0)
        return pos, self._flat_h[i], speed, t >= self.last

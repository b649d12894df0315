"""Range scan of the Intelligent Space's map (paper Fig 5, SPEC §6).

Z scanned lines leave the robot centre at angles ψ_z relative to a reference heading (the robot's
heading, or the goal direction for the learned models' goal-aligned frame). x_z is the distance
along line z to the nearest physical obstacle (the :meth:`SecurityEllipse.body` ellipse, not the
security zone) or room wall, clipped to R_max. Ray–ellipse and ray–segment intersections are
closed-form, vectorized over poses × rays × obstacles.
"""

from __future__ import annotations

import numpy as np

from ispace_viz.core.geometry import EllipseArrays, ray_ellipse_distance
from ispace_viz.core.world import Scene

Array = np.ndarray

FULL_CIRCLE = 2 * np.pi


def scan_angles(Z: int, fov_rad: float = FULL_CIRCLE) -> Array:
    """Angles ψ_z (rad, relative to the reference heading) of the Z scanned lines.

    A full circle gives ψ_z = 2πz/Z (z = 0..Z−1, line 0 straight ahead); a front sector of width
    fov_rad < 2π spreads the lines evenly from −fov/2 to +fov/2 (both ends included).
    """
    if Z < 1:
        raise ValueError(f"Z must be ≥ 1 (got {Z})")
    if fov_rad >= FULL_CIRCLE - 1e-12:
        return 2 * np.pi * np.arange(Z) / Z
    if Z == 1:
        return np.zeros(1)
    return np.linspace(-fov_rad / 2, fov_rad / 2, Z)


def room_walls(room: tuple[float, float]) -> Array:
    """The four walls of the floor [0, W] × [0, D] as segments (4, 2, 2): [[start], [end]]."""
    W, D = float(room[0]), float(room[1])
    corners = np.array([[0.0, 0.0], [W, 0.0], [W, D], [0.0, D]])
    return np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)


def ray_segment_distance(origins: Array, directions: Array, segments: Array) -> Array:
    """Distance along rays to each segment (closed form), +inf where the ray misses.

    Args:
        origins: (..., 2) ray origins.
        directions: (..., 2) unit directions.
        segments: (S, 2, 2) segment end points.

    Returns:
        (..., S) distances t ≥ 0 with origin + t·direction on the segment.
    """
    o = np.asarray(origins, dtype=float)[..., None, :]
    u = np.asarray(directions, dtype=float)[..., None, :]
    a = segments[:, 0, :]
    e = segments[:, 1, :] - a
    # Solve o + t u = a + s e  ⇔  t u − s e = a − o  (Cramer's rule on the 2×2 system).
    den = u[..., 0] * (-e[:, 1]) - u[..., 1] * (-e[:, 0])
    r = a - o
    safe = np.where(np.abs(den) > 1e-15, den, 1.0)
    t = (r[..., 0] * (-e[:, 1]) - r[..., 1] * (-e[:, 0])) / safe
    s = (u[..., 0] * r[..., 1] - u[..., 1] * r[..., 0]) / safe
    hit = (np.abs(den) > 1e-15) & (t >= 0) & (s >= -1e-12) & (s <= 1 + 1e-12)
    return np.where(hit, t, np.inf)


def ray_room_distance(origins: Array, directions: Array, room: tuple[float, float]) -> Array:
    """Distance along rays from inside the floor [0, W] × [0, D] to its walls, (...,).

    The closed form of :func:`ray_segment_distance` on :func:`room_walls` for origins inside the
    room (the exit time of an axis-aligned box), a few array operations instead of a 4-segment solve.
    """
    o = np.asarray(origins, dtype=float)
    u = np.asarray(directions, dtype=float)
    t = np.inf
    for axis, hi in ((0, float(room[0])), (1, float(room[1]))):
        oa, ua = o[..., axis], u[..., axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = np.where(ua > 0, hi - oa, -oa) / ua
        t = np.minimum(t, np.where(ua != 0, ta, np.inf))
    return t


def range_scan(poses: Array, scene: Scene, Z: int = 16, r_max: float = 3.0, fov_rad: float = FULL_CIRCLE) -> Array:
    """Distances x_z along Z lines from each pose, clipped to r_max (SPEC §6).

    Args:
        poses: (P, 3) rows [x, y, heading]; line z points at heading + ψ_z (:func:`scan_angles`).
        scene: the map: obstacle bodies and the room walls.
        Z: number of scanned lines.
        r_max: R_max, m; distances are clipped to it (nothing seen = r_max).
        fov_rad: full circle (2π) or a front sector.

    Returns:
        (P, Z) distances in [0, r_max], m. A pose inside an obstacle body scans 0 on every line.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    ang = poses[:, 2:3] + scan_angles(Z, fov_rad)[None, :]
    dirs = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    origins = np.broadcast_to(poses[:, None, :2], dirs.shape)
    W, D = scene.room
    p = poses[:, :2]
    if np.all((p[:, 0] >= 0) & (p[:, 0] <= W) & (p[:, 1] >= 0) & (p[:, 1] <= D)):
        dist = ray_room_distance(origins, dirs, scene.room)
    else:
        dist = ray_segment_distance(origins, dirs, room_walls(scene.room)).min(axis=-1)
    if scene.obstacles:
        bodies = EllipseArrays.of(scene.obstacles, body=True)
        dist = np.minimum(dist, ray_ellipse_distance(origins, dirs, bodies).min(axis=-1))
    return np.minimum(dist, r_max)

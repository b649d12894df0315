"""Meshes and outlines of the room, the security zones and the tricycle (pure numpy).

Lengths in m, the floor is z = 0, z up. Meshes are :class:`Mesh` (vertices and outward-wound
triangles, closed); the viser layer sends their vertices and faces with ``add_mesh_simple`` so
their colour stays mutable. Boxes and cylinders are all the sandbox draws, so they are built here
with numpy: importing a mesh library for them cost ~1 s of the sandbox's start-up (measured, issue 23).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.world import Scene
from ispace_viz.learn.scan import range_scan, scan_angles

Array = np.ndarray

WALL_HEIGHT_M = 0.25
WALL_THICKNESS_M = 0.08
OBSTACLE_HEIGHT_M = 0.4


@dataclass(frozen=True)
class Mesh:
    """A closed triangle mesh: vertices (V, 3) float64 in m, faces (F, 3) int32, counter-clockwise
    seen from outside (outward normals)."""

    vertices: Array
    faces: Array

    @property
    def bounds(self) -> Array:
        """(2, 3): the lowest and the highest corner of the axis-aligned bounding box, m."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def moved(self, offset: tuple[float, float, float]) -> Mesh:
        """The same mesh translated by offset (m)."""
        return Mesh(self.vertices + np.asarray(offset, float), self.faces)


#: The 12 outward triangles of a box whose corner k has coordinates (k & 4, k & 2, k & 1) → (x, y, z).
_BOX_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], np.int32)


def box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> Mesh:
    """The axis-aligned box [lo, hi] (m): 8 corners, 12 triangles."""
    lo_, hi_ = np.asarray(lo, float), np.asarray(hi, float)
    k = np.arange(8)
    pick = np.stack([(k >> 2) & 1, (k >> 1) & 1, k & 1], -1).astype(bool)
    return Mesh(np.where(pick, hi_, lo_), _BOX_FACES.copy())


def cylinder(radius_m: float, height_m: float, sections: int) -> Mesh:
    """A closed cylinder about +z from z = −h/2 to h/2: two rings of ``sections`` vertices and the
    two cap centres (2 · sections + 2 vertices, 4 · sections triangles)."""
    n = int(sections)
    a = 2.0 * np.pi * np.arange(n) / n
    ring = np.stack([radius_m * np.cos(a), radius_m * np.sin(a)], -1)
    h = 0.5 * float(height_m)
    v = np.concatenate([np.column_stack([ring, np.full(n, -h)]), np.column_stack([ring, np.full(n, h)]),
                        [[0.0, 0.0, -h], [0.0, 0.0, h]]])
    i = np.arange(n)
    j = (i + 1) % n
    bottom, top = 2 * n, 2 * n + 1
    faces = np.concatenate([
        np.stack([i, j, n + j], -1), np.stack([i, n + j, n + i], -1),  # the side, outward
        np.stack([np.full(n, bottom), j, i], -1),  # the bottom cap, facing −z
        np.stack([np.full(n, top), n + i, n + j], -1),  # the top cap, facing +z
    ]).astype(np.int32)
    return Mesh(v, faces)


def concatenate(parts: list[Mesh]) -> Mesh:
    """One mesh of several (their faces re-indexed)."""
    offsets = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
    return Mesh(np.concatenate([p.vertices for p in parts]),
                np.concatenate([p.faces + o for p, o in zip(parts, offsets, strict=True)]).astype(np.int32))


def floor_mesh(room: tuple[float, float], thickness_m: float = 0.02) -> Mesh:
    """The floor [0, W] × [0, D] as a thin slab whose top face is z = 0."""
    W, D = room
    return box((0.0, 0.0, -thickness_m), (W, D, 0.0))


def wall_mesh(room: tuple[float, float], height_m: float = WALL_HEIGHT_M,
              thickness_m: float = WALL_THICKNESS_M) -> Mesh:
    """Four low walls just outside the floor rectangle (the inside faces are the room's edges)."""
    W, D = room
    t = thickness_m
    boxes = [
        [[-t, -t, 0], [W + t, 0, height_m]],
        [[-t, D, 0], [W + t, D + t, height_m]],
        [[-t, 0, 0], [0, D, height_m]],
        [[W, 0, 0], [W + t, D, height_m]],
    ]
    return concatenate([box(*b) for b in boxes])


def obstacle_mesh(zone: SecurityEllipse, height_m: float = OBSTACLE_HEIGHT_M, sections: int = 48) -> Mesh:
    """The physical obstacle inside a zone: an elliptical cylinder of semi-axes body_a, body_b."""
    m = cylinder(1.0, height_m, sections)
    v = m.vertices.copy()
    v[:, 0] *= zone.body_a
    v[:, 1] *= zone.body_b
    v[:, 2] += 0.5 * height_m
    c, s = np.cos(zone.angle), np.sin(zone.angle)
    x, y = v[:, 0].copy(), v[:, 1].copy()
    v[:, 0] = c * x - s * y + zone.center[0]
    v[:, 1] = s * x + c * y + zone.center[1]
    return Mesh(v, m.faces)


def closed_outline_segments(points_2d: Array, z: float) -> Array:
    """(n, 2) points of a closed curve → (n, 2, 3) float32 segments joining consecutive points."""
    p = np.asarray(points_2d, float)
    seg = np.full((p.shape[0], 2, 3), z, np.float32)
    seg[:, 0, :2] = p
    seg[:, 1, :2] = np.roll(p, -1, axis=0)
    return seg


def ellipse_outline_segments(zone: SecurityEllipse, z: float = 0.03, n: int = 96) -> Array:
    """The security ellipse's boundary as a closed polyline of n segments at height z."""
    return closed_outline_segments(zone.outline(n), z)


def robot_parts(wheelbase_m: float) -> dict[str, Mesh]:
    """Tricycle parts in the robot frame (origin = rear-axle centre, +x forward, paper Fig 2).

    Returns:
        {"body": chassis box, "rear_wheels": both rear wheels, "front_wheel": the steered wheel
        centred at the frame origin, to be placed at (L, 0) and turned by θ about z}.
    """
    L = float(wheelbase_m)
    width = max(0.5 * L, 0.18)
    r = max(0.18 * L, 0.05)
    body = box((-0.25 * L, -0.5 * width, r), (1.2 * L, 0.5 * width, r + 0.35 * L))
    wheel = _axle_along_y(cylinder(r, 0.3 * r + 0.02, 20))
    wheels = [wheel.moved((0.0, side * (0.5 * width + 0.3 * r), r)) for side in (-1.0, 1.0)]
    return {"body": body, "rear_wheels": concatenate(wheels), "front_wheel": wheel.moved((0.0, 0.0, r))}


def _axle_along_y(m: Mesh) -> Mesh:
    """A mesh about +z turned by +90° about x (its axis along −y; a proper rotation keeps the winding)."""
    x, y, z = m.vertices.T
    return Mesh(np.stack([x, -z, y], -1), m.faces)


def yaw_wxyz(angle_rad: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by angle about +z."""
    h = 0.5 * float(angle_rad)
    return (float(np.cos(h)), 0.0, 0.0, float(np.sin(h)))


def wxyz_yaw(wxyz: Array) -> float:
    """Rotation about +z of a quaternion (w, x, y, z), rad (the yaw of a gizmo)."""
    w, x, y, z = (float(v) for v in wxyz)
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def scan_segments(x: float, y: float, heading: float, scene: Scene, Z: int = 16, r_max: float = 3.0,
                  z: float = 0.12) -> Array:
    """The robot's Z range-scan lines (paper Fig 5) as segments, from :func:`ispace_viz.learn.scan.range_scan`.

    Line z leaves the robot centre at heading + ψ_z and ends at the nearest obstacle body or wall,
    or at r_max. Returns (Z, 2, 3) float32.
    """
    dist = range_scan(np.array([[x, y, heading]], float), scene, Z=Z, r_max=r_max)[0]
    ang = heading + scan_angles(Z)
    dirs = np.stack([np.cos(ang), np.sin(ang)], -1)
    seg = np.full((Z, 2, 3), z, np.float32)
    seg[:, 0, :2] = (x, y)
    seg[:, 1, :2] = np.array([x, y]) + dist[:, None] * dirs
    return seg


def strided_rows(start: int, n: int, stride: int) -> np.ndarray:
    """Rows start, start + stride, … below n, and the last row n − 1 (once): the record rows a trail or
    a plot draws (a stride keeps a long record to a bounded number of points). Empty for n ≤ start.
    (Written out: ``np.unique`` of the same rows took ~50 µs a call, at 10 pushes a second per session.)"""
    if n <= start:
        return np.zeros(0, int)
    rows = np.arange(start, n, max(1, int(stride)))
    return rows if rows[-1] == n - 1 else np.append(rows, n - 1)

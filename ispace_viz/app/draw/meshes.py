"""Meshes and outlines of the room, the security zones and the tricycle (pure trimesh/numpy).

Lengths in m, the floor is z = 0, z up. Meshes are returned as trimesh objects; the viser
layer sends their vertices and faces with ``add_mesh_simple`` so their colour stays mutable.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.world import Scene
from ispace_viz.learn.scan import range_scan, scan_angles

Array = np.ndarray

WALL_HEIGHT_M = 0.25
WALL_THICKNESS_M = 0.08
OBSTACLE_HEIGHT_M = 0.4


def floor_mesh(room: tuple[float, float], thickness_m: float = 0.02) -> trimesh.Trimesh:
    """The floor [0, W] × [0, D] as a thin slab whose top face is z = 0."""
    W, D = room
    return trimesh.creation.box(bounds=[[0.0, 0.0, -thickness_m], [W, D, 0.0]])


def wall_mesh(room: tuple[float, float], height_m: float = WALL_HEIGHT_M,
              thickness_m: float = WALL_THICKNESS_M) -> trimesh.Trimesh:
    """Four low walls just outside the floor rectangle (the inside faces are the room's edges)."""
    W, D = room
    t = thickness_m
    boxes = [
        [[-t, -t, 0], [W + t, 0, height_m]],
        [[-t, D, 0], [W + t, D + t, height_m]],
        [[-t, 0, 0], [0, D, height_m]],
        [[W, 0, 0], [W + t, D, height_m]],
    ]
    return trimesh.util.concatenate([trimesh.creation.box(bounds=b) for b in boxes])


def obstacle_mesh(zone: SecurityEllipse, height_m: float = OBSTACLE_HEIGHT_M, sections: int = 48) -> trimesh.Trimesh:
    """The physical obstacle inside a zone: an elliptical cylinder of semi-axes body_a, body_b."""
    m = trimesh.creation.cylinder(radius=1.0, height=height_m, sections=sections)
    v = np.asarray(m.vertices, float).copy()
    v[:, 0] *= zone.body_a
    v[:, 1] *= zone.body_b
    v[:, 2] += 0.5 * height_m
    c, s = np.cos(zone.angle), np.sin(zone.angle)
    x, y = v[:, 0].copy(), v[:, 1].copy()
    v[:, 0] = c * x - s * y + zone.center[0]
    v[:, 1] = s * x + c * y + zone.center[1]
    return trimesh.Trimesh(vertices=v, faces=m.faces, process=False)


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


def robot_parts(wheelbase_m: float) -> dict[str, trimesh.Trimesh]:
    """Tricycle parts in the robot frame (origin = rear-axle centre, +x forward, paper Fig 2).

    Returns:
        {"body": chassis box, "rear_wheels": both rear wheels, "front_wheel": the steered wheel
        centred at the frame origin, to be placed at (L, 0) and turned by θ about z}.
    """
    L = float(wheelbase_m)
    width = max(0.5 * L, 0.18)
    r = max(0.18 * L, 0.05)
    body = trimesh.creation.box(bounds=[[-0.25 * L, -0.5 * width, r], [1.2 * L, 0.5 * width, r + 0.35 * L]])
    wheel_rot = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])
    wheels = []
    for side in (-1.0, 1.0):
        w = trimesh.creation.cylinder(radius=r, height=0.3 * r + 0.02, sections=20, transform=wheel_rot)
        w.apply_translation([0.0, side * (0.5 * width + 0.3 * r), r])
        wheels.append(w)
    front = trimesh.creation.cylinder(radius=r, height=0.3 * r + 0.02, sections=20, transform=wheel_rot)
    front.apply_translation([0.0, 0.0, r])
    return {"body": body, "rear_wheels": trimesh.util.concatenate(wheels), "front_wheel": front}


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

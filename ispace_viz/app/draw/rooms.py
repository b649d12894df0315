"""Rooms drawn side by side (the replay's lanes, the compare's A and B): one copy of a scene's
room, a robot in one colour, polylines as line segments, and the gap between two rooms.

Coordinates inside a room's frame are the scene's own (floor = [0, W] × [0, D], z up), so a robot
node's ``position`` is exactly the recorded (x, y) of its run.
"""

from __future__ import annotations

import numpy as np
import viser

from ispace_viz.app.draw import meshes
from ispace_viz.app.draw.colors import ROOM_BODY, ROOM_GOAL, ROOM_ZONE
from ispace_viz.app.draw.target import Target
from ispace_viz.core.world import Scene

Array = np.ndarray


def polyline_segments(xy: Array, z: float) -> Array:
    """Line-segment points (M−1, 2, 3) of a polyline (M, 2) at height z (one degenerate
    segment for a single point)."""
    xy = np.asarray(xy, dtype=np.float32).reshape(-1, 2)
    if len(xy) == 1:
        xy = np.vstack([xy, xy])
    p = np.column_stack([xy, np.full(len(xy), z, np.float32)])
    return np.stack([p[:-1], p[1:]], axis=1)


def room_gap(scene: Scene) -> float:
    """Free space between two side-by-side rooms along x, m."""
    return 0.12 * scene.room[0] + 0.6


def add_room(target: Target, name: str, scene: Scene) -> viser.FrameHandle:
    """Floor, low walls, security zones (outline + physical body) and goal of one room under ``name``."""
    sc = target.scene
    frame = sc.add_frame(name, show_axes=False)
    floor, walls = meshes.floor_mesh(scene.room), meshes.wall_mesh(scene.room)
    sc.add_mesh_simple(f"{name}/floor", floor.vertices, floor.faces, color=(236, 236, 232), cast_shadow=False,
                       receive_shadow=False)
    sc.add_mesh_simple(f"{name}/walls", walls.vertices, walls.faces, color=(150, 155, 170), cast_shadow=False)
    for k, ell in enumerate(scene.obstacles):
        sc.add_line_segments(f"{name}/zone{k}/outline", meshes.ellipse_outline_segments(ell, 0.015), ROOM_ZONE,
                             thickness=2.5, thickness_units="screen")
        body = meshes.obstacle_mesh(ell)
        sc.add_mesh_simple(f"{name}/zone{k}/body", body.vertices, body.faces, color=ROOM_BODY, cast_shadow=False)
    # Gold, not the live sandbox's green: green is the VFB run's colour here.
    sc.add_cylinder(f"{name}/goal", radius=max(scene.goal_tolerance, 0.08), height=0.03, color=ROOM_GOAL,
                    position=(*scene.goal, 0.015), cast_shadow=False)
    return frame


def add_robot(target: Target, name: str, color: tuple[int, int, int],
              wheelbase_m: float) -> tuple[viser.FrameHandle, viser.MeshHandle, viser.FrameHandle]:
    """The sandbox's tricycle in one colour under ``name``: (robot frame, body mesh, front-wheel frame)."""
    sc = target.scene
    parts = meshes.robot_parts(wheelbase_m)
    robot = sc.add_frame(name, show_axes=False)
    b, w, f = parts["body"], parts["rear_wheels"], parts["front_wheel"]
    body = sc.add_mesh_simple(f"{name}/body", b.vertices, b.faces, color=color, flat_shading=True, cast_shadow=False)
    sc.add_mesh_simple(f"{name}/rear_wheels", w.vertices, w.faces, color=(30, 30, 30), cast_shadow=False)
    front = sc.add_frame(f"{name}/front", show_axes=False, position=(wheelbase_m, 0.0, 0.0))
    sc.add_mesh_simple(f"{name}/front/wheel", f.vertices, f.faces, color=(30, 30, 30), cast_shadow=False)
    return robot, body, front

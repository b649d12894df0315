"""Transform gizmos on the goal, each zone centre and the start pose (drag in the 3D view).

A drag event carries a pose; it becomes a scene change ``Scene -> Scene`` handed to the
``apply`` callback (the sandbox's ``update_scene(change, source="drag")``).
Events of one gizmo that arrive while the previous one is still being applied are coalesced
(only the newest pose is applied next), so a fast drag stays live on two cores.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import viser

from ispace_viz.app.draw import meshes
from ispace_viz.app.draw.target import Target
from ispace_viz.app.panels.params import replace_zone
from ispace_viz.app.support.jobs import Coalescer
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.world import Scene


def clamp_to_room(scene: Scene, x: float, y: float) -> tuple[float, float]:
    W, D = scene.room
    return float(np.clip(x, 0.0, W)), float(np.clip(y, 0.0, D))


def move_goal(scene: Scene, x: float, y: float) -> Scene:
    return replace(scene, goal=clamp_to_room(scene, x, y))


def move_zone(scene: Scene, k: int, x: float, y: float, angle: float) -> Scene:
    z = scene.obstacles[k]
    moved = SecurityEllipse(clamp_to_room(scene, x, y), z.a, z.b, float(np.arctan2(np.sin(angle), np.cos(angle))),
                            z.body_a, z.body_b)
    return replace_zone(scene, k, moved)


def move_start(scene: Scene, x: float, y: float, heading: float) -> Scene:
    return scene.with_start(*clamp_to_room(scene, x, y), heading)


class Gizmos:
    """The gizmos of the current scene (rebuilt when the zone count changes).

    Args:
        target: where the gizmos are added (the server, or one client in per-client mode).
        apply: applies a scene change, returns whether it was valid (``LiveSandbox.update_scene``
            with ``source="drag"``).
    """

    def __init__(self, target: Target, apply: Callable[[Callable[[Scene], Scene]], bool]) -> None:
        self.target = target
        self.apply = apply
        self.handles: dict[str, viser.TransformControlsHandle] = {}
        self.visible = True
        self._coalescers: dict[str, Coalescer] = {}

    def build(self, scene: Scene) -> None:
        for h in self.handles.values():
            h.remove()
        self.handles = {}
        self._add("goal", (*scene.goal, 0.05), 0.0, rotate=False)
        self._add("start", (*scene.robot.start, 0.05), scene.robot.heading, rotate=True)
        for k, z in enumerate(scene.obstacles):
            self._add(f"zone{k}", (*z.center, OBSTACLE_TOP), z.angle, rotate=True)

    def _add(self, key: str, position: tuple[float, float, float], yaw: float, rotate: bool) -> None:
        # x/y axes only: the arrows and the xy-plane handle translate on the floor, the ring turns
        # about z (a zone's angle, the start heading); only the yaw of the gizmo is used.
        h = self.target.scene.add_transform_controls(
            f"/live/gizmos/{key}", scale=0.6, active_axes=(True, True, False), disable_rotations=not rotate,
            depth_test=False, position=position, wxyz=meshes.yaw_wxyz(yaw), visible=self.visible,
        )
        self.handles[key] = h
        self._coalescers.setdefault(key, Coalescer())
        h.on_update(lambda event, key=key: self.on_drag(key, event.target.position, event.target.wxyz))

    def on_drag(self, key: str, position: np.ndarray, wxyz: np.ndarray) -> None:
        """Apply a gizmo pose (what a browser drag does; tests call it with a pose they set)."""
        x, y = float(position[0]), float(position[1])
        yaw = meshes.wxyz_yaw(wxyz)
        if key == "goal":
            fn = lambda s: move_goal(s, x, y)  # noqa: E731
        elif key == "start":
            fn = lambda s: move_start(s, x, y, yaw)  # noqa: E731
        else:
            k = int(key[4:])
            fn = lambda s: move_zone(s, k, x, y, yaw) if k < len(s.obstacles) else s  # noqa: E731
        self._coalescers.setdefault(key, Coalescer()).submit(lambda: self.apply(fn))

    def set_visible(self, visible: bool) -> None:
        self.visible = bool(visible)
        for h in self.handles.values():
            h.visible = self.visible

    def sync(self, scene: Scene) -> None:
        """Move the gizmos to the scene's poses (after a load, a reset or a slider)."""
        if len(self.handles) != 2 + len(scene.obstacles):
            self.build(scene)
            return
        self.handles["goal"].position = (*scene.goal, 0.05)
        self.handles["start"].position = (*scene.robot.start, 0.05)
        self.handles["start"].wxyz = meshes.yaw_wxyz(scene.robot.heading)
        for k, z in enumerate(scene.obstacles):
            self.handles[f"zone{k}"].position = (*z.center, OBSTACLE_TOP)
            self.handles[f"zone{k}"].wxyz = meshes.yaw_wxyz(z.angle)


OBSTACLE_TOP = meshes.OBSTACLE_HEIGHT_M + 0.05

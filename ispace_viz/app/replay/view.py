"""The three-room replay view: Sliding mode / PBG / VFB (or an encounter's predict none / default /
habit) side by side in the one 3D scene.

viser has a single viewport, so "side by side" is one copy of the room per lane laid out along x,
each under its own frame node (``/replay/room0`` …), each with its floor, walls, security zones,
goal, robot and trail — and, for an encounter (:class:`~ispace_viz.app.replay.encounter_data.EncounterRuns`),
the lane's own walkers (:class:`~ispace_viz.app.draw.walker_nodes.WalkerNodes`: body, heading, security
ellipse, the zone the robot's field was given) moving on the same timeline. The teacher's path is
ghosted (grey) into the PBG and VFB rooms. In overlay mode every lane's frame moves onto the first
room and the other rooms' furniture hides, so the paths share one room in their own colours.

Coordinates inside a room frame are the scene's own (floor = [0, W] × [0, D], z up), so a robot
node's ``position`` is exactly the recorded (x, y) of its run.
"""

from __future__ import annotations

import threading

import numpy as np
import viser

from ispace_viz.app.draw import meshes
from ispace_viz.app.draw.camera import fit_cameras
from ispace_viz.app.draw.rooms import add_robot, add_room, polyline_segments, room_gap
from ispace_viz.app.draw.target import Target
from ispace_viz.app.draw.walker_nodes import WalkerNodes
from ispace_viz.app.replay.data import ReplayRuns, pose_at, row_at
from ispace_viz.core.world import Scene

Array = np.ndarray

#: Colour of each run's robot, trail and path (RGB); the legend uses the same names.
COLORS: dict[str, tuple[int, int, int]] = {"teacher": (37, 99, 235), "pbg": (234, 88, 12), "vfb": (22, 163, 74),
                                           "none": (71, 85, 105), "default": (124, 58, 237), "habit": (13, 148, 136)}
COLOR_NAMES: dict[str, str] = {"teacher": "blue", "pbg": "orange", "vfb": "green", "none": "slate",
                               "default": "violet", "habit": "teal"}
GHOST = (150, 150, 160)
#: Outlines of the live scene's zones and goal drawn into a stale replay's rooms.
LIVE_NOW = (200, 40, 200)
#: Robot body colour while its recorded clearance is negative (inside a security ellipse), as live.
INSIDE_ZONE = (220, 38, 38)
#: At most this many recorded points per trail update (the trail is sent at every timeline step).
TRAIL_POINTS = 300


def live_outline_segments(scene: Scene, z: float = 0.02) -> Array:
    """Line segments of a scene's security ellipses and goal circle (the "live scene now" overlay)."""
    parts = [meshes.ellipse_outline_segments(e, z, 72) for e in scene.obstacles]
    theta = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    ring = np.column_stack([np.cos(theta), np.sin(theta)]) * max(scene.goal_tolerance, 0.08) + np.asarray(scene.goal)
    parts.append(meshes.closed_outline_segments(ring, z))
    return np.concatenate(parts).astype(np.float32)


def _tint(rgb: tuple[int, int, int], amount: float) -> tuple[int, int, int]:
    return tuple(int(round(c + (255 - c) * amount)) for c in rgb)  # type: ignore[return-value]


class ReplayView:
    """Scene nodes of the replay under one root; :meth:`show`, :meth:`set_time`, :meth:`set_overlay`.

    Thread-safe: the playback thread and GUI callbacks both call :meth:`set_time`.
    """

    def __init__(self, target: Target | viser.ViserServer, root: str = "/replay") -> None:
        self.target = target if isinstance(target, Target) else Target(target)
        self.root = root
        self.runs: ReplayRuns | None = None  # or an EncounterRuns: the same lane interface
        self.overlay = False
        self.visible = False
        self.t_s = 0.0
        self.frames: dict[str, viser.FrameHandle] = {}
        self.furniture: dict[str, viser.FrameHandle] = {}
        self.robots: dict[str, viser.FrameHandle] = {}
        self.bodies: dict[str, viser.MeshHandle] = {}
        self.front_wheels: dict[str, viser.FrameHandle] = {}
        self.trails: dict[str, viser.LineSegmentsHandle] = {}
        self.paths: dict[str, viser.LineSegmentsHandle] = {}
        self.ghosts: dict[str, viser.LineSegmentsHandle] = {}
        self.labels: dict[str, viser.LabelHandle] = {}
        #: Each lane's walkers (encounter replays only).
        self.walkers: dict[str, WalkerNodes] = {}
        self.stale_label: viser.LabelHandle | None = None
        self.live_outlines: dict[str, viser.LineSegmentsHandle] = {}
        #: The pose (x m, y m, heading rad) each robot was last put at, in its room's frame.
        self.poses: dict[str, tuple[float, float, float]] = {}
        self._root_frame: viser.FrameHandle | None = None
        self._trail_keep: dict[str, Array] = {}
        self._lock = threading.RLock()

    # -- layout -------------------------------------------------------------------------------
    room_gap = staticmethod(room_gap)

    def room_offset(self, index: int) -> Array:
        """World position (x, y, z) of room `index`'s frame in side-by-side mode, m."""
        assert self.runs is not None
        w = self.runs.scene.room[0] + self.room_gap(self.runs.scene)
        return np.array([index * w, 0.0, 0.0])

    def extent(self) -> tuple[Array, Array]:
        """(min corner, max corner) of what is shown, world metres (for the camera)."""
        assert self.runs is not None
        W, D = self.runs.scene.room
        n = 1 if self.overlay else len(self.runs.lanes)
        return np.array([0.0, 0.0, 0.0]), self.room_offset(n - 1) + np.array([W, D, 0.0])

    # -- building -----------------------------------------------------------------------------
    def clear(self) -> None:
        with self._lock:
            if self._root_frame is not None:
                self._root_frame.remove()
            self._root_frame = None
            for d in (self.frames, self.furniture, self.robots, self.bodies, self.front_wheels, self.trails,
                      self.paths, self.ghosts, self.live_outlines,
                      self.labels, self.poses, self._trail_keep, self.walkers):
                d.clear()
            self.runs = None
            self.stale_label = None

    def show(self, runs: ReplayRuns) -> None:
        """Build the three rooms for these runs (replacing any previous replay), at t = 0."""
        with self._lock, self.target.atomic():
            self.clear()
            self.runs = runs
            sc = self.target.scene
            self._root_frame = sc.add_frame(self.root, show_axes=False, visible=self.visible)
            first = runs.lanes[0][0]
            ref_xy = np.stack([runs.run(first).x, runs.run(first).y], -1)
            for i, (key, label) in enumerate(runs.lanes):
                traj = runs.run(key)
                base = f"{self.root}/room{i}"
                self.frames[key] = sc.add_frame(base, show_axes=False, position=self.room_offset(i))
                self.furniture[key] = self._add_room(f"{base}/room", runs.scene)
                W, D = runs.scene.room
                self.labels[key] = sc.add_label(f"{base}/room/label", label, position=(W / 2, D + 0.25, 0.05),
                                                anchor="bottom-center", font_screen_scale=1.4)
                if first == "teacher" and key != first:
                    self.ghosts[key] = sc.add_line_segments(f"{base}/room/teacher_ghost",
                                                            polyline_segments(ref_xy, 0.025), GHOST,
                                                            thickness=2.0, thickness_units="screen")
                xy = np.stack([traj.x, traj.y], -1)
                self.paths[key] = sc.add_line_segments(f"{base}/path", polyline_segments(xy, 0.03),
                                                       _tint(COLORS[key], 0.6), thickness=2.0,
                                                       thickness_units="screen")
                self.trails[key] = sc.add_line_segments(f"{base}/trail", polyline_segments(xy[:1], self._z(key)),
                                                        COLORS[key], thickness=4.0, thickness_units="screen")
                self._add_robot(f"{base}/robot", key, runs.scene.robot.wheelbase)
                stride = max(1, int(np.ceil(len(traj) / TRAIL_POINTS)))
                self._trail_keep[key] = np.arange(0, len(traj), stride)
                if runs.scene.walkers and runs.walkers_at(key, 0.0) is not None:
                    self.walkers[key] = WalkerNodes(self.target, f"{base}/walkers")
                    self.walkers[key].build(runs.scene.walkers)
            self.stale_label = sc.add_label(f"{self.root}/stale", "", anchor="top-center", visible=False,
                                            font_screen_scale=1.3)
            self._apply_overlay()
            self.set_time(0.0)

    def _add_room(self, name: str, scene: Scene) -> viser.FrameHandle:
        return add_room(self.target, name, scene)

    def _add_robot(self, name: str, key: str, wheelbase_m: float) -> None:
        """The sandbox's tricycle in the run's colour; the front wheel turns by the recorded θ."""
        self.robots[key], self.bodies[key], self.front_wheels[key] = add_robot(self.target, name, COLORS[key],
                                                                               wheelbase_m)

    def _z(self, key: str) -> float:
        """Trail height per run, m (distinct, so overlaid trails do not z-fight)."""
        return 0.04 + 0.006 * [k for k, _ in self.runs.lanes].index(key)

    # -- updates ------------------------------------------------------------------------------
    def set_time(self, t_s: float) -> None:
        """Put every robot (and every lane's walkers) at its recorded pose at t_s and draw its trail
        up to there."""
        with self._lock:
            if self.runs is None:
                return
            self.t_s = float(t_s)
            with self.target.atomic():
                for key, _ in self.runs.lanes:
                    traj = self.runs.run(key)
                    x, y, phi = (float(v[0]) for v in pose_at(traj, self.t_s))
                    self.poses[key] = (x, y, phi)
                    robot = self.robots[key]
                    robot.position = (x, y, 0.0)
                    robot.wxyz = meshes.yaw_wxyz(phi)
                    k = row_at(traj, self.t_s)
                    theta = float(traj.theta[k])
                    self.front_wheels[key].wxyz = meshes.yaw_wxyz(theta if np.isfinite(theta) else 0.0)
                    inside = self.runs.overlapping(key, k)
                    self.bodies[key].color = INSIDE_ZONE if inside else COLORS[key]
                    keep = self._trail_keep[key]
                    idx = keep[keep <= k]
                    xy = np.vstack([np.stack([traj.x[idx], traj.y[idx]], -1), [[x, y]]])
                    self.trails[key].points = polyline_segments(xy, self._z(key))
                    if key in self.walkers:
                        self.walkers[key].update(*self.runs.walkers_at(key, self.t_s),
                                                 guesses=self.runs.walker_guesses(key))

    def set_overlay(self, overlay: bool) -> None:
        """Overlay mode: every lane in the first room, distinct colours, no ghost."""
        with self._lock:
            self.overlay = bool(overlay)
            if self.runs is not None:
                with self.target.atomic():
                    self._apply_overlay()

    def _apply_overlay(self) -> None:
        lanes = self.runs.lanes
        for i, (key, _) in enumerate(lanes):
            self.frames[key].position = self.room_offset(0 if self.overlay else i)
            if i > 0:
                self.furniture[key].visible = not self.overlay
        legend = " · ".join(f"{COLOR_NAMES[k]}: {lab}" for k, lab in lanes)
        self.labels[lanes[0][0]].text = f"Overlay — {legend}" if self.overlay else lanes[0][1]
        lo, hi = self.extent()
        self.stale_label.position = ((lo[0] + hi[0]) / 2, -0.3, 0.05)

    def set_visible(self, visible: bool) -> None:
        with self._lock:
            self.visible = bool(visible)
            if self._root_frame is not None:
                self._root_frame.visible = self.visible

    def set_stale(self, message: str | None, live: Scene | None = None) -> None:
        """Show (or clear) a stale warning under the rooms; with ``live``, draw the live scene's
        zones and goal (magenta outlines) into every room, so what changed is visible."""
        with self._lock:
            if self.stale_label is None or self.runs is None:
                return
            self.stale_label.text = message or ""
            self.stale_label.visible = bool(message)
            with self.target.atomic():
                for i, (key, _) in enumerate(self.runs.lanes):
                    name = f"{self.root}/room{i}/room/live_now"
                    if message and live is not None:
                        self.live_outlines[key] = self.target.scene.add_line_segments(
                            name, live_outline_segments(live), LIVE_NOW, thickness=2.0, thickness_units="screen")
                    elif key in self.live_outlines:
                        self.live_outlines.pop(key).remove()

    def world_pose(self, key: str) -> Array:
        """World (x, y) of a robot: its room frame's offset plus its pose in the room."""
        x, y, _ = self.poses[key]
        return np.asarray(self.frames[key].position)[:2] + np.array([x, y])

    def fit_cameras(self) -> None:
        """Point the target's camera(s) (and, shared, new clients') at the rooms shown."""
        if self.runs is None:
            return
        lo, hi = self.extent()
        fit_cameras(self.target, lo, hi)

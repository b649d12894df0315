"""The live 3D view: maps scene, field and robot state onto viser scene handles, nothing more.

Everything lives under one frame ``/live`` (so :meth:`LiveView.set_visible` hides it all).
Fast layers (arrows, zone outlines and bodies, saddles, goal) are sent in the caller's thread;
the slow ones (gradient lines, equidistant line and band, ~20–400 ms) by a worker thread that
always works on the newest field only, so dragging stays live.
"""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass

import numpy as np
import viser

from ispace_viz.app.draw import layers, legend, meshes
from ispace_viz.app.draw.colors import (
    BAND_COLOR,
    EQ_LINE_COLOR,
    GOAL_COLOR,
    OBSTACLE_COLOR,
    ROBOT_ALARM_COLOR,
    ROBOT_COLOR,
    SADDLE_COLOR,
    SCAN_COLOR,
    START_COLOR,
    STREAM_COLOR,
    TRAIL_COLOR,
    WALL_MARGIN_COLOR,
)
from ispace_viz.app.draw.target import Target
from ispace_viz.app.live.field_cache import SHARED, FieldCache
from ispace_viz.app.live.trail import Trail
from ispace_viz.app.support.jobs import NewestOnly
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.world import Scene

log = logging.getLogger(__name__)

#: The robot's pose is re-sent when it moved more than this (m) or turned more than this (rad, 0.06°;
#: the front wheel likewise): at the sandbox's zoom that is under a tenth of a pixel.
POSE_STEP_M = 1e-4
TURN_STEP_RAD = 1e-3

LAYERS = ("arrows", "streamlines", "equidistant", "saddles", "trail", "scan")


@dataclass
class ZoneNodes:
    outline: viser.LineSegmentsHandle
    body: viser.MeshHandle
    saddle: viser.IcosphereHandle
    label: viser.LabelHandle


class LiveView:
    """Scene handles of the sandbox. Call :meth:`build` for each new scene.

    Args:
        target: where the nodes go (the server, or one client in per-client mode).
        cache: where computed field layers are shared with the other sessions.
    """

    def __init__(self, target: Target, cache: FieldCache = SHARED) -> None:
        self.target = target
        self.cache = cache
        self.root = target.scene.add_frame("/live", show_axes=False)
        self.visible = {name: name not in ("scan",) for name in LAYERS}
        self.arrow_density = 30
        self.color_mode = "magnitude"
        self.zones: list[ZoneNodes] = []
        self._shown_zones: tuple = ()  # the zones the outline/body nodes currently show
        # The node handles (robot, zones, layers) are replaced by build() on one thread while the loop
        # updates them on another: ``nodes`` guards every replacement and every write. Lock order:
        # nodes → _send_lock → the target's atomic() batch (so callers take ``nodes`` first).
        self.nodes = threading.RLock()
        self._send_lock = threading.Lock()
        self._sent_version = -1
        self._slow = NewestOnly("ispace-viz-layers", self._send_slow)
        self.arrows: viser.LineSegmentsHandle | None = None
        self.streamlines: viser.LineSegmentsHandle | None = None
        self.eq_line: viser.LineSegmentsHandle | None = None
        self.band: viser.LineSegmentsHandle | None = None
        self.last_reached: np.ndarray = np.zeros(0, bool)
        self.trail: Trail | None = None

    # ---- building -------------------------------------------------------------------------
    def build(self, scene: Scene, field: NavigationField, version: int) -> None:
        """(Re)create every node for a scene (new room size, new zone count, new robot)."""
        with self.nodes:
            sc = self.target.scene
            W, D = scene.room
            floor = meshes.floor_mesh(scene.room)
            sc.add_mesh_simple("/live/room/floor", floor.vertices, floor.faces, color=(236, 236, 230),
                               receive_shadow=0.3, cast_shadow=False)
            walls = meshes.wall_mesh(scene.room)
            sc.add_mesh_simple("/live/room/walls", walls.vertices, walls.faces, color=(150, 155, 170))
            sc.add_grid("/live/room/grid", W, D, position=(W / 2, D / 2, 0.001), cell_size=0.5, section_size=1.0,
                        cell_color=(215, 215, 210), section_color=(180, 180, 175), shadow_opacity=0.0)
            # the walls' security margin (docs/maths.md §Walls): dashed lines ℓ, boundaries of the field
            # like the zones
            sc.add_line_segments("/live/room/wall_margin", _nonempty(layers.wall_margin_segments(field)),
                                 WALL_MARGIN_COLOR, thickness=2.0, thickness_units="screen")
            self.goal = sc.add_cylinder("/live/goal", radius=max(scene.goal_tolerance, 0.08), height=0.03,
                                        color=GOAL_COLOR, position=(*scene.goal, 0.015), cast_shadow=False)
            sc.add_icosphere("/live/goal/flag", radius=0.07, color=GOAL_COLOR, position=(0.0, 0.0, 0.25))
            self._build_zones(scene, field)
            self._build_robot(scene)
            if self.trail is not None:
                self.trail.remove()
            self.trail = Trail(sc, "/live/trail", TRAIL_COLOR, self.visible["trail"])
            self.scan = sc.add_line_segments("/live/scan", np.zeros((1, 2, 3)), SCAN_COLOR,
                                             thickness=1.0, thickness_units="screen", visible=self.visible["scan"])
            self.start = sc.add_line_segments("/live/start", self._start_marker(scene), START_COLOR,
                                              thickness=2.0, thickness_units="screen")
            self._build_scale(scene)
            with self._send_lock:
                self._sent_version = -1
            self.arrows = None
            self.update_field(scene, field, version)
            for name in ("streamlines", "eq_line", "band"):
                old = getattr(self, name)
                if old is not None:
                    old.remove()
                    setattr(self, name, None)
            self.request_slow(scene, field, version)

    def _build_scale(self, scene: Scene) -> None:
        """Metre ticks along the front and left walls (labels in the scene: they are in every
        picture); the legend picture is (re)drawn with the slow layers."""
        sc = self.target.scene
        sc.add_frame("/live/scale", show_axes=False)
        segs, labels = legend.tick_marks(scene.room)
        sc.add_line_segments("/live/scale/ticks", segs, (60, 60, 70), thickness=2.0, thickness_units="screen")
        for i, (text, at) in enumerate(labels):
            sc.add_label(f"/live/scale/label{i}", text, position=at, font_size_mode="scene",
                         font_scene_height=legend.TICK_TEXT_M, anchor="top-center" if at[1] < 0 and at[0] >= 0
                         else "center-right")
        self._legend_key = None
        self.legend_rows: tuple[legend.Row, ...] = ()

    def _send_legend(self, scene: Scene, field: NavigationField) -> None:
        """The legend picture for the layers shown now (redrawn only when its rows change)."""
        rows = legend.layer_rows(scene, field, self.visible, self.color_mode)
        key = (rows, scene.room, scene.name)
        if key == self._legend_key:
            return
        image = legend.legend_image(rows, f"Legend — {scene.name}")
        x0, y_top, width = legend.legend_rects(scene.room)["layers"]
        depth = width * image.shape[0] / image.shape[1]
        with self.nodes:
            self.target.scene.add_image("/live/legend", image, width, depth, format="png",
                                        position=(x0 + width / 2, y_top - depth / 2, 0.004),
                                        cast_shadow=False, receive_shadow=False)
            self._legend_key, self.legend_rows = key, rows

    def _build_zones(self, scene: Scene, field: NavigationField) -> None:
        for z in self.zones:
            for h in (z.outline, z.body, z.saddle, z.label):
                h.remove()
        self.zones = []
        sc = self.target.scene
        for k, zone in enumerate(scene.obstacles):
            color = tuple(int(c) for c in layers.ZONE_PALETTE[k % len(layers.ZONE_PALETTE)])
            outline = sc.add_line_segments(f"/live/zones/{k}/outline", meshes.ellipse_outline_segments(zone), color,
                                           thickness=3.0, thickness_units="screen")
            m = meshes.obstacle_mesh(zone)
            body = sc.add_mesh_simple(f"/live/zones/{k}/body", m.vertices, m.faces, color=OBSTACLE_COLOR)
            saddle = sc.add_icosphere(f"/live/zones/{k}/saddle", radius=0.06, color=SADDLE_COLOR,
                                      visible=self.visible["saddles"])
            label = sc.add_label(f"/live/zones/{k}/label", f"zone {k}", position=self._label_at(zone),
                                 anchor="bottom-center", font_screen_scale=0.8)
            self.zones.append(ZoneNodes(outline, body, saddle, label))
        self._shown_zones = tuple(scene.obstacles)

    def _build_robot(self, scene: Scene) -> None:
        sc = self.target.scene
        parts = meshes.robot_parts(scene.robot.wheelbase)
        self.robot = sc.add_frame("/live/robot", show_axes=False, position=(*scene.robot.start, 0.0),
                                  wxyz=meshes.yaw_wxyz(scene.robot.heading))
        b = parts["body"]
        self.robot_body = sc.add_mesh_simple("/live/robot/body", b.vertices, b.faces, color=ROBOT_COLOR)
        w = parts["rear_wheels"]
        sc.add_mesh_simple("/live/robot/rear_wheels", w.vertices, w.faces, color=(30, 30, 30))
        self.front = sc.add_frame("/live/robot/front", show_axes=False, position=(scene.robot.wheelbase, 0.0, 0.0))
        f = parts["front_wheel"]
        sc.add_mesh_simple("/live/robot/front/wheel", f.vertices, f.faces, color=(30, 30, 30))
        self._robot_wheelbase = scene.robot.wheelbase
        self._alarm = False
        self._sent_pose = [*scene.robot.start, scene.robot.heading, 0.0]  # x, y, φ, θ the browser shows

    @staticmethod
    def _label_at(zone) -> tuple[float, float, float]:
        """Above the obstacle, so the zone number links the 3D view to the Obstacles dropdown."""
        return (zone.center[0], zone.center[1], meshes.OBSTACLE_HEIGHT_M + 0.15)

    @staticmethod
    def _start_marker(scene: Scene) -> np.ndarray:
        x, y = scene.robot.start
        h = scene.robot.heading
        tri = np.array([[0.35, 0.0], [-0.15, 0.15], [-0.15, -0.15]])
        c, s = np.cos(h), np.sin(h)
        pts = tri @ np.array([[c, s], [-s, c]]) + [x, y]
        return meshes.closed_outline_segments(pts, 0.01)

    # ---- updates --------------------------------------------------------------------------
    def update_field(self, scene: Scene, field: NavigationField, version: int) -> bool:
        """Arrows, zones, saddles, goal and start marker for a new field; skipped if outdated.

        Returns:
            True if this version was sent (False: a newer one already was).
        """
        pts, cols = self._arrows(scene, field) if self.visible["arrows"] else (None, None)
        saddles = field.saddles()
        with self.nodes, self._send_lock:
            if version < self._sent_version:
                return False
            self._sent_version = version
            with self.target.atomic():
                if pts is not None:
                    if self.arrows is None or self.arrows.points.shape != pts.shape:
                        self.arrows = self.target.scene.add_line_segments(
                            "/live/field/arrows", pts, cols, thickness=1.5, thickness_units="screen")
                    else:
                        self.arrows.points = pts
                        self.arrows.colors = cols
                if self.arrows is not None:
                    self.arrows.visible = self.visible["arrows"]
                if len(self.zones) != len(scene.obstacles):
                    self._build_zones(scene, field)
                    self._shown_zones = tuple(scene.obstacles)
                for k, (zone, nodes) in enumerate(zip(scene.obstacles, self.zones, strict=True)):
                    if k >= len(self._shown_zones) or self._shown_zones[k] != zone:
                        nodes.outline.points = meshes.ellipse_outline_segments(zone)
                        nodes.body.vertices = meshes.obstacle_mesh(zone).vertices.astype(np.float32)
                        nodes.label.position = self._label_at(zone)
                    sx, sy = saddles[k]
                    ok = bool(np.isfinite(sx) and np.isfinite(sy))
                    nodes.saddle.position = (sx, sy, 0.06) if ok else (0.0, 0.0, -1.0)
                    nodes.saddle.visible = self.visible["saddles"] and ok
                self.goal.position = (*scene.goal, 0.015)
                self._shown_zones = tuple(scene.obstacles)
                self.start.points = self._start_marker(scene)
                if abs(self._robot_wheelbase - scene.robot.wheelbase) > 1e-9:
                    self._build_robot(scene)
        return True

    def _arrows(self, scene: Scene, field: NavigationField) -> tuple[np.ndarray, np.ndarray]:
        """The arrows of a field: shared through the cache; among walkers (a field rebuilt from
        moving zones, never seen twice) computed directly."""
        if scene.walkers:
            return layers.compute_arrow_segments(field, scene.room, self.arrow_density, self.color_mode, memo=False)
        return self.cache.arrows(scene, field, self.arrow_density, self.color_mode)

    def update_robot(self, x: float, y: float, phi: float, theta: float, inside_zone: bool) -> None:
        """Pose of the tricycle (θ turns the front wheel); red while inside a security ellipse.
        Call it (and :meth:`update_trail`, :meth:`update_scan`) holding :attr:`nodes`."""
        # A part is sent only when it moved by more than the eye can see (POSE_STEP_M, TURN_STEP_RAD
        # from what the browser shows): viser's own check costs more than the comparison, and a
        # robot driving straight or stopped sends nothing (issue 23).
        sent = self._sent_pose
        if abs(x - sent[0]) > POSE_STEP_M or abs(y - sent[1]) > POSE_STEP_M:
            self.robot.position = (x, y, 0.0)
            sent[0], sent[1] = x, y
        if abs(math.remainder(phi - sent[2], math.tau)) > TURN_STEP_RAD:
            self.robot.wxyz = meshes.yaw_wxyz(phi)
            sent[2] = phi
        theta = theta if math.isfinite(theta) else 0.0
        if abs(theta - sent[3]) > TURN_STEP_RAD:
            self.front.wxyz = meshes.yaw_wxyz(theta)
            sent[3] = theta
        if inside_zone != self._alarm:
            self._alarm = inside_zone
            self.robot_body.color = ROBOT_ALARM_COLOR if inside_zone else ROBOT_COLOR

    def update_trail(self, xs: np.ndarray, ys: np.ndarray) -> None:
        """The path driven so far (≤ 1500 segments; only its newest part is sent, see
        :class:`~ispace_viz.app.live.trail.Trail`)."""
        self.trail.update(xs, ys)

    def update_scan(self, seg: np.ndarray | None) -> None:
        if seg is not None:
            self.scan.points = seg

    def set_layer_visible(self, name: str, visible: bool) -> None:
        with self.nodes:
            self._set_layer_visible(name, visible)

    def _set_layer_visible(self, name: str, visible: bool) -> None:
        self.visible[name] = bool(visible)
        handles = {"arrows": [self.arrows], "streamlines": [self.streamlines], "equidistant": [self.eq_line, self.band],
                   "saddles": [z.saddle for z in self.zones], "trail": [self.trail], "scan": [self.scan]}[name]
        for h in handles:
            if h is not None:
                h.visible = bool(visible)

    def set_visible(self, visible: bool) -> None:
        self.root.visible = bool(visible)

    # ---- slow layers ----------------------------------------------------------------------
    def request_slow(self, scene: Scene, field: NavigationField, version: int) -> None:
        self._slow.request(version, scene, field)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until the slow layers of the newest field were sent (tests, screenshots)."""
        return self._slow.wait_idle(timeout)

    def stop(self) -> None:
        self._slow.stop()

    def _send_slow(self, scene: Scene, field: NavigationField, version: int) -> None:
        sc = self.target.scene
        if self.visible["streamlines"]:
            seg, reached = (layers.compute_streamline_segments(field, scene.room) if scene.walkers
                            else self.cache.streamlines(scene, field))
            if self._slow.outdated(version):
                return
            self.last_reached = reached
            with self.nodes:
                self.streamlines = sc.add_line_segments("/live/field/streamlines", _nonempty(seg), STREAM_COLOR,
                                                        thickness=1.2, thickness_units="screen")
        if self.visible["equidistant"]:
            line, band = (layers.equidistant_line_segments(field, scene.room) if scene.walkers
                          else self.cache.equidistant(scene, field))
            if self._slow.outdated(version):
                return
            with self.nodes:
                self.eq_line = sc.add_line_segments("/live/field/equidistant", _nonempty(line), EQ_LINE_COLOR,
                                                    thickness=3.0, thickness_units="screen")
                self.band = sc.add_line_segments("/live/field/boundary_layer", _nonempty(band), BAND_COLOR,
                                                 thickness=1.5, thickness_units="screen")
        if not self._slow.outdated(version):
            self._send_legend(scene, field)


def _nonempty(seg: np.ndarray) -> np.ndarray:
    """viser needs at least one segment: an empty layer becomes one zero-length segment below the floor."""
    return seg if seg.shape[0] else np.full((1, 2, 3), -1.0, np.float32)


#END

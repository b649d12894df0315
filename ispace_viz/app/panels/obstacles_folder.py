"""The Obstacles folder: the zone picker, the selected zone's a, b and angle, Add / Remove zone."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import viser

from ispace_viz.app.panels import params as P
from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distances
from ispace_viz.core.world import Scene


def free_spot(scene: Scene, axes: tuple[float, float]) -> tuple[float, float]:
    """A centre for a new zone: the grid point farthest from zones, walls, the robot and the goal."""
    W, D = scene.room
    gx, gy = np.meshgrid(np.linspace(0.1 * W, 0.9 * W, 25), np.linspace(0.1 * D, 0.9 * D, 25))
    pts = np.stack([gx.ravel(), gy.ravel()], -1)
    clear = np.minimum.reduce([pts[:, 0], W - pts[:, 0], pts[:, 1], D - pts[:, 1]]) - max(axes)
    for p in (scene.goal, scene.robot.start):
        clear = np.minimum(clear, np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1]) - max(axes) - 0.3)
    if scene.obstacles:
        d, _ = signed_distances(pts, EllipseArrays.of(scene.obstacles))
        clear = np.minimum(clear, d.min(1) - max(axes))
    best = pts[int(np.argmax(clear))]
    return float(best[0]), float(best[1])


def zone_names(scene: Scene) -> tuple[str, ...]:
    return tuple(f"zone {k}" for k in range(len(scene.obstacles))) or ("(no zones)",)


class ObstaclesFolder:
    """The Obstacles folder of one sandbox (its zone sliders in :attr:`sliders`; :attr:`folder`
    is the handle the Walkers folder is placed after)."""

    def __init__(self, gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute) -> None:
        self.app = app
        self.gate = gate
        self.mute = mute
        scene = app.scene
        self.sliders: dict[str, viser.GuiSliderHandle] = {}
        with gui.add_folder("Obstacles", expand_by_default=False) as self.folder:
            self.zone_pick = gui.add_dropdown("Zone", zone_names(scene), hint="the zone the sliders edit",
                                              visible=bool(scene.obstacles))
            for zp in P.ZONE_PARAMS:
                h = zp.slider(gui, zp.get(scene.obstacles[0]) if scene.obstacles else zp.lo,
                              visible=bool(scene.obstacles))
                h.on_update(mute.guard(lambda _, zp=zp, h=h: self._set_zone_param(zp, h)))
                self.sliders[zp.key] = h
            self.add_zone = gui.add_button("Add zone", icon=viser.Icon.PLUS)
            self.remove_zone = gui.add_button("Remove zone", icon=viser.Icon.TRASH, visible=bool(scene.obstacles))
        self.zone_pick.on_update(mute.guard(lambda _: self._pick_zone()))
        self.add_zone.on_click(lambda _: self._add_zone())
        self.remove_zone.on_click(lambda _: self._remove_zone())

    def selected_zone(self) -> int | None:
        v = str(self.zone_pick.value)
        return int(v.split()[1]) if v.startswith("zone ") else None

    # ---- callbacks -----------------------------------------------------------------------------
    def _set_zone_param(self, zp: Control, h: viser.GuiSliderHandle) -> None:
        k = self.selected_zone()
        if k is None:
            return
        value = zp.admit(self.gate, h, lambda: zp.clip(zp.get(self.app.scene.obstacles[k])))
        if value is None:
            return
        if self.app.update_scene(lambda s: zp.put(s, k, value) if k < len(s.obstacles) else s):
            self.sync_zone_sliders(self.app.scene)  # a > b normalisation may have swapped the axes

    def _pick_zone(self) -> None:
        if self.gate.choice(self.zone_pick, "Zone", lambda: self.zone_pick.options[0]) is not None:
            self.sync_zone_sliders(self.app.scene)

    def _add_zone(self) -> None:
        scene = self.app.scene
        axes = (0.6, 0.35)
        zone = SecurityEllipse.make(free_spot(scene, axes), axes, 0.0)
        if self.app.update_scene(lambda s: replace(s, obstacles=(*s.obstacles, zone))):
            new = self.app.scene
            self.sync_zone_list(new, select=len(new.obstacles) - 1)

    def _remove_zone(self) -> None:
        k = self.selected_zone()
        if k is None:
            return
        if self.app.update_scene(lambda s: replace(s, obstacles=s.obstacles[:k] + s.obstacles[k + 1:])):
            new = self.app.scene
            self.sync_zone_list(new, select=max(0, k - 1))

    # ---- scene → GUI ---------------------------------------------------------------------------
    def sync_zone_list(self, scene: Scene, select: int = 0) -> None:
        with self.mute():
            names = zone_names(scene)
            self.zone_pick.options = names
            self.zone_pick.value = names[min(select, len(names) - 1)]
            self.remove_zone.visible = bool(scene.obstacles)
            self.zone_pick.visible = bool(scene.obstacles)
        self.sync_zone_sliders(scene)

    def sync_zone_sliders(self, scene: Scene) -> None:
        k = self.selected_zone()
        with self.mute():
            for zp in P.ZONE_PARAMS:
                h = self.sliders[zp.key]
                h.visible = k is not None and k < len(scene.obstacles)  # no zone: nothing for a, b, γ to edit
                if h.visible:
                    h.value = zp.clip(zp.get(scene.obstacles[k]))

    def sync_values(self, scene: Scene) -> None:
        """The selected zone's sliders that differ from the scene (call muted)."""
        k = self.selected_zone()
        if k is not None and k < len(scene.obstacles):
            for zp in P.ZONE_PARAMS:
                v = zp.clip(zp.get(scene.obstacles[k]))
                if abs(float(self.sliders[zp.key].value) - v) > 1e-9:
                    self.sliders[zp.key].value = v

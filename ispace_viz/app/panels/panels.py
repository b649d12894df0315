"""The sandbox's GUI folders, generated from the parameter tables of :mod:`ispace_viz.app.panels.params`.

Folders: Scene, Simulation, Status, Field, Obstacles, Robot & controller, View, Plots. Every
control maps a GUI event onto one call of the :class:`SandboxControls` it was given (the
sandbox app provides them); values are written back from the scene (``sync_from_scene``) with
the callbacks muted in that thread.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Protocol

import numpy as np
import viser

from ispace_viz.app.draw.camera import look_from_above, look_from_front
from ispace_viz.app.draw.layers import COLOR_MODES
from ispace_viz.app.draw.target import Target
from ispace_viz.app.panels import params as P
from ispace_viz.app.panels.plots import Plots
from ispace_viz.app.support import gate
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import MutedCallbacks
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distances
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene


class SandboxControls(Protocol):
    """What the panels use of the sandbox (``SandboxApp`` provides it)."""

    target: Target
    scenes_dir: Path
    test_mode: bool
    time_scale: float
    loop: bool

    @property
    def scene(self) -> Scene: ...
    @property
    def playing(self) -> bool: ...
    def pause(self) -> None: ...
    def resume(self) -> None: ...
    def step_once(self) -> None: ...
    def reset(self) -> None: ...
    def update_scene(self, change: Callable[[Scene], Scene]) -> bool: ...
    def load_path(self, path: str | Path) -> bool: ...
    def load_text(self, text: str, source: str) -> bool: ...
    def reload(self) -> None: ...
    def reset_to_file(self) -> None: ...
    def scene_toml(self) -> tuple[str, str]: ...
    def set_gizmos_visible(self, visible: bool) -> None: ...
    def set_loop(self, on: bool) -> None: ...
    def set_layer_visible(self, key: str, visible: bool) -> None: ...
    def set_arrow_style(self, density: int | None = None, color_mode: str | None = None) -> None: ...


def scene_files(scenes_dir: Path) -> dict[str, Path]:
    """Name → path of the ``*.toml`` files of the scenes folder, sorted by name."""
    return {p.stem: p for p in sorted(Path(scenes_dir).glob("*.toml"))}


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


class Panels(MutedCallbacks):
    """All GUI folders of one sandbox.

    Args:
        app: the sandbox controls the GUI events call.
        layer_visible: initial visibility of the field layers ("arrows", "streamlines",
            "equidistant", "saddles").
    """

    def __init__(self, app: SandboxControls, layer_visible: dict[str, bool]) -> None:
        self.app = app
        self._muted = threading.local()
        gui = app.target.gui
        scene = app.scene
        self.sliders: dict[str, viser.GuiSliderHandle] = {}
        #: every value from the browser passes this gate (range, type, finiteness) first
        self.gate = GuiGate(self.muted, lambda line: self.set_scene_message(line))

        with gui.add_folder("Scene"):
            files = scene_files(app.scenes_dir)
            names = tuple(files) or ("(no scene files)",)
            current = Path(scene.source).stem if Path(scene.source).stem in files else names[0]
            self.scene_dropdown = gui.add_dropdown("Scene file", names, initial_value=current,
                                                   hint=f"scenes in {app.scenes_dir}")
            self.reload_button = gui.add_button("Reload scene", hint="read the current scene file again")
            self.upload = gui.add_upload_button("Upload .toml", icon=viser.Icon.UPLOAD, mime_type=".toml")
            self.download = gui.add_button("Download scene .toml", icon=viser.Icon.DOWNLOAD,
                                           hint="the current scene with every slider and drag applied")
            self.scene_message = gui.add_markdown("")
        self.scene_dropdown.on_update(self._muted_cb(lambda _: self._select_scene()))
        self.reload_button.on_click(lambda _: self.app.reload())
        self.upload.on_upload(lambda _: self._uploaded())
        self.download.on_click(self._download)

        with gui.add_folder("Simulation"):
            self.play_button = gui.add_button("Pause" if app.playing else "Play", icon=viser.Icon.PLAYER_PLAY)
            self.step_button = gui.add_button("Step dt", hint="advance one fixed step")
            self.reset_button = gui.add_button("Reset", icon=viser.Icon.REFRESH,
                                               hint="start over from the start pose (also clears an error)")
            self.time_scale = P.TIME_SCALE.slider(gui)
            self._param_sliders(P.SIM_PARAMS, scene)
            self.loop = gui.add_checkbox("Loop", app.loop, hint="start a finished run over a moment after it ends")
        self.loop.on_update(self._muted_cb(lambda _: self._toggle_loop()))
        self.play_button.on_click(lambda _: self.app.pause() if self.app.playing else self.app.resume())
        self.step_button.on_click(lambda _: self.app.step_once())
        self.reset_button.on_click(lambda _: self.app.reset())
        self.time_scale.on_update(self._muted_cb(lambda _: self._set_time_scale()))

        with gui.add_folder("Status"):
            self.status = gui.add_markdown("")

        with gui.add_folder("Field"):
            self.q_mode = gui.add_dropdown("q mode", ("auto", "manual"),
                                           initial_value="auto" if scene.field.q is None else "manual",
                                           hint="auto: equivalent point placement per zone (no gradient line enters)")
            self._param_sliders(P.FIELD_PARAMS, scene)
            self.field_info = gui.add_markdown("")
            self.show = {}
            for key, label in (("arrows", "Show arrows"), ("streamlines", "Show gradient lines"),
                               ("equidistant", "Show equidistant line σ_eq = 0 and band"),
                               ("saddles", "Show saddle points")):
                self.show[key] = gui.add_checkbox(label, layer_visible[key])
            self.density = P.ARROW_DENSITY.slider(gui)
            self.color_mode = gui.add_dropdown("Arrow colour", COLOR_MODES, initial_value="magnitude",
                                               hint="magnitude: log10 |ρ| (1/m); zone: closest zone, blended by λ")
        self.q_mode.on_update(self._muted_cb(lambda _: self._set_q_mode()))
        self.sliders["q"].disabled = scene.field.q is None
        self.density.on_update(self._muted_cb(lambda _: self._set_density()))
        self.color_mode.on_update(self._muted_cb(lambda _: self._set_color_mode()))

        with gui.add_folder("Obstacles") as self.obstacles_folder:  # the Walkers folder follows it
            self.zone_pick = gui.add_dropdown("Zone", self._zone_names(scene), hint="the zone the sliders edit")
            for zp in P.ZONE_PARAMS:
                h = zp.slider(gui, zp.get(scene.obstacles[0]) if scene.obstacles else zp.lo,
                              disabled=not scene.obstacles)
                h.on_update(self._muted_cb(lambda _, zp=zp, h=h: self._set_zone_param(zp, h)))
                self.sliders[zp.key] = h
            self.add_zone = gui.add_button("Add zone", icon=viser.Icon.PLUS)
            self.remove_zone = gui.add_button("Remove zone", icon=viser.Icon.TRASH, disabled=not scene.obstacles)
        self.zone_pick.on_update(self._muted_cb(lambda _: self._pick_zone()))
        self.add_zone.on_click(lambda _: self._add_zone())
        self.remove_zone.on_click(lambda _: self._remove_zone())

        with gui.add_folder("Robot & controller"):
            self.law = gui.add_dropdown("Law", ("saturated", "paper"), initial_value=scene.controller.law,
                                        hint="saturated: θ₀·sat(σ/ε); paper: the ideal θ₀·sign σ (chatters, stalls)")
            self._param_sliders(P.ROBOT_PARAMS, scene)
            self.show["scan"] = gui.add_checkbox("Show Z = 16 scan lines", False)
        self.law.on_update(self._muted_cb(lambda _: self._set_law()))

        with gui.add_folder("View"):
            self.show["trail"] = gui.add_checkbox("Show trail", True)
            self.show_gizmos = gui.add_checkbox("Show drag gizmos", True,
                                                hint="gizmos on the goal, the start pose and each zone centre")
            self.top_view = gui.add_button("Top view", icon=viser.Icon.ARROW_DOWN, hint="look straight down")
            self.reset_view = gui.add_button("Reset view", icon=viser.Icon.CAMERA, hint="back to the default view")
            self.reset_file = gui.add_button("Reset parameters to the file", hint="undo every slider and drag")
        self.top_view.on_click(lambda e: look_from_above(self._cameras(e), self.app.scene.room))
        self.reset_view.on_click(lambda e: look_from_front(self._cameras(e), self.app.scene.room))
        for key, h in self.show.items():
            h.on_update(self._muted_cb(lambda _, key=key, h=h: self._toggle(key, h)))
        self.show_gizmos.on_update(self._muted_cb(lambda _: self._toggle_gizmos()))
        self.reset_file.on_click(lambda _: self.app.reset_to_file())

        with gui.add_folder("Plots", expand_by_default=not app.test_mode):
            self.plots = Plots(gui)
        self.gate.remember(self.density, self.color_mode, self.show_gizmos, self.loop, *self.show.values())

    # ---- helpers -------------------------------------------------------------------------
    def _param_sliders(self, table: tuple[Control, ...], scene: Scene) -> None:
        gui = self.app.target.gui
        for p in table:
            h = p.slider(gui, p.get(scene))
            h.on_update(self._muted_cb(lambda _, p=p, h=h: self._set_param(p, h)))
            self.sliders[p.key] = h

    @staticmethod
    def _zone_names(scene: Scene) -> tuple[str, ...]:
        return tuple(f"zone {k}" for k in range(len(scene.obstacles))) or ("(no zones)",)

    def selected_zone(self) -> int | None:
        v = str(self.zone_pick.value)
        return int(v.split()[1]) if v.startswith("zone ") else None

    def gizmos_wanted(self) -> bool:
        return bool(self.show_gizmos.value)

    # ---- callbacks -----------------------------------------------------------------------
    def _set_param(self, p: Control, h: viser.GuiSliderHandle) -> None:
        v = p.admit(self.gate, h, lambda: p.clip(p.get(self.app.scene)))
        if v is not None:
            self.app.update_scene(lambda s: p.put(s, v))

    def _set_time_scale(self) -> None:
        v = P.TIME_SCALE.admit(self.gate, self.time_scale, lambda: self.app.time_scale)
        if v is not None:
            self.app.time_scale = float(v)

    def _set_law(self) -> None:
        law = self.gate.choice(self.law, "Law", lambda: self.app.scene.controller.law)
        if law is not None:
            self.app.update_scene(lambda s: P.with_controller(s, law=law))

    def _select_scene(self) -> None:
        if self.gate.choice(self.scene_dropdown, "Scene file", lambda: None) is None:
            return
        path = scene_files(self.app.scenes_dir).get(str(self.scene_dropdown.value))
        if path is not None:
            self.app.load_path(path)

    def _uploaded(self) -> None:
        f = self.upload.value
        size = gate.upload_size(f.name, len(f.content))
        if size.refused:
            self.set_scene_message(f"⚠ {size.note} — keeping '{self.app.scene.name}'")
            return
        try:
            text = f.content.decode("utf-8")
        except UnicodeDecodeError:
            self.set_scene_message(f"⚠ {f.name}: not UTF-8 text — keeping '{self.app.scene.name}'")
            return
        self.app.load_text(text, f"upload:{f.name}")

    def _download(self, event: viser.GuiEvent) -> None:
        name, text = self.app.scene_toml()
        self.app.target.send_file_download(f"{name}.toml", text.encode("utf-8"), event.client)

    def _set_q_mode(self) -> None:
        if self.gate.choice(self.q_mode, "q mode",
                            lambda: "auto" if self.app.scene.field.q is None else "manual") is None:
            return
        manual = self.q_mode.value == "manual"
        self.sliders["q"].disabled = not manual
        q = float(self.sliders["q"].value) if manual else None
        self.app.update_scene(lambda s: P.with_field_config(s, q=q))

    def _set_density(self) -> None:
        n = P.ARROW_DENSITY.admit(self.gate, self.density)
        if n is not None:
            self.app.set_arrow_style(density=int(n))

    def _set_color_mode(self) -> None:
        mode = self.gate.choice(self.color_mode, "Arrow colour")
        if mode is not None:
            self.app.set_arrow_style(color_mode=str(mode))

    def _cameras(self, event: viser.GuiEvent) -> list:
        """The clicking browser's camera (every browser's of this target when the click came from
        the server)."""
        if event.client is not None:
            return [event.client.camera]
        return [c.camera for c in self.app.target.clients()]

    def _toggle_loop(self) -> None:
        on = self.gate.flag(self.loop, "Loop")
        if on is not None:
            self.app.set_loop(on)

    def _toggle_gizmos(self) -> None:
        on = self.gate.flag(self.show_gizmos, "Show drag gizmos")
        if on is not None:
            self.app.set_gizmos_visible(on)

    def _toggle(self, key: str, h: viser.GuiCheckboxHandle) -> None:
        value = self.gate.flag(h, h.label)
        if value is not None:
            self.app.set_layer_visible(key, bool(value))

    def _set_zone_param(self, zp: Control, h: viser.GuiSliderHandle) -> None:
        k = self.selected_zone()
        if k is None:
            return
        value = zp.admit(self.gate, h, lambda: zp.clip(zp.get(self.app.scene.obstacles[k])))
        if value is None:
            return
        if self.app.update_scene(lambda s: zp.put(s, k, value) if k < len(s.obstacles) else s):
            self._sync_zone_sliders(self.app.scene)  # a > b normalisation may have swapped the axes

    def _pick_zone(self) -> None:
        if self.gate.choice(self.zone_pick, "Zone", lambda: self.zone_pick.options[0]) is not None:
            self._sync_zone_sliders(self.app.scene)

    def _add_zone(self) -> None:
        scene = self.app.scene
        axes = (0.6, 0.35)
        zone = SecurityEllipse.make(free_spot(scene, axes), axes, 0.0)
        if self.app.update_scene(lambda s: replace(s, obstacles=(*s.obstacles, zone))):
            new = self.app.scene
            self._sync_zone_list(new, select=len(new.obstacles) - 1)

    def _remove_zone(self) -> None:
        k = self.selected_zone()
        if k is None:
            return
        if self.app.update_scene(lambda s: replace(s, obstacles=s.obstacles[:k] + s.obstacles[k + 1:])):
            new = self.app.scene
            self._sync_zone_list(new, select=max(0, k - 1))

    # ---- scene → GUI ---------------------------------------------------------------------
    def _sync_zone_list(self, scene: Scene, select: int = 0) -> None:
        with self.muted():
            names = self._zone_names(scene)
            self.zone_pick.options = names
            self.zone_pick.value = names[min(select, len(names) - 1)]
            self.remove_zone.disabled = not scene.obstacles
        self._sync_zone_sliders(scene)

    def _sync_zone_sliders(self, scene: Scene) -> None:
        k = self.selected_zone()
        with self.muted():
            for zp in P.ZONE_PARAMS:
                h = self.sliders[zp.key]
                h.disabled = k is None or k >= len(scene.obstacles)
                if not h.disabled:
                    h.value = zp.clip(zp.get(scene.obstacles[k]))

    def sync_values(self, scene: Scene) -> None:
        """Write slider values that differ from the scene (after a drag turned a zone or the start)."""
        with self.muted():
            for p in (*P.FIELD_PARAMS, *P.ROBOT_PARAMS, *P.SIM_PARAMS):
                v = p.clip(p.get(scene))
                if abs(float(self.sliders[p.key].value) - v) > 1e-9:
                    self.sliders[p.key].value = v
            k = self.selected_zone()
            if k is not None and k < len(scene.obstacles):
                for zp in P.ZONE_PARAMS:
                    v = zp.clip(zp.get(scene.obstacles[k]))
                    if abs(float(self.sliders[zp.key].value) - v) > 1e-9:
                        self.sliders[zp.key].value = v

    def sync_from_scene(self, scene: Scene) -> None:
        """Write every control's value from a (newly loaded) scene."""
        with self.muted():
            for p in (*P.FIELD_PARAMS, *P.ROBOT_PARAMS, *P.SIM_PARAMS):
                self.sliders[p.key].value = p.clip(p.get(scene))
            self.q_mode.value = "auto" if scene.field.q is None else "manual"
            self.sliders["q"].disabled = scene.field.q is None
            self.law.value = scene.controller.law
            files = scene_files(self.app.scenes_dir)
            stem = Path(scene.source).stem
            if stem in files and Path(scene.source).resolve() == files[stem].resolve():
                self.scene_dropdown.value = stem
        self._sync_zone_list(scene)

    def show_field_info(self, q: tuple[float, ...], auto: bool, delta_used: float, clamped: bool) -> None:
        """The q each zone uses (auto: equivalent point placement) and the δ actually used."""
        qs = ", ".join(f"zone {k}: {v:.3f}" for k, v in enumerate(q)) or "no zones"
        mode = "auto (equivalent point)" if auto else "manual"
        note = " (clamped to 95% of the smallest gap)" if clamped else ""
        text = f"q {mode}: {qs}  \nδ used: {delta_used:.3f} m{note}"
        if self.field_info.content != text:
            self.field_info.content = text

    def set_status(self, markdown: str) -> None:
        self.status.content = markdown

    def set_scene_message(self, markdown: str) -> None:
        self.scene_message.content = markdown

    def show_scene_message(self, loaded: LoadedScene, verb: str) -> None:
        sc = loaded.scene
        where = Path(sc.source).name if Path(sc.source).is_file() else sc.source
        lines = [f"{verb} **{sc.name}** ({where}): room {sc.room[0]:g} × {sc.room[1]:g} m, "
                 f"{len(sc.obstacles)} zone(s)"]
        if sc.description:
            lines.append(f"*{sc.description}*")
        lines += [f"⚠ {w}" for w in loaded.warnings]
        self.set_scene_message("  \n".join(lines))

    def show_playing(self, playing: bool) -> None:
        label = "Pause" if playing else "Play"
        if self.play_button.label != label:
            self.play_button.label = label
            self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

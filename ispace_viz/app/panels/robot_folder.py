"""The Robot & controller folder: the steering law, speed, start heading, wheelbase, θ₀, ε and
the scan lines."""

from __future__ import annotations

import viser

from ispace_viz.app.panels import params as P
from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.panels.widgets import layer_checkbox, scene_sliders
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.core.world import Scene


class RobotFolder:
    """The Robot & controller folder of one sandbox (sliders in :attr:`sliders`, the scan
    checkbox in :attr:`show`)."""

    def __init__(self, gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute) -> None:
        self.app = app
        self.gate = gate
        scene = app.scene
        with gui.add_folder("Robot & controller", expand_by_default=False):
            self.law = gui.add_dropdown("Law", ("saturated", "paper"), initial_value=scene.controller.law,
                                        hint="saturated: θ₀·sat(σ/ε); paper: the ideal θ₀·sign σ (chatters, stalls)")
            self.sliders = scene_sliders(gui, app, gate, mute, P.ROBOT_PARAMS)
            self.show = {"scan": layer_checkbox(gui, app, gate, mute, "scan", "Show Z = 16 scan lines", False)}
        self.law.on_update(mute.guard(lambda _: self._set_law()))

    def _set_law(self) -> None:
        law = self.gate.choice(self.law, "Law", lambda: self.app.scene.controller.law)
        if law is not None:
            self.app.update_scene(lambda s: P.with_controller(s, law=law))

    def sync(self, scene: Scene) -> None:
        """The law of a newly loaded scene (call muted)."""
        self.law.value = scene.controller.law

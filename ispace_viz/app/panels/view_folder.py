"""The View folder: the trail, the drag gizmos, Top view / Reset view, and Reset parameters to
the file."""

from __future__ import annotations

import viser

from ispace_viz.app.draw.camera import look_from_above, look_from_front
from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.panels.widgets import layer_checkbox
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute


class ViewFolder:
    """The View folder of one sandbox (the trail checkbox in :attr:`show`)."""

    def __init__(self, gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute) -> None:
        self.app = app
        self.gate = gate
        with gui.add_folder("View", expand_by_default=False):
            self.show = {"trail": layer_checkbox(gui, app, gate, mute, "trail", "Show trail", True)}
            self.show_gizmos = gui.add_checkbox("Show drag gizmos", True,
                                                hint="gizmos on the goal, the start pose and each zone centre")
            self.top_view = gui.add_button("Top view", icon=viser.Icon.ARROW_DOWN, hint="look straight down")
            self.reset_view = gui.add_button("Reset view", icon=viser.Icon.CAMERA, hint="back to the default view")
            self.reset_file = gui.add_button("Reset parameters to the file", hint="undo every slider and drag")
        self.top_view.on_click(lambda e: look_from_above(self._cameras(e), self.app.scene.room))
        self.reset_view.on_click(lambda e: look_from_front(self._cameras(e), self.app.scene.room))
        self.show_gizmos.on_update(mute.guard(lambda _: self._toggle_gizmos()))
        self.reset_file.on_click(lambda _: self.app.reset_to_file())

    def _cameras(self, event: viser.GuiEvent) -> list:
        """The clicking browser's camera (every browser's of this target when the click came from
        the server)."""
        if event.client is not None:
            return [event.client.camera]
        return [c.camera for c in self.app.target.clients()]

    def _toggle_gizmos(self) -> None:
        on = self.gate.flag(self.show_gizmos, "Show drag gizmos")
        if on is not None:
            self.app.set_gizmos_visible(on)

    def gizmos_wanted(self) -> bool:
        return bool(self.show_gizmos.value)

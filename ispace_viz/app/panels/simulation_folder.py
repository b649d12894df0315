"""The Simulation folder: Play / Pause, Step dt, Reset, the time scale, dt and Loop."""

from __future__ import annotations

import viser

from ispace_viz.app.panels import params as P
from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.panels.widgets import scene_sliders
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute


class SimulationFolder:
    """The Simulation folder of one sandbox (its dt slider is in :attr:`sliders`)."""

    def __init__(self, gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute) -> None:
        self.app = app
        self.gate = gate
        with gui.add_folder("Simulation"):
            self.play_button = gui.add_button("Pause" if app.playing else "Play", icon=viser.Icon.PLAYER_PLAY)
            self.step_button = gui.add_button("Step dt", hint="advance one fixed step")
            self.reset_button = gui.add_button("Reset", icon=viser.Icon.REFRESH,
                                               hint="start over from the start pose (also clears an error)")
            self.time_scale = P.TIME_SCALE.slider(gui)
            self.sliders = scene_sliders(gui, app, gate, mute, P.SIM_PARAMS)
            self.loop = gui.add_checkbox("Loop", app.loop, hint="start a finished run over a moment after it ends")
        self.loop.on_update(mute.guard(lambda _: self._toggle_loop()))
        self.play_button.on_click(lambda _: self.app.pause() if self.app.playing else self.app.resume())
        self.step_button.on_click(lambda _: self.app.step_once())
        self.reset_button.on_click(lambda _: self.app.reset())
        self.time_scale.on_update(mute.guard(lambda _: self._set_time_scale()))

    def _set_time_scale(self) -> None:
        v = P.TIME_SCALE.admit(self.gate, self.time_scale, lambda: self.app.time_scale)
        if v is not None:
            self.app.time_scale = float(v)

    def _toggle_loop(self) -> None:
        on = self.gate.flag(self.loop, "Loop")
        if on is not None:
            self.app.set_loop(on)

    def show_playing(self, playing: bool) -> None:
        label = "Pause" if playing else "Play"
        if self.play_button.label != label:
            self.play_button.label = label
            self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

"""Controls every folder builds the same way: sliders of scene parameters, generated from their
Controls (:mod:`ispace_viz.app.panels.params`: each value passes the gate and becomes one
``update_scene`` call; the scene writes them back, muted), and the checkboxes of view layers."""

from __future__ import annotations

import viser

from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.core.world import Scene


def scene_sliders(gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute,
                  table: tuple[Control, ...]) -> dict[str, viser.GuiSliderHandle]:
    """key → a slider per Control of ``table`` at the live scene's value."""
    scene = app.scene
    sliders = {}
    for p in table:
        h = p.slider(gui, p.get(scene))
        h.on_update(mute.guard(lambda _, p=p, h=h: _set(app, gate, p, h)))
        sliders[p.key] = h
    return sliders


def _set(app: SandboxControls, gate: GuiGate, p: Control, h: viser.GuiSliderHandle) -> None:
    v = p.admit(gate, h, lambda: p.clip(p.get(app.scene)))
    if v is not None:
        app.update_scene(lambda s: p.put(s, v))


def write_values(sliders: dict[str, viser.GuiSliderHandle], table: tuple[Control, ...], scene: Scene,
                 changed_only: bool = False) -> None:
    """Write the scene's values into the sliders of ``table`` (call muted); ``changed_only``: only
    those that differ (after a drag turned a zone or the start)."""
    for p in table:
        v = p.clip(p.get(scene))
        if not changed_only or abs(float(sliders[p.key].value) - v) > 1e-9:
            sliders[p.key].value = v


def layer_checkbox(gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute, key: str, label: str,
                   value: bool) -> viser.GuiCheckboxHandle:
    """A checkbox showing / hiding one layer of the live view ("arrows", "trail", "scan", …)."""
    h = gui.add_checkbox(label, value)

    def toggle(_: object) -> None:
        on = gate.flag(h, h.label)
        if on is not None:
            app.set_layer_visible(key, bool(on))

    h.on_update(mute.guard(toggle))
    return h
